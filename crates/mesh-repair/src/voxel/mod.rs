//! The volumetric repair: voxelize with parity votes, extract a manifold surface, smooth it,
//! decimate it, and map faces both ways.
//!
//! 1. Weld exactly and drop degenerate and duplicate faces (two copies of a face would cancel
//!    in a parity count).
//! 2. Split the faces into edge-connected components. A component whose every edge has two
//!    faces is *closed*: its inside is its own exact parity along z, and the insides of all
//!    closed components are united (parity over all of them would turn overlaps into holes).
//!    Each other component is voted on by itself and the results united: along each direction
//!    a voxel is inside when an odd number of the component's crossings lie before it, a ray
//!    with an odd total (through a hole) does not vote, and the majority decides.
//! 3. Voxels an open surface passes through are inside too, so a sheet that encloses nothing
//!    survives as a thin closed shell; so do the voxels of a closed part thinner than a cell.
//!    An open component whose hole is too wide to bridge by distance and is the mouth of an
//!    open container or the edge of a sheet (a car body without a floor, a bowl: its cap is at
//!    least a quarter of its area projected on the cap's normal) is only a shell: closing it would
//!    invent a lid. A closed surface with a few wide holes (a head open at the neck) is voted
//!    on like the others and comes out as the capped solid.
//! 4. Optional closing (dilate then erode by a cube of side 2K + 1) seals gaps narrower than
//!    about 2K cells.
//! 5. Marching cubes on the binary volume ([`mc`]): closed and 2-manifold by construction.
//!    Cavities are filled (the union has no inner walls); voxel-size islands far from the input
//!    are dropped, and so are islands under 10⁻⁴ of the volume unless the input has a part
//!    that small there (debris the grid broke off a thin or doubled wall).
//! 6. Taubin smoothing, then quadric decimation to the target face count; islands smoothing
//!    shrank under 10⁻⁴ of the volume are dropped too.
//! 7. Each output face maps to the nearest input face, each input face to the nearest output
//!    face (a bounding volume hierarchy on each side).

mod classify;
mod closing;
mod grid;
mod mc;
mod raster;

use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{add, scale};
use morphoseg_mesh::provenance::FaceProvenance;
use morphoseg_mesh::spatial::FaceIndex;
use morphoseg_mesh::topology::EdgeTable;
use rayon::prelude::*;

use crate::weld::clean;
use crate::{RepairError, RepairParams, RepairReport, Repaired, check_input, decimate, smooth};
use classify::Classifier;
use grid::{Direction, Grid};
use raster::Triangle;

/// The smallest default face count: enough for a smooth surface of a simple part.
pub const MIN_TARGET_FACES: usize = 5000;

pub(crate) fn repair(mesh: &Mesh, params: &RepairParams) -> Result<Repaired, RepairError> {
    repair_within(mesh, params, MAX_EXTRACTED_FACES)
}

/// [`repair`] with at most `max_extracted` marching-cubes faces.
fn repair_within(
    mesh: &Mesh,
    params: &RepairParams,
    max_extracted: usize,
) -> Result<Repaired, RepairError> {
    check_input(mesh)?;
    let resolution = params.resolution.get();
    let closing = params.closing.get() as usize;
    let mut report = RepairReport {
        method: "voxel",
        ..RepairReport::default()
    };
    let cleaned = report.time("weld and drop", |_| clean(mesh, 0.0));
    report.welded_vertices = cleaned.welded;
    report.degenerate_faces = cleaned.degenerate;
    report.duplicate_faces = cleaned.duplicates;
    let work = &cleaned.mesh;
    let (component, closed) = report.time("components", |_| components(work));
    // An open component whose wide hole (its cap would stand farther than MAX_HOLE_RADIUS from
    // any input face) is a mouth, not a hole in a closed surface, is not voted on: it becomes a
    // shell, like a sheet.
    let wide_open = report.time("holes", |_| wide_open_components(work, &component, &closed));
    let closed_count = closed.iter().filter(|&&c| c).count();
    report.closed_components = closed_count;
    report.open_components = closed.len() - closed_count;

    // The surface of a soup of small pieces grows with the grid far faster than a solid's
    // (every piece becomes a shell): past `max_extracted` faces the grid is coarsened, so that
    // time and memory follow a bounded surface whatever the input.
    let mut resolution = resolution;
    let (grid, surface) = loop {
        let grid = Grid::around(work, resolution, 2 + closing);
        report.grid = grid.dims.map(|d| d as u32);
        report.cell_size = grid.cell;
        report.resolution = resolution;
        let split = Split {
            component: &component,
            closed: &closed,
            wide_open: &wide_open,
        };
        match voxelize(work, &grid, &split, params, max_extracted, &mut report) {
            Ok(surface) => break (grid, surface),
            Err(estimate) => resolution = coarser(resolution, estimate, max_extracted),
        }
    };
    report.extracted_faces = surface.faces.len();
    let parts = part_boxes(work, &component);
    // The welded copy is done with: freed before the input's index, the peak on a large soup.
    drop((cleaned, component, closed, wide_open));
    let input_index = FaceIndex::new(mesh);
    let surface = report.time("drop specks", |report| {
        let (kept, dropped) = drop_specks(&surface, grid.cell, &input_index, &parts);
        report.dropped_specks = dropped;
        kept
    });
    if surface.faces.is_empty() {
        return Err(RepairError::NothingInside(resolution));
    }
    let mut surface = surface;
    report.time("smooth", |_| {
        smooth::taubin(&mut surface, params.taubin.get());
    });
    let target = params.target_faces.map_or_else(
        || mesh.faces.len().max(MIN_TARGET_FACES),
        |t| t.get() as usize,
    );
    // Nothing may move more than a cell (Taubin moves a vertex well under that).
    let surface = report.time("decimate", |_| {
        decimate::decimate(&surface, target, grid.cell)
    });
    // Smoothing shrinks a blob of a few voxels most: one just over the debris volume before it
    // can end under it, so the output is checked again.
    let surface = report.time("drop debris", |report| {
        let (kept, dropped) = drop_specks(&surface, grid.cell, &input_index, &parts);
        report.dropped_specks += dropped;
        kept
    });
    let provenance = report.time("face map", |_| nearest_faces(mesh, &input_index, &surface));
    Ok(Repaired {
        mesh: surface,
        provenance,
        report,
    })
}

