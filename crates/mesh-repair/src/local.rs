//! The local repair: keeps the input's faces and fixes what can be fixed around them.
//!
//! 1. Weld coincident vertices; mend zero-area faces (a cap's two close corners merged, the
//!    face across a needle split at its apex) so that closed stays closed; drop degenerate and
//!    duplicate faces.
//! 2. Pair the faces around every edge: two faces on a manifold edge; on a non-manifold edge
//!    the faces in angular order, each with the neighbour on its inner side, so that two solids
//!    touching along an edge stay two closed sheets.
//! 3. Cut: every vertex gets one copy per fan of faces joined through paired edges.
//! 4. Orient: faces of a component agree across their shared edges; closed components point
//!    outward (positive volume), open ones keep the winding most of their faces had.
//! 5. Optionally fill boundary loops up to a width (the diagonal of the loop's bounding box; a
//!    fan from the loop's centroid).
//!
//! Every output face is one input face, in input order (a face split to mend a needle twice),
//! or a fill face that maps to none.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{cross, dot, norm, normalize, sub};
use morphoseg_mesh::provenance::{FaceProvenance, NO_FACE};
use morphoseg_mesh::spatial::FaceIndex;
use morphoseg_mesh::topology::{EdgeTable, NO_EDGE};
use morphoseg_mesh::union_find::UnionFind;

use crate::manifold::component_volumes;
use crate::weld::{Cleaned, clean};
use crate::{RepairError, RepairParams, RepairReport, Repaired, check_input};

/// The local repair's lengths on the mesh it repairs: the fractions of the diagonal in
/// [`RepairParams`] resolved on that mesh (at its unit scale), never across a crate boundary.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct LocalLengths {
    /// Vertices closer than this are merged (0: only bit-identical positions).
    pub weld_tolerance: f64,
    /// Boundary loops at most this wide (the diagonal of their bounding box, in mesh units)
    /// are filled (0: none).
    pub max_hole: f64,
}

impl LocalLengths {
    /// `params.weld` and `params.fill_holes` as lengths on `mesh`.
    pub(crate) fn on(mesh: &Mesh, params: &RepairParams) -> Self {
        let diagonal = mesh.diagonal();
        Self {
            weld_tolerance: params.weld.get() * diagonal,
            max_hole: params.fill_holes.get() * diagonal,
        }
    }
}

const NO_SIDE: u32 = u32::MAX;

pub(crate) fn repair(mesh: &Mesh, params: &LocalLengths) -> Result<Repaired, RepairError> {
    check_input(mesh)?;
    let mut report = RepairReport {
        method: "local",
        ..RepairReport::default()
    };
    // 1. Weld, drop degenerate and duplicate faces.
    let cleaned = report.time("weld and drop", |_| clean(mesh, params.weld_tolerance));
    report.welded_vertices = cleaned.welded;
    report.degenerate_faces = cleaned.degenerate;
    report.duplicate_faces = cleaned.duplicates;
    let Cleaned {
        mesh: Mesh {
            mut positions,
            mut faces,
        },
        kept,
        duplicate_of,
        ..
    } = cleaned;
    // 2.–3. Pair faces at edges and cut vertices into fans.
    report.time("cut into sheets", |report| {
        cut_into_sheets(&mut positions, &mut faces, report);
    });
    // 4. Orient.
    report.time("orient", |report| {
        report.flipped_faces = orient(&positions, &mut faces);
    });
    let mut out = Mesh { positions, faces };
    // 5. Fill holes.
    if params.max_hole > 0.0 {
        report.time("fill holes", |report| {
            let (holes, added) = fill_holes(&mut out, params.max_hole);
            report.filled_holes = holes;
            report.fill_faces = added;
        });
    }
    let out = compact(&out);
    // The map: kept faces are themselves; a dropped duplicate speaks through its twin, a
    // dropped degenerate face through the nearest kept face.
    let provenance = report.time("face map", |_| {
        let mut output_of_input = vec![NO_FACE; mesh.faces.len()];
        for (w, &f) in kept.iter().enumerate() {
            output_of_input[f as usize] = w as u32;
        }
        // Built only when a face was dropped (never on a clean mesh).
        let mut index = None;
        for f in 0..mesh.faces.len() {
            if output_of_input[f] != NO_FACE {
                continue;
            }
            let twin = duplicate_of[f].map_or(NO_FACE, |g| output_of_input[g as usize]);
            output_of_input[f] = if twin == NO_FACE {
                let [a, b, c] = mesh.triangle(f);
                let centroid = std::array::from_fn(|i| (a[i] + b[i] + c[i]) / 3.0);
                index
                    .get_or_insert_with(|| FaceIndex::new(&out))
                    .closest(centroid)
                    .map_or(0, |(g, _)| g)
            } else {
                twin
            };
        }
        let mut input_of_face = kept.clone();
        input_of_face.resize(out.faces.len(), NO_FACE);
        FaceProvenance {
            input_faces: mesh.faces.len() as u32,
            input_of_face,
            face_of_input: output_of_input,
        }
    });
    let provenance = if provenance
        .input_of_face
        .iter()
        .enumerate()
        .all(|(w, &f)| w as u32 == f)
        && provenance.input_of_face.len() == mesh.faces.len()
    {
        FaceProvenance::identity(mesh.faces.len())
    } else {
        provenance
    };
    Ok(Repaired {
        mesh: out,
        provenance,
        report,
    })
}