/// Faces of a marching-cubes surface beyond which the voxel repair coarsens its grid (about
/// 1.5 GB at the peak of the repair).
pub const MAX_EXTRACTED_FACES: usize = 6_000_000;

/// The edge-connected components of the welded input, and how each is voxelized.
struct Split<'a> {
    /// Per face, its component.
    component: &'a [u32],
    /// Per component: closed (every edge with two faces).
    closed: &'a [bool],
    /// Per component: open with a hole too wide to close (a shell only).
    wide_open: &'a [bool],
}

/// The marching-cubes surface of `work` on `grid`, or, when it would pass `max_extracted`
/// faces, an estimate of its face count.
fn voxelize(
    work: &Mesh,
    grid: &Grid,
    split: &Split<'_>,
    params: &RepairParams,
    max_extracted: usize,
    report: &mut RepairReport,
) -> Result<Mesh, usize> {
    let (closed_triangles, open_triangles, shell_triangles) =
        split_triangles(work, grid, split.component, split.closed, split.wide_open);
    report.shell_components = split.wide_open.iter().filter(|w| **w).count();
    let directions: Vec<Direction> = match params.directions.get() {
        3 => Direction::AXES.to_vec(),
        _ => Direction::AXES
            .iter()
            .chain(&Direction::DIAGONALS)
            .copied()
            .collect(),
    };
    let closed_count = report.closed_components;
    let classifier = report.time("scan conversion", |_| {
        let (mut classifier, covers) = Classifier::new(
            grid.dims,
            &closed_triangles,
            closed_count,
            &open_triangles,
            &directions,
        );
        let mut shells = open_triangles.clone();
        shells.extend_from_slice(&shell_triangles);
        shells.extend(
            closed_triangles
                .iter()
                .filter(|t| !covers[t.tag as usize])
                .copied(),
        );
        classifier.add_shells(&shells);
        classifier
    });
    report.time("classify and extract", |_| {
        extract(
            grid,
            &classifier,
            params.closing.get() as usize,
            max_extracted,
        )
    })
}

/// A resolution at which a surface estimated at `faces` faces (at `resolution`) fits
/// `max_extracted`: faces grow as the square of the resolution, with a margin.
fn coarser(resolution: u32, faces: usize, max_extracted: usize) -> u32 {
    let ratio = (max_extracted as f64 / faces as f64).sqrt() * 0.8;
    ((f64::from(resolution) * ratio) as u32).clamp(1, resolution.saturating_sub(1).max(1))
}

/// Output components under this fraction of the total volume are voxel debris (bits the grid
/// broke off a thin or doubled wall) unless the input has a part that small there.
pub const MIN_PART_VOLUME: f64 = 1e-4;

/// Holes whose inradius (estimated as 2 · area / perimeter of the boundary loop) exceeds this
/// fraction of the bounding-box diagonal are wide: the vote would put a cap far from any input
/// face, so it only closes them on a closed surface with a few holes (see [`MOUTH_SHARE`]).
pub const MAX_HOLE_RADIUS: f64 = 0.04;