/// The other vertex of side `s` (`3f + k`: from corner `k` to corner `k + 1`).
fn side_vertices(faces: &[[u32; 3]], s: u32) -> [u32; 2] {
    let f = faces[s as usize / 3];
    let k = s as usize % 3;
    [f[k], f[(k + 1) % 3]]
}

/// Pairs the sides of every edge (`partner[s]`, or [`NO_SIDE`] on a boundary) and cuts each
/// vertex into one copy per fan. A fan can go around a vertex and join two pairs of a
/// non-manifold edge again; such an edge is then cut outright (none of its sides paired) and
/// the vertices are split again, until every edge has at most two faces.
fn cut_into_sheets(
    positions: &mut Vec<[f64; 3]>,
    faces: &mut [[u32; 3]],
    report: &mut RepairReport,
) {
    let mut cut = vec![false; faces.len() * 3];
    for round in 0..16 {
        let table = edge_table(positions, faces);
        let mut partner = vec![NO_SIDE; faces.len() * 3];
        for e in 0..table.len() {
            let all = table.sides(e);
            if round == 0 && all.len() > 2 {
                report.nonmanifold_edges += 1;
            }
            let sides: Vec<u32> = all.iter().copied().filter(|&s| !cut[s as usize]).collect();
            match sides.len() {
                0 | 1 => {}
                2 => {
                    partner[sides[0] as usize] = sides[1];
                    partner[sides[1] as usize] = sides[0];
                }
                _ => {
                    for (s, t) in pair_around_edge(positions, faces, table.edges[e], &sides) {
                        partner[s as usize] = t;
                        partner[t as usize] = s;
                    }
                }
            }
        }
        report.split_vertices += split_fans(positions, faces, &partner);
        let table = edge_table(positions, faces);
        let mut crowded = false;
        for e in 0..table.len() {
            let sides = table.sides(e);
            if sides.len() > 2 {
                crowded = true;
                for &s in sides {
                    cut[s as usize] = true;
                }
            }
        }
        if !crowded {
            return;
        }
    }
}