/// A wide hole is the mouth of an open container or the edge of a sheet when its cap area is
/// at least this share of the component's area projected on the cap's normal (Σ |n·n̂| area).
/// Through a mouth, rays meet the surface once: the share is 1 for a bowl, a tub or a flat
/// sheet. Through a hole in a closed surface they meet the far wall and the rest twice: 0.22
/// for a sphere open above z = 0.8 (0.25 at z = 0.775), less for a head open at the neck,
/// 0.18 for the largest window of `truck.obj`, 0.01 for the bottom of `bunny-trimesh.ply`.
/// Between 0.25 and 1 lie the floor of `bathtub.obj` (0.33: a tub open underneath) and the
/// top of `teapot.obj`'s body (0.32, under its lid): capping those puts a lid up to 10 % of
/// the diagonal from any input face, so they stay shells, as before.
pub const MOUTH_SHARE: f64 = 0.25;

/// A component with more wide holes than this is a lattice or a sheet (each hole costs a pass
/// over its faces), not a closed surface with a few holes.
pub const MAX_WIDE_HOLES: usize = 16;

/// Open components with a boundary loop wider than [`MAX_HOLE_RADIUS`] of the diagonal that is
/// a mouth ([`MOUTH_SHARE`]), with more than [`MAX_WIDE_HOLES`] wide loops, or of one or two
/// faces: they become shells.
fn wide_open_components(mesh: &Mesh, component: &[u32], closed: &[bool]) -> Vec<bool> {
    use morphoseg_mesh::mesh::{cross, dot, norm, sub};
    let count = closed.len();
    // One or two faces enclose nothing, so they are shells whatever their holes: voting on
    // each of a soup's loose triangles would cost every voxel a pass over every piece its rays
    // cross, and their loops need not be walked.
    let mut face_count = vec![0u32; count];
    for &c in component {
        face_count[c as usize] += 1;
    }
    let loose: Vec<bool> = (0..count)
        .map(|c| !closed[c] && face_count[c] < 3)
        .collect();
    let table = EdgeTable::new(mesh);
    let diagonal = mesh.diagonal();
    let side = |s: u32| {
        let f = mesh.faces[s as usize / 3];
        let k = s as usize % 3;
        [f[k], f[(k + 1) % 3]]
    };
    // Boundary sides leaving each vertex.
    let mut leaving: rustc_hash::FxHashMap<u32, Vec<u32>> = rustc_hash::FxHashMap::default();
    let mut boundary = Vec::new();
    for e in 0..table.len() {
        if let [s] = table.sides(e)
            && !loose[component[*s as usize / 3] as usize]
        {
            leaving.entry(side(*s)[0]).or_default().push(*s);
            boundary.push(*s);
        }
    }
    let mut used = rustc_hash::FxHashSet::default();
    // Per component, the vector areas (twice the cap's area along its normal) of its wide loops.
    let mut wide_loops: Vec<Vec<[f64; 3]>> = vec![Vec::new(); count];
    for &start in &boundary {
        if !used.insert(start) {
            continue;
        }
        let origin = mesh.positions[side(start)[0] as usize];
        let (mut area, mut perimeter) = ([0.0; 3], 0.0);
        let mut s = start;
        loop {
            let [a, b] = side(s);
            let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
            perimeter += norm(sub(pb, pa));
            let c = cross(sub(pa, origin), sub(pb, origin));
            area = [area[0] + c[0], area[1] + c[1], area[2] + c[2]];
            let next = leaving
                .get(&b)
                .and_then(|list| list.iter().copied().find(|t| !used.contains(t)));
            match next {
                Some(t) if t != start => {
                    used.insert(t);
                    s = t;
                }
                _ => break,
            }
        }
        let inradius = if perimeter > 0.0 {
            norm(area) / perimeter
        } else {
            0.0
        };
        if inradius > MAX_HOLE_RADIUS * diagonal {
            wide_loops[component[start as usize / 3] as usize].push(area);
        }
    }
    let mut faces_of: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (f, &c) in component.iter().enumerate() {
        if !wide_loops[c as usize].is_empty() {
            faces_of[c as usize].push(f);
        }
    }
    (0..count)
        .map(|c| {
            let loops = &wide_loops[c];
            if loose[c] || loops.len() > MAX_WIDE_HOLES {
                return true;
            }
            loops.iter().any(|&area| {
                let cap = norm(area);
                let axis = scale(area, 1.0 / cap);
                // Twice the faces' areas projected on the cap's normal, like `cap`.
                let projected: f64 = faces_of[c]
                    .iter()
                    .map(|&f| {
                        let [p, q, r] = mesh.triangle(f);
                        dot(cross(sub(q, p), sub(r, p)), axis).abs()
                    })
                    .sum();
                cap >= MOUTH_SHARE * projected
            })
        })
        .collect()
}

/// The faces as triangles in grid units: those of closed components tagged by their closed
/// component, those of open ones voted on by their open component, and those of wide-open
/// components (shells only).
fn split_triangles(
    mesh: &Mesh,
    grid: &Grid,
    component: &[u32],
    closed: &[bool],
    wide_open: &[bool],
) -> (Vec<Triangle>, Vec<Triangle>, Vec<Triangle>) {
    let mut own_id = vec![u32::MAX; closed.len()];
    let (mut next_closed, mut next_open) = (0u32, 0u32);
    for (c, &is_closed) in closed.iter().enumerate() {
        let next = if is_closed {
            &mut next_closed
        } else {
            &mut next_open
        };
        own_id[c] = *next;
        *next += 1;
    }
    let (mut closed_t, mut open_t, mut shell_t) = (Vec::new(), Vec::new(), Vec::new());
    for f in 0..mesh.faces.len() {
        let c = component[f] as usize;
        let corners = mesh.triangle(f);
        let triangle = Triangle {
            fixed: corners.map(|p| grid.fixed(p)),
            real: corners.map(|p| grid.to_grid(p)),
            tag: own_id[c],
        };
        if closed[c] {
            closed_t.push(triangle);
        } else if wide_open[c] {
            shell_t.push(triangle);
        } else {
            open_t.push(triangle);
        }
    }
    (closed_t, open_t, shell_t)
}

/// Classifies the grid slice by slice (closing it when asked) into marching cubes; stops with
/// an estimate of the whole surface's face count once it passes `max_extracted`.
fn extract(
    grid: &Grid,
    classifier: &Classifier,
    closing_radius: usize,
    max_extracted: usize,
) -> Result<Mesh, usize> {
    let [nx, ny, nz] = grid.dims;
    let slices = (0..nz).map(|k| {
        let mut slice = vec![0u8; nx * ny];
        classifier.slice(k, &mut slice);
        slice
    });
    let mut extractor = mc::Extractor::new(grid);
    let slices: Box<dyn Iterator<Item = Vec<u8>>> = if closing_radius > 0 {
        Box::new(closing::closing(slices, grid.dims, closing_radius))
    } else {
        Box::new(slices)
    };
    for (k, slice) in slices.enumerate() {
        extractor.push(slice);
        let faces = extractor.faces.len();
        if faces > max_extracted {
            return Err(faces.saturating_mul(nz) / (k + 1));
        }
    }
    Ok(extractor.finish())
}

/// Edge-connected components (through edges with any number of faces), and whether each is
/// closed (every edge of it has exactly two faces).
fn components(mesh: &Mesh) -> (Vec<u32>, Vec<bool>) {
    let table = EdgeTable::new(mesh);
    let (labels, count) = table.face_components();
    let mut closed = vec![true; count];
    for e in 0..table.len() {
        let sides = table.sides(e);
        if sides.len() != 2 {
            for &s in sides {
                closed[labels[s as usize / 3] as usize] = false;
            }
        }
    }
    (labels, closed)
}