fn edge_table(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> EdgeTable {
    EdgeTable::new(&Mesh {
        positions: vec![[0.0; 3]; positions.len()],
        faces: faces.to_vec(),
    })
}

/// Pairs the faces around a non-manifold edge `[a, b]`: sorted by angle about the edge, each
/// face is paired with its neighbour on the side its normal does not point to (the inside of a
/// solid), choosing the rotation that gives the most such pairs (ties: the first).
fn pair_around_edge(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    [a, b]: [u32; 2],
    sides: &[u32],
) -> Vec<(u32, u32)> {
    let (pa, pb) = (positions[a as usize], positions[b as usize]);
    let axis = normalize(sub(pb, pa));
    let reference = {
        let helper = if axis[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        normalize(cross(axis, helper))
    };
    let binormal = cross(axis, reference);
    // (angle, side, inside lies toward increasing angle)
    let mut around: Vec<(f64, u32, bool)> = sides
        .iter()
        .map(|&s| {
            let f = faces[s as usize / 3];
            let c = f[(s as usize % 3 + 2) % 3];
            let w = sub(positions[c as usize], pa);
            let w = sub(w, morphoseg_mesh::mesh::scale(axis, dot(w, axis)));
            let angle = dot(w, binormal).atan2(dot(w, reference));
            let [p, q, r] = f.map(|v| positions[v as usize]);
            let normal = cross(sub(q, p), sub(r, p));
            let increasing = cross(axis, normalize(w));
            (angle, s, dot(normal, increasing) < 0.0)
        })
        .collect();
    around.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let k = around.len();
    let mut best: Option<(usize, Vec<(u32, u32)>)> = None;
    for start in 0..k.min(if k.is_multiple_of(2) { 2 } else { k }) {
        let mut pairs = Vec::new();
        let mut score = 0;
        let mut i = 0;
        while i + 1 < k {
            let (x, y) = (around[(start + i) % k], around[(start + i + 1) % k]);
            // A solid wedge: x's inside faces y and y's inside faces x.
            if x.2 && !y.2 {
                score += 1;
            }
            pairs.push((x.1, y.1));
            i += 2;
        }
        if best.as_ref().is_none_or(|(s, _)| score > *s) {
            best = Some((score, pairs));
        }
    }
    best.map(|(_, pairs)| pairs).unwrap_or_default()
}

/// Gives every vertex one copy per fan (faces around it joined through paired sides); the
/// first fan keeps the vertex. Returns the copies made.
fn split_fans(positions: &mut Vec<[f64; 3]>, faces: &mut [[u32; 3]], partner: &[u32]) -> usize {
    let mut corners = UnionFind::new(faces.len() * 3);
    let corner = |faces: &[[u32; 3]], f: usize, v: u32| {
        let k = faces[f].iter().position(|&x| x == v).unwrap_or(0);
        (3 * f + k) as u32
    };
    for (s, &t) in partner.iter().enumerate() {
        if t == NO_SIDE || (t as usize) < s {
            continue;
        }
        let [a, b] = side_vertices(faces, s as u32);
        let (f, g) = (s / 3, t as usize / 3);
        for v in [a, b] {
            corners.union(corner(faces, f, v), corner(faces, g, v));
        }
    }
    // The first root seen for a vertex keeps it; every other root gets a new copy.
    let mut owner = vec![u32::MAX; positions.len()];
    let mut copy_of_root = rustc_hash::FxHashMap::default();
    let mut copies = 0;
    for f in 0..faces.len() {
        for k in 0..3 {
            let v = faces[f][k];
            let root = corners.find((3 * f + k) as u32);
            if owner[v as usize] == u32::MAX {
                owner[v as usize] = root;
            } else if owner[v as usize] != root {
                let new = *copy_of_root.entry(root).or_insert_with(|| {
                    positions.push(positions[v as usize]);
                    copies += 1;
                    positions.len() as u32 - 1
                });
                faces[f][k] = new;
            }
        }
    }
    copies
}

/// Makes the winding agree across shared edges per component (breadth first from its first
/// face); closed components end up with positive volume, open ones with the winding of most of
/// their faces. Returns how many faces were flipped.
fn orient(positions: &[[f64; 3]], faces: &mut [[u32; 3]]) -> usize {
    let mesh = Mesh {
        positions: positions.to_vec(),
        faces: faces.to_vec(),
    };
    let table = EdgeTable::new(&mesh);
    let face_edges = table.face_edges();
    let n = faces.len();
    let mut flip = vec![false; n];
    let mut seen = vec![false; n];
    let mut component = vec![u32::MAX; n];
    let mut components: Vec<(Vec<u32>, bool)> = Vec::new(); // (faces, closed)
    let mut queue = std::collections::VecDeque::new();
    for start in 0..n {
        if seen[start] {
            continue;
        }
        let id = components.len() as u32;
        let mut members = Vec::new();
        let mut closed = true;
        seen[start] = true;
        queue.push_back(start);
        while let Some(f) = queue.pop_front() {
            component[f] = id;
            members.push(f as u32);
            for k in 0..3 {
                let e = face_edges[f][k];
                if e == NO_EDGE {
                    continue;
                }
                let sides = table.sides(e as usize);
                if sides.len() != 2 {
                    closed = false;
                    continue;
                }
                let other = if sides[0] as usize / 3 == f {
                    sides[1]
                } else {
                    sides[0]
                };
                let g = other as usize / 3;
                // Same direction along the edge means one of the two must flip.
                let same = side_vertices(faces, (3 * f + k) as u32) == side_vertices(faces, other);
                if !seen[g] {
                    seen[g] = true;
                    flip[g] = flip[f] ^ same;
                    queue.push_back(g);
                }
            }
        }
        components.push((members, closed));
    }
    for (members, closed) in &components {
        let flipped = members.iter().filter(|&&f| flip[f as usize]).count();
        let reverse = if *closed {
            // About a vertex of the component, so far-away meshes keep their precision.
            let origin = positions[faces[members[0] as usize][0] as usize];
            let volume: f64 = members
                .iter()
                .map(|&f| {
                    let [a, b, c] = oriented(positions, faces[f as usize], flip[f as usize])
                        .map(|p| sub(p, origin));
                    dot(a, cross(b, c))
                })
                .sum();
            volume < 0.0
        } else {
            2 * flipped > members.len()
        };
        if reverse {
            for &f in members {
                flip[f as usize] = !flip[f as usize];
            }
        }
    }
    let mut count = 0;
    for (f, face) in faces.iter_mut().enumerate() {
        if flip[f] {
            face.swap(1, 2);
            count += 1;
        }
    }
    debug_assert!(
        component_volumes(&Mesh {
            positions: positions.to_vec(),
            faces: faces.to_vec()
        })
        .iter()
        .all(|v| v.is_finite())
    );
    count
}

fn oriented(positions: &[[f64; 3]], face: [u32; 3], flip: bool) -> [[f64; 3]; 3] {
    let [a, b, c] = face.map(|v| positions[v as usize]);
    if flip { [a, c, b] } else { [a, b, c] }
}

/// Fills boundary loops of length at most `max_length` with a fan from the loop's centroid.
/// Returns (holes filled, faces added).
fn fill_holes(mesh: &mut Mesh, max_width: f64) -> (usize, usize) {
    let table = EdgeTable::new(mesh);
    // Boundary sides, and for each vertex the boundary side leaving it (one per vertex on a
    // manifold boundary).
    let mut next_side = vec![NO_SIDE; mesh.positions.len()];
    let mut boundary = Vec::new();
    for e in 0..table.len() {
        if let [s] = table.sides(e) {
            let [a, _] = side_vertices(&mesh.faces, *s);
            next_side[a as usize] = *s;
            boundary.push(*s);
        }
    }
    let mut used = vec![false; mesh.faces.len() * 3];
    let (mut holes, mut added) = (0, 0);
    for &start in &boundary {
        if used[start as usize] {
            continue;
        }
        // Walk the loop: the hole runs against the faces' winding.
        let mut loop_vertices = Vec::new();
        let mut s = start;
        let mut closed = false;
        for _ in 0..=boundary.len() {
            used[s as usize] = true;
            let [a, b] = side_vertices(&mesh.faces, s);
            loop_vertices.push(a);
            let next = next_side[b as usize];
            if next == NO_SIDE {
                break;
            }
            if next == start {
                closed = true;
                break;
            }
            if used[next as usize] {
                break;
            }
            s = next;
        }
        // A hole is measured by its width, so that a fraction of 1 of the mesh's diagonal
        // (which bounds every loop's box) fills every hole; a perimeter would leave a round
        // hole wider than a third of the diagonal open at 1.
        let (lo, hi) = loop_vertices.iter().fold(
            ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |(lo, hi), &v| {
                let p = mesh.positions[v as usize];
                (
                    std::array::from_fn(|i| lo[i].min(p[i])),
                    std::array::from_fn(|i| hi[i].max(p[i])),
                )
            },
        );
        if !closed || loop_vertices.len() < 3 || norm(sub(hi, lo)) > max_width {
            continue;
        }
        let count = loop_vertices.len() as f64;
        let centroid = std::array::from_fn(|i| {
            loop_vertices
                .iter()
                .map(|&v| mesh.positions[v as usize][i])
                .sum::<f64>()
                / count
        });
        mesh.positions.push(centroid);
        let c = mesh.positions.len() as u32 - 1;
        for i in 0..loop_vertices.len() {
            let (a, b) = (
                loop_vertices[i],
                loop_vertices[(i + 1) % loop_vertices.len()],
            );
            mesh.faces.push([b, a, c]);
            added += 1;
        }
        holes += 1;
    }
    (holes, added)
}

/// Drops unreferenced vertices, keeping the others in order.
fn compact(mesh: &Mesh) -> Mesh {
    let mut new_index = vec![u32::MAX; mesh.positions.len()];
    for f in &mesh.faces {
        for &v in f {
            new_index[v as usize] = 0;
        }
    }
    let mut positions = Vec::with_capacity(mesh.positions.len());
    for (v, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = positions.len() as u32;
            positions.push(mesh.positions[v]);
        }
    }
    let faces = mesh
        .faces
        .iter()
        .map(|f| f.map(|v| new_index[v as usize]))
        .collect();
    Mesh { positions, faces }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check_manifold;
    use morphoseg_test_support::shapes;

    fn local(mesh: &Mesh) -> Repaired {
        repair(mesh, &LocalLengths::default()).unwrap()
    }

    #[test]
    fn a_clean_mesh_comes_back_unchanged() {
        let sphere = shapes::icosphere(2);
        let out = local(&sphere);
        assert_eq!(out.mesh, sphere);
        assert!(out.provenance.is_identity());
        assert_eq!(out.report.flipped_faces, 0);
    }

    #[test]
    fn welds_drops_and_orients() {
        // A tetrahedron as an unwelded soup with one face flipped, one duplicated and one
        // degenerate face added.
        let tet = shapes::tetrahedron();
        let mut soup = Mesh::default();
        for (i, f) in tet.faces.iter().enumerate() {
            let base = soup.positions.len() as u32;
            for &v in f {
                soup.positions.push(tet.positions[v as usize]);
            }
            soup.faces.push(if i == 2 {
                [base, base + 2, base + 1]
            } else {
                [base, base + 1, base + 2]
            });
        }
        soup.faces.push(soup.faces[0]);
        soup.faces.push([0, 0, 1]);
        let out = local(&soup);
        assert_eq!(out.report.welded_vertices, 8);
        assert_eq!(out.report.duplicate_faces, 1);
        assert_eq!(out.report.degenerate_faces, 1);
        assert_eq!(out.report.flipped_faces, 1);
        assert_eq!(out.mesh.faces.len(), 4);
        assert_eq!(out.mesh.positions.len(), 4);
        assert!(check_manifold(&out.mesh).is_closed_manifold());
        // The duplicate speaks through its twin; every kept face is itself.
        assert_eq!(out.provenance.input_of_face, vec![0, 1, 2, 3]);
        assert_eq!(out.provenance.face_of_input[4], 0);
        assert!(out.provenance.face_of_input[5] < 4);
        out.provenance.validate(4).unwrap();
    }

    #[test]
    fn an_inside_out_closed_mesh_is_turned_outward() {
        let mut tet = shapes::tetrahedron();
        for f in &mut tet.faces {
            f.swap(1, 2);
        }
        let out = local(&tet);
        assert_eq!(out.report.flipped_faces, 4);
        assert!(check_manifold(&out.mesh).is_closed_manifold());
    }

    /// A unit cube of triangles.
    fn cube(offset: [f64; 3]) -> Mesh {
        shapes::axis_cube(offset, 1.0)
    }

    fn union(a: &Mesh, b: &Mesh) -> Mesh {
        let mut m = a.clone();
        shapes::append(&mut m, b);
        m
    }

    #[test]
    fn two_cubes_touching_along_an_edge_become_two_closed_sheets() {
        // The bowtie: welded, the shared edge has four faces.
        let bowtie = union(&cube([0.0; 3]), &cube([1.0, 1.0, 0.0]));
        assert!(check_manifold(&cube([0.0; 3])).is_closed_manifold());
        let out = local(&bowtie);
        assert_eq!(out.report.nonmanifold_edges, 1);
        assert_eq!(out.report.split_vertices, 2);
        let check = check_manifold(&out.mesh);
        // By index every edge has two faces and every vertex one fan; by position the two
        // cubes still touch along the edge, as they do in the input.
        assert_eq!(check.topology.boundary_edges, 0, "{check:?}");
        let by_index = morphoseg_mesh::topology::analyze(&out.mesh);
        assert!(
            by_index.closed && by_index.manifold && by_index.oriented,
            "{by_index:?}"
        );
        assert_eq!(by_index.components, 2);
        assert!((check.volume - 2.0).abs() < 1e-12);
        assert_eq!(out.mesh.faces.len(), 24);
    }

    #[test]
    fn joined_tetrahedra_keep_one_closed_tetrahedron_and_an_open_one() {
        // Two tetrahedra sharing a face, written with the shared face twice.
        let tet = shapes::tetrahedron();
        let mut m = tet.clone();
        m.positions.push([1.0, 1.0, 1.0]);
        // The second tetrahedron on the far side of face [1, 2, 3].
        m.faces.extend([[1, 2, 4], [2, 3, 4], [3, 1, 4], [1, 3, 2]]);
        let out = local(&m);
        assert_eq!(out.report.duplicate_faces, 1);
        assert_eq!(out.report.nonmanifold_edges, 3);
        let t = morphoseg_mesh::topology::analyze(&out.mesh);
        assert!(t.manifold && t.oriented, "{t:?}");
        assert_eq!(t.components, 2);
        assert_eq!(t.boundary_edges, 3);
    }

    #[test]
    fn holes_up_to_a_length_are_filled() {
        let mut sphere = shapes::icosphere(2);
        let top = sphere
            .faces
            .iter()
            .position(|f| f.iter().all(|&v| sphere.positions[v as usize][2] > 0.5))
            .unwrap();
        sphere.faces.remove(top);
        let filled = repair(
            &sphere,
            &LocalLengths {
                max_hole: 10.0,
                ..LocalLengths::default()
            },
        )
        .unwrap();
        assert_eq!(filled.report.filled_holes, 1);
        assert_eq!(filled.report.fill_faces, 3);
        assert!(check_manifold(&filled.mesh).is_closed_manifold());
        assert_eq!(*filled.provenance.input_of_face.last().unwrap(), NO_FACE);
        let open = repair(
            &sphere,
            &LocalLengths {
                max_hole: 0.01,
                ..LocalLengths::default()
            },
        )
        .unwrap();
        assert_eq!(open.report.filled_holes, 0);
    }

    /// Issue 20 (case 22): a hole wider than a third of the diagonal (its rim longer than the
    /// diagonal) is filled at a fraction of 1, which means every hole.
    #[test]
    fn a_fraction_of_one_fills_a_wide_hole() {
        let mut sphere = shapes::icosphere(3);
        sphere
            .faces
            .retain(|f| !f.iter().all(|&v| sphere.positions[v as usize][2] > -0.2));
        let diagonal = sphere.diagonal();
        let filled = repair(
            &sphere,
            &LocalLengths {
                max_hole: diagonal,
                ..LocalLengths::default()
            },
        )
        .unwrap();
        assert_eq!(filled.report.filled_holes, 1);
        assert!(check_manifold(&filled.mesh).is_closed_manifold());
    }

    #[test]
    fn a_needle_is_mended_by_splitting_the_face_across_it_so_closed_stays_closed() {
        // Vertex 6 on edge 0–2: face 0 split in two at it, closed by the needle [6, 0, 2].
        let mut mesh = shapes::octahedron();
        mesh.positions.push([0.5, 0.5, 0.0]);
        mesh.faces[0] = [0, 6, 4];
        mesh.faces.push([6, 2, 4]);
        mesh.faces.push([6, 0, 2]);
        assert!(morphoseg_mesh::topology::analyze(&mesh).closed);
        let out = local(&mesh);
        let after = morphoseg_mesh::topology::analyze(&out.mesh);
        assert!(after.closed && after.manifold, "{after:?}");
        assert_eq!(out.report.degenerate_faces, 1);
        // The face across the needle's long edge (input face 4) is now two faces.
        assert_eq!(out.mesh.faces.len(), 10);
        assert_eq!(
            out.provenance
                .input_of_face
                .iter()
                .filter(|&&f| f == 4)
                .count(),
            2
        );
        assert!((out.mesh.area() - shapes::octahedron().area()).abs() < 1e-12);
    }

    #[test]
    fn a_cap_is_mended_by_merging_its_two_close_corners_so_closed_stays_closed() {
        // Vertex 4 split into 4 and 6 (1e-14 apart), the gap closed by two caps.
        let mut mesh = shapes::octahedron();
        mesh.positions.push([0.0, 0.0, 1.0 + 1e-14]);
        mesh.faces[2] = [1, 3, 6];
        mesh.faces[3] = [3, 0, 6];
        mesh.faces.push([6, 0, 4]);
        mesh.faces.push([4, 1, 6]);
        assert!(morphoseg_mesh::topology::analyze(&mesh).closed);
        let out = local(&mesh);
        let after = morphoseg_mesh::topology::analyze(&out.mesh);
        assert!(after.closed && after.manifold, "{after:?}");
        assert_eq!(out.mesh.faces.len(), 8);
        assert_eq!(out.report.degenerate_faces, 2);
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        assert_eq!(
            repair(&Mesh::default(), &LocalLengths::default()),
            Err(RepairError::NoFaces(0))
        );
        let flat = Mesh {
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            faces: vec![[0, 1, 2], [0, 0, 1]],
        };
        assert_eq!(
            repair(&flat, &LocalLengths::default()),
            Err(RepairError::OnlyDegenerateFaces(2))
        );
        let nan = Mesh {
            positions: vec![[f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            faces: vec![[0, 1, 2]],
        };
        assert!(matches!(
            repair(&nan, &LocalLengths::default()),
            Err(RepairError::InvalidMesh(_))
        ));
    }
}