/// Cavities (components of negative volume: outside voxels enclosed by the inside, from the
/// vote or between intersecting sheets) are filled, in keeping with the union of the parts,
/// and so are the islands they held (components inside another); islands of less than a cell
/// farther than two cells from every input face are voxel noise, and so are those under
/// [`MIN_PART_VOLUME`] of the total unless an input part (`parts`: the boxes of the input's
/// edge-connected components) is that small there. Returns the surface without them and how
/// many were dropped.
fn drop_specks(
    surface: &Mesh,
    cell: f64,
    input: &FaceIndex,
    parts: &[([f64; 3], [f64; 3])],
) -> (Mesh, usize) {
    let (labels, count) = EdgeTable::new(surface).face_components();
    let volume = morphoseg_mesh::geometry::component_volumes(surface, &labels, count);
    let origin = surface.positions.first().copied().unwrap_or([0.0; 3]);
    let mut centre = vec![[0.0; 3]; count];
    let mut faces = vec![0usize; count];
    for (f, &label) in labels.iter().enumerate() {
        let [a, b, c] = surface
            .triangle(f)
            .map(|p| morphoseg_mesh::mesh::sub(p, origin));
        let l = label as usize;
        centre[l] = add(centre[l], scale(add(add(a, b), c), 1.0 / 3.0));
        faces[l] += 1;
    }
    let cell_volume = cell * cell * cell;
    let total: f64 = volume.iter().filter(|v| **v > 0.0).sum();
    let boxes = component_boxes(surface, &labels, count);
    // An input part whose box fits in the component's box widened by two cells (the shell
    // around a sheet is about a cell thick) is as small as the component and there.
    let small_part_there = |l: usize| {
        let (lo, hi) = boxes[l];
        parts.iter().any(|(plo, phi)| {
            (0..3).all(|k| lo[k] - 2.0 * cell <= plo[k] && phi[k] <= hi[k] + 2.0 * cell)
        })
    };
    let keep: Vec<bool> = (0..count)
        .map(|l| {
            let v = volume[l] / cell_volume;
            if v < 0.0 {
                return false;
            }
            if volume[l] < MIN_PART_VOLUME * total && !small_part_there(l) {
                return false;
            }
            if v >= 1.0 {
                return true;
            }
            let at = add(scale(centre[l], 1.0 / faces[l] as f64), origin);
            input.closest(at).is_some_and(|(_, d)| d <= 2.0 * cell)
        })
        .collect();
    let mut keep = keep;
    drop_enclosed(surface, &labels, &boxes, &mut keep);
    let dropped = keep.iter().filter(|k| !**k).count();
    if dropped == 0 {
        return (surface.clone(), 0);
    }
    let mut out = Mesh {
        positions: Vec::new(),
        faces: Vec::new(),
    };
    let mut index = vec![u32::MAX; surface.positions.len()];
    for (f, face) in surface.faces.iter().enumerate() {
        if !keep[labels[f] as usize] {
            continue;
        }
        let mapped = face.map(|v| {
            if index[v as usize] == u32::MAX {
                index[v as usize] = out.positions.len() as u32;
                out.positions.push(surface.positions[v as usize]);
            }
            index[v as usize]
        });
        out.faces.push(mapped);
    }
    (out, dropped)
}

/// The bounding box of each edge-connected component of `mesh` (`component`: its label per
/// face).
fn part_boxes(mesh: &Mesh, component: &[u32]) -> Vec<([f64; 3], [f64; 3])> {
    let count = component.iter().max().map_or(0, |&c| c as usize + 1);
    component_boxes(mesh, component, count)
}

/// The bounding box of each of the `count` components (`labels`: one per face).
fn component_boxes(mesh: &Mesh, labels: &[u32], count: usize) -> Vec<([f64; 3], [f64; 3])> {
    let mut boxes = vec![([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]); count];
    for (f, &label) in labels.iter().enumerate() {
        let b = &mut boxes[label as usize];
        for p in mesh.triangle(f) {
            for k in 0..3 {
                b.0[k] = b.0[k].min(p[k]);
                b.1[k] = b.1[k].max(p[k]);
            }
        }
    }
    boxes
}

/// Drops the kept components that lie inside another kept one (islands a filled cavity held):
/// a ray from one of the island's vertices crosses the others an odd number of times. Only
/// components whose bounding box lies inside another's are tested, each against the faces of
/// the components whose boxes hold it (a scan; there are few such islands).
fn drop_enclosed(
    surface: &Mesh,
    labels: &[u32],
    boxes: &[([f64; 3], [f64; 3])],
    keep: &mut [bool],
) {
    use morphoseg_mesh::spatial::ray_triangle;
    let count = keep.len();
    if count < 2 {
        return;
    }
    let mut first_vertex = vec![u32::MAX; count];
    for (f, &label) in labels.iter().enumerate() {
        let l = label as usize;
        if first_vertex[l] == u32::MAX {
            first_vertex[l] = surface.faces[f][0];
        }
    }
    let inside_box = |inner: usize, outer: usize| {
        (0..3).all(|k| {
            boxes[outer].0[k] <= boxes[inner].0[k] && boxes[inner].1[k] <= boxes[outer].1[k]
        })
    };
    let oblique = [0.371_3, 0.192_7, 0.908_3];
    let enclosed: Vec<usize> = (0..count)
        .filter(|&l| keep[l])
        .filter(|&l| {
            let holders: Vec<bool> = (0..count)
                .map(|o| o != l && keep[o] && inside_box(l, o))
                .collect();
            if !holders.contains(&true) {
                return false;
            }
            let at = surface.positions[first_vertex[l] as usize];
            let crossings: usize = (0..surface.faces.len())
                .into_par_iter()
                .with_min_len(4096)
                .filter(|&f| holders[labels[f] as usize])
                .filter(|&f| {
                    ray_triangle(at, oblique, surface.triangle(f)).is_some_and(|t| t > 0.0)
                })
                .count();
            crossings % 2 == 1
        })
        .collect();
    for l in enclosed {
        keep[l] = false;
    }
}

/// Output faces to their nearest input face, input faces to their nearest output face.
fn nearest_faces(input: &Mesh, input_index: &FaceIndex, output: &Mesh) -> FaceProvenance {
    let centroids = |m: &Mesh| -> Vec<[f64; 3]> {
        (0..m.faces.len())
            .map(|f| {
                let [a, b, c] = m.triangle(f);
                scale(add(add(a, b), c), 1.0 / 3.0)
            })
            .collect()
    };
    let to_input = input_index.closest_many(&centroids(output));
    let to_output = FaceIndex::new(output).closest_many(&centroids(input));
    FaceProvenance {
        input_faces: input.faces.len() as u32,
        input_of_face: to_input
            .iter()
            .map(|hit| hit.map_or(0, |(f, _)| f))
            .collect(),
        face_of_input: to_output
            .iter()
            .map(|hit| hit.map_or(0, |(f, _)| f))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check_manifold;
    use morphoseg_test_support::shapes;

    fn at(resolution: i64) -> RepairParams {
        RepairParams {
            resolution: resolution.try_into().unwrap(),
            ..RepairParams::mode(crate::RepairMode::Voxel)
        }
    }

    fn voxel(mesh: &Mesh, resolution: u32) -> Repaired {
        repair(mesh, &at(resolution.into())).unwrap()
    }

    fn volume(mesh: &Mesh) -> f64 {
        check_manifold(mesh).volume
    }

    /// A cube of edge `side` with its lowest corner at `at`, appended to `mesh`.
    fn add_box(mesh: &mut Mesh, at: [f64; 3], side: f64) {
        shapes::append(mesh, &shapes::axis_cube(at, side));
    }

    #[test]
    fn voxel_debris_is_dropped_unless_the_input_has_a_part_that_small() {
        // An extracted surface: a unit box and, a cell from its side, a box of 1.5 cells
        // (3.4 cells of volume, 3e-5 of the total): what a grid breaks off a thin wall.
        let cell = 0.01;
        let mut surface = Mesh::default();
        add_box(&mut surface, [0.0; 3], 1.0);
        add_box(&mut surface, [1.0 + cell, 0.5, 0.5], 1.5 * cell);
        // The input is the unit box alone: the small box is debris.
        let mut input = Mesh::default();
        add_box(&mut input, [0.0; 3], 1.0);
        let parts = part_boxes(&input, &components(&input).0);
        let (kept, dropped) = drop_specks(&surface, cell, &FaceIndex::new(&input), &parts);
        assert_eq!(dropped, 1);
        assert_eq!(kept.faces.len(), 12);
        // The input has a part that small there (a bolt): it stays.
        add_box(
            &mut input,
            [1.0 + 1.2 * cell, 0.5 + 0.2 * cell, 0.5 + 0.2 * cell],
            cell,
        );
        let parts = part_boxes(&input, &components(&input).0);
        let (kept, dropped) = drop_specks(&surface, cell, &FaceIndex::new(&input), &parts);
        assert_eq!(dropped, 0);
        assert_eq!(kept.faces.len(), 24);
    }

    /// A UV sphere of radius 1 (`segments` around z, `rings` from pole to pole) without the
    /// faces above `cut` (a polar hole of `segments` edges), and the volume of the sphere with
    /// that hole capped flat.
    fn sphere_with_polar_hole(segments: u32, rings: u32, cut: f64) -> (Mesh, f64) {
        use std::f64::consts::{PI, TAU};
        let mut mesh = Mesh::default();
        mesh.positions.push([0.0, 0.0, -1.0]);
        for r in 1..rings {
            let theta = PI * f64::from(r) / f64::from(rings);
            for s in 0..segments {
                let phi = TAU * f64::from(s) / f64::from(segments);
                let (z, rho) = (-theta.cos(), theta.sin());
                mesh.positions.push([rho * phi.cos(), rho * phi.sin(), z]);
            }
        }
        mesh.positions.push([0.0, 0.0, 1.0]);
        let top = mesh.positions.len() as u32 - 1;
        let id = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
        for s in 0..segments {
            mesh.faces.push([0, id(1, s + 1), id(1, s)]);
            mesh.faces
                .push([top, id(rings - 1, s), id(rings - 1, s + 1)]);
        }
        for r in 1..rings - 1 {
            for s in 0..segments {
                let (a, b, c, d) = (id(r, s), id(r, s + 1), id(r + 1, s + 1), id(r + 1, s));
                mesh.faces.push([a, b, c]);
                mesh.faces.push([a, c, d]);
            }
        }
        mesh.faces
            .retain(|f| f.iter().any(|&v| mesh.positions[v as usize][2] <= cut));
        // The kept faces' highest ring is the rim: the capped solid is the polyhedron.
        let rim = mesh
            .faces
            .iter()
            .flatten()
            .map(|&v| mesh.positions[v as usize][2])
            .fold(f64::NEG_INFINITY, f64::max);
        let mut capped = mesh.clone();
        capped.positions.push([0.0, 0.0, rim]);
        let centre = capped.positions.len() as u32 - 1;
        let table = EdgeTable::new(&mesh);
        for e in 0..table.len() {
            if let [side] = table.sides(e) {
                let f = mesh.faces[*side as usize / 3];
                let k = *side as usize % 3;
                capped.faces.push([f[(k + 1) % 3], f[k], centre]);
            }
        }
        let volume = check_manifold(&capped).volume;
        (mesh, volume)
    }

    #[test]
    fn a_surface_with_one_wide_hole_becomes_the_capped_solid() {
        // Issue 20, case 22: a head open at the neck came out as a thin double wall. A sphere
        // open above z = 0.8 (the guide's `sphere_hole`: a hole of 56 edges, inradius 0.6,
        // far too wide for the vote to bridge by distance) is a closed surface with a hole:
        // it is voted on and comes out as the capped solid.
        let (sphere, capped) = sphere_with_polar_hole(56, 40, 0.8);
        let table = EdgeTable::new(&sphere);
        let rim = (0..table.len())
            .filter(|&e| table.sides(e).len() == 1)
            .count();
        assert_eq!(rim, 56);
        let out = voxel(&sphere, 64);
        let check = check_manifold(&out.mesh);
        assert!(check.is_closed_manifold(), "{check:?}");
        assert_eq!(check.topology.components, 1);
        assert_eq!(out.report.shell_components, 0);
        assert!(
            (check.volume / capped - 1.0).abs() < 0.1,
            "{} vs {capped}",
            check.volume
        );
        out.provenance.validate(out.mesh.faces.len()).unwrap();
        // A neck-sized hole (inradius 0.3) and a narrow one (the few faces at the pole).
        for cut in [0.95, 0.997] {
            let (sphere, capped) = sphere_with_polar_hole(56, 40, cut);
            let volume = volume(&voxel(&sphere, 64).mesh);
            assert!(
                (volume / capped - 1.0).abs() < 0.1,
                "{cut}: {volume} vs {capped}"
            );
        }
    }

    #[test]
    fn an_open_container_stays_a_shell() {
        // An open box without its top (a tub) and a hemisphere (a bowl): their openings are
        // their whole silhouettes, so capping them would invent a lid. They stay shells.
        let mut tub = Mesh::default();
        add_box(&mut tub, [0.0; 3], 1.0);
        tub.faces.truncate(12);
        tub.faces.drain(2..4); // the z = 1 face
        let (bowl, half_ball) = sphere_with_polar_hole(56, 40, 0.0);
        for (name, mesh, solid) in [("tub", tub, 1.0), ("bowl", bowl, half_ball)] {
            let out = voxel(&mesh, 64);
            let check = check_manifold(&out.mesh);
            assert!(check.is_closed_manifold(), "{name}: {check:?}");
            assert_eq!(out.report.shell_components, 1, "{name}");
            // About a cell thick: under a fifth of the capped solid (a cell is 1/64 of the side).
            assert!(
                check.volume < 0.2 * solid,
                "{name}: {} vs {solid}",
                check.volume
            );
        }
    }

    #[test]
    fn overlapping_closed_parts_are_united_not_xored() {
        // Two unit-sphere-like closed parts overlapping.
        let a = shapes::icosphere(3);
        let mut b = a.clone();
        for p in &mut b.positions {
            p[0] += 1.0;
        }
        let mut both = a.clone();
        let offset = both.positions.len() as u32;
        both.positions.extend_from_slice(&b.positions);
        both.faces
            .extend(b.faces.iter().map(|f| f.map(|v| v + offset)));
        let out = voxel(&both, 64);
        let check = check_manifold(&out.mesh);
        assert!(check.is_closed_manifold(), "{check:?}");
        assert_eq!(check.topology.components, 1);
        // Union of two unit balls 1 apart: 2·(4π/3) − lens (5π/12) ≈ 7.07.
        let union = 2.0 * 4.0 / 3.0 * std::f64::consts::PI - 5.0 * std::f64::consts::PI / 12.0;
        assert!(
            (check.volume / union - 1.0).abs() < 0.06,
            "{} vs {union}",
            check.volume
        );
        assert_eq!(out.report.closed_components, 2);
    }

    #[test]
    fn duplicated_and_flipped_faces_do_not_cancel() {
        let mut sphere = shapes::icosphere(3);
        let n = sphere.faces.len();
        for f in 0..n / 10 {
            sphere.faces[f * 10].swap(1, 2);
        }
        for f in 0..n / 20 {
            let face = sphere.faces[f * 20 + 3];
            sphere.faces.push([face[2], face[1], face[0]]);
        }
        let out = voxel(&sphere, 64);
        let check = check_manifold(&out.mesh);
        assert!(check.is_closed_manifold(), "{check:?}");
        let ball = 4.0 / 3.0 * std::f64::consts::PI;
        assert!((check.volume / ball - 1.0).abs() < 0.05, "{}", check.volume);
    }

    #[test]
    fn an_open_sheet_becomes_a_thin_closed_shell() {
        let square = Mesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            faces: vec![[0, 1, 2], [0, 2, 3]],
        };
        let out = voxel(&square, 32);
        let check = check_manifold(&out.mesh);
        assert!(check.is_closed_manifold(), "{check:?}");
        // About one cell thick.
        assert!(
            check.volume > 0.0 && check.volume < 2.0 / 32.0,
            "{}",
            check.volume
        );
        assert!(out.mesh.faces.len() >= 2);
    }

    #[test]
    fn a_clean_mesh_keeps_its_shape_and_genus() {
        let torus = shapes::torus(1.0, 0.4, 64, 32);
        let out = voxel(&torus, 64);
        let check = check_manifold(&out.mesh);
        assert!(check.is_closed_manifold(), "{check:?}");
        assert_eq!(check.topology.genus, Some(1));
        let exact = 2.0 * std::f64::consts::PI.powi(2) * 1.0 * 0.4 * 0.4;
        assert!(
            (check.volume / exact - 1.0).abs() < 0.05,
            "{} vs {exact}",
            check.volume
        );
        assert!(out.mesh.faces.len() <= MIN_TARGET_FACES);
        // Every output face maps to an input face and back.
        out.provenance.validate(out.mesh.faces.len()).unwrap();
        assert_eq!(out.provenance.input_faces as usize, torus.faces.len());
    }

    #[test]
    fn thirteen_directions_and_closing_also_give_closed_manifolds() {
        let mut sphere = shapes::icosphere(3);
        sphere
            .faces
            .retain(|f| f.iter().any(|&v| sphere.positions[v as usize][2] <= 0.6));
        for params in [
            RepairParams {
                directions: 13.try_into().unwrap(),
                ..at(48)
            },
            RepairParams {
                closing: 2.try_into().unwrap(),
                ..at(48)
            },
        ] {
            let out = repair(&sphere, &params).unwrap();
            let check = check_manifold(&out.mesh);
            assert!(check.is_closed_manifold(), "{params:?}: {check:?}");
        }
    }

    #[test]
    fn a_small_loose_triangle_is_a_shell_not_voted_on() {
        // A sphere and, beside it, a triangle far smaller than a wide hole.
        let mut mesh = shapes::icosphere(2);
        let base = mesh.positions.len() as u32;
        mesh.positions
            .extend([[1.5, 0.0, 0.0], [1.55, 0.0, 0.0], [1.5, 0.05, 0.0]]);
        mesh.faces.push([base, base + 1, base + 2]);
        let out = voxel(&mesh, 64);
        assert_eq!(out.report.shell_components, 1, "{:?}", out.report);
        assert!(morphoseg_mesh::topology::analyze(&out.mesh).closed);
    }

    #[test]
    fn a_surface_past_the_face_budget_is_extracted_on_a_coarser_grid() {
        let sphere = shapes::icosphere(3);
        let free = voxel(&sphere, 64);
        assert_eq!(free.report.resolution, 64);
        let budget = free.report.extracted_faces / 3;
        let bounded = repair_within(&sphere, &at(64), budget).unwrap();
        assert!(bounded.report.resolution < 64, "{:?}", bounded.report);
        assert!(bounded.report.extracted_faces <= budget);
        assert!(morphoseg_mesh::topology::analyze(&bounded.mesh).closed);
    }

    #[test]
    fn resolution_out_of_range_cannot_be_asked_for() {
        for resolution in [0, 513, 4096] {
            assert_eq!(
                crate::Resolution::try_from(resolution).unwrap_err(),
                format!("must be {}", crate::Resolution::RULE)
            );
        }
    }

    #[test]
    fn same_input_same_output_on_one_and_two_threads() {
        let mut sphere = shapes::icosphere(3);
        sphere
            .faces
            .retain(|f| f.iter().any(|&v| sphere.positions[v as usize][2] <= 0.7));
        let run = |threads| morphoseg_test_support::on_threads(threads, || voxel(&sphere, 40));
        let (one, two) = (run(1), run(2));
        assert_eq!(one.mesh, two.mesh);
        assert_eq!(one.provenance, two.provenance);
        let _ = volume(&one.mesh);
    }
}
