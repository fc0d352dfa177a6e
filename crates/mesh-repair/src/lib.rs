//! Turns defective triangle meshes into 2-manifolds: a local repair that keeps the input's faces,
//! and a volumetric one (parity-vote voxelization, manifold marching cubes, Taubin smoothing,
//! quadric decimation) that always closes them, each with a map back to the input's faces.
//!
//! - [`local`] welds coincident vertices, drops degenerate and duplicate faces, cuts
//!   non-manifold edges and vertices into manifold sheets (one copy of a vertex per fan), makes
//!   the winding consistent per component (outward on closed ones) and optionally fills holes.
//!   Every output face is one input face (or a fill face).
//! - [`voxel`] classifies a grid by exact parity counts along rays with a vote over directions
//!   (closed components on their own, united; open sheets kept as thin shells), extracts the
//!   boundary with marching cubes that is 2-manifold by construction, smooths it (Taubin λ|μ)
//!   and decimates it (quadric error, link condition, no normal flips). Every output face maps
//!   to the nearest input face and every input face to the nearest output face.
//!
//! A pure function of a mesh and parameters: no IO, no printing, no other stage crate (a caller
//! may watch the steps go by with [`observing_steps`]).

mod clean;
mod local;
mod manifold;
mod params;
mod smooth;
mod voxel;
mod weld;

pub mod decimate;

pub use manifold::{ManifoldCheck, check_manifold};
pub use params::{
    ClosingRadius, RayDirections, RepairMode, RepairParams, Resolution, TargetFaces, TaubinSteps,
};
pub use voxel::MIN_TARGET_FACES;

use local::LocalLengths;
use morphoseg_mesh::Mesh;
use morphoseg_mesh::provenance::FaceProvenance;

/// A repaired mesh and where its faces come from.
#[derive(Clone, Debug, PartialEq)]
pub struct Repaired {
    /// The repaired mesh.
    pub mesh: Mesh,
    /// Its faces ↔ the input mesh's faces (`input_faces` = the input's face count).
    pub provenance: FaceProvenance,
    /// What was done.
    pub report: RepairReport,
}

/// Counts and timings of a repair.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RepairReport {
    /// `local` or `voxel`.
    pub method: &'static str,
    /// Vertices merged into an earlier one at the same position (or within the tolerance).
    pub welded_vertices: usize,
    /// Faces dropped because they have no area.
    pub degenerate_faces: usize,
    /// Faces dropped because an earlier face has the same vertices.
    pub duplicate_faces: usize,
    /// Mesh edges that had more than two faces.
    pub nonmanifold_edges: usize,
    /// Vertex copies made to cut non-manifold edges and vertices into sheets.
    pub split_vertices: usize,
    /// Faces whose winding was reversed.
    pub flipped_faces: usize,
    /// Holes closed, and the faces added to close them.
    pub filled_holes: usize,
    /// Faces added to fill holes (they map to no input face).
    pub fill_faces: usize,
    /// Voxel method: the resolution used (below the one asked for when the surface would pass
    /// [`voxel::MAX_EXTRACTED_FACES`]).
    pub resolution: u32,
    /// Voxel method: cells of the grid along x, y, z.
    pub grid: [u32; 3],
    /// Voxel method: edge length of a cell.
    pub cell_size: f64,
    /// Voxel method: input components classified as closed manifolds (each on its own) and
    /// as open (together, by the vote).
    pub closed_components: usize,
    /// See `closed_components`.
    pub open_components: usize,
    /// Voxel method: faces of the marching-cubes surface before decimation.
    pub extracted_faces: usize,
    /// Voxel method: open components with a hole too wide to close, kept as shells.
    pub shell_components: usize,
    /// Voxel method: cavities filled and voxel-size islands far from the input removed.
    pub dropped_specks: usize,
    /// Wall-clock time of each step, in order.
    pub steps: Vec<(&'static str, f64)>,
}

impl RepairReport {
    fn time<T>(&mut self, step: &'static str, f: impl FnOnce(&mut Self) -> T) -> T {
        // Cloned out first: an observer may itself repair (and so observe) without a borrow
        // of the cell still held.
        if let Some(observer) = STEP_OBSERVER.with_borrow(Clone::clone) {
            observer(step);
        }
        let started = std::time::Instant::now();
        let value = f(self);
        self.steps
            .push((step, started.elapsed().as_secs_f64() * 1e3));
        value
    }
}

/// What [`observing_steps`] is told.
type StepObserver = std::rc::Rc<dyn Fn(&str)>;

thread_local! {
    /// Told each step's name as it starts (see [`observing_steps`]).
    static STEP_OBSERVER: std::cell::RefCell<Option<StepObserver>> =
        const { std::cell::RefCell::new(None) };
}

/// Runs `f` with `observer` told the name of each repair step as it starts (`decimate`,
/// `face map`…) — a front end's progress line. Steps run on the calling thread, so the observer
/// is kept for this thread, for the duration of `f` only.
pub fn observing_steps<T>(observer: impl Fn(&str) + 'static, f: impl FnOnce() -> T) -> T {
    /// Puts the observer from before back, also when `f` unwinds (calls may nest).
    struct Restore(Option<StepObserver>);
    impl Drop for Restore {
        fn drop(&mut self) {
            STEP_OBSERVER.set(self.0.take());
        }
    }
    let _restore = Restore(STEP_OBSERVER.replace(Some(std::rc::Rc::new(observer))));
    f()
}

/// Why a mesh cannot be repaired.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RepairError {
    /// The mesh breaks a structural invariant (index out of range, NaN or infinite coordinate).
    #[error("invalid mesh: {0}")]
    InvalidMesh(#[from] morphoseg_mesh::InvariantError),
    /// Nothing to repair: vertices only (a point cloud), or nothing at all.
    #[error("{0} vertices and no faces: a point cloud, not a surface")]
    NoFaces(usize),
    /// Every face has zero area.
    #[error("all {0} faces are degenerate (zero area): there is no surface to repair")]
    OnlyDegenerateFaces(usize),
    /// The voxelization found nothing inside (cannot happen for a mesh with area; kept so
    /// that a future bug is an error, not an empty file).
    #[error("the voxelization at resolution {0} found nothing inside")]
    NothingInside(u32),
}

/// What [`repair`] did: the mesh the later stages work on when it differs from the input.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The repaired mesh and its face map onto the input's faces; `None` when the input is used
    /// as it is (asked for, or nothing to fix).
    pub repaired: Option<(Mesh, FaceProvenance)>,
    /// `none`, `local` or `voxel`: what the later stages see.
    pub method: &'static str,
    /// Why that method, in words.
    pub reason: String,
    /// Counts and step timings of the repair that ran (empty when none ran).
    pub report: RepairReport,
}

/// Repairs `mesh` as `params.repair` says (see [`RepairMode`]).
pub fn repair(mesh: &Mesh, params: &RepairParams) -> Result<Outcome, RepairError> {
    if let Some(outcome) = nothing_to_repair(mesh, params) {
        return Ok(outcome);
    }
    let (repaired, reason) = match params.repair {
        RepairMode::None => {
            return Ok(Outcome {
                repaired: None,
                method: "none",
                reason: "not asked for (repair = none)".into(),
                report: RepairReport::default(),
            });
        }
        RepairMode::Local => (local(mesh, params)?, "local: asked for".to_owned()),
        RepairMode::Voxel => (voxel(mesh, params)?, "voxel: asked for".to_owned()),
        RepairMode::Auto => auto(mesh, params)?,
    };
    let asked = params.resolution.get();
    let reason = if repaired.report.method == "voxel" && repaired.report.resolution < asked {
        format!(
            "{reason}; resolution lowered from {asked} to {} (the surface would pass {} faces)",
            repaired.report.resolution,
            voxel::MAX_EXTRACTED_FACES
        )
    } else {
        reason
    };
    let unchanged = repaired.provenance.is_identity() && repaired.mesh == *mesh;
    Ok(Outcome {
        method: if unchanged {
            "none"
        } else {
            repaired.report.method
        },
        reason,
        repaired: (!unchanged).then_some((repaired.mesh, repaired.provenance)),
        report: repaired.report,
    })
}

/// The outcome of `auto` or `local` on a mesh that one topology pass shows clean (see
/// [`clean::clean_components`]): what the full repair would say, without running it.
fn nothing_to_repair(mesh: &Mesh, params: &RepairParams) -> Option<Outcome> {
    let reason = match params.repair {
        RepairMode::Auto => "none needed: already a clean 2-manifold",
        RepairMode::Local => "local: asked for",
        RepairMode::Voxel | RepairMode::None => return None,
    };
    if params.weld.get() != 0.0 {
        return None;
    }
    let started = std::time::Instant::now();
    let (unit, _) = mesh.normalised();
    let components = clean::clean_components(&unit, params.fill_holes.get() > 0.0)?;
    if params.repair == RepairMode::Auto && components > SOUP_COMPONENTS {
        return None;
    }
    Some(Outcome {
        repaired: None,
        method: "none",
        reason: reason.to_owned(),
        report: RepairReport {
            method: "local",
            steps: vec![("check", started.elapsed().as_secs_f64() * 1e3)],
            ..RepairReport::default()
        },
    })
}

/// Runs `repair` on `mesh` at its unit scale (an exact power of two, so no squared length
/// under- or overflows at any scale) and brings the result back to the input's units.
fn at_unit_scale<T>(
    mesh: &Mesh,
    repair: impl FnOnce(&Mesh) -> Result<T, RepairError>,
    repaired: impl FnOnce(&mut T) -> &mut Repaired,
) -> Result<T, RepairError> {
    mesh.validate()?;
    let (unit, scale) = mesh.normalised();
    let mut result = repair(&unit)?;
    if scale != 1.0 {
        let r = repaired(&mut result);
        r.mesh = r.mesh.scaled(1.0 / scale);
        r.report.cell_size /= scale;
    }
    Ok(result)
}

/// Local repair results with more components than this are a soup of loose pieces (each would
/// be at least one region of a segmentation).
pub const SOUP_COMPONENTS: usize = 64;

/// The repair a segmentation wants: the local one (the identity on a clean mesh) when its
/// result is a 2-manifold that the cut did not break into more pieces than the welded input
/// had and that is not a soup; else the volumetric one. Returns the repair and why it was
/// chosen.
pub fn auto(mesh: &Mesh, params: &RepairParams) -> Result<(Repaired, String), RepairError> {
    at_unit_scale(
        mesh,
        |unit| auto_at_unit_scale(unit, params),
        |(repaired, _)| repaired,
    )
}

fn auto_at_unit_scale(
    mesh: &Mesh,
    params: &RepairParams,
) -> Result<(Repaired, String), RepairError> {
    let lengths = LocalLengths::on(mesh, params);
    let repaired = local::repair(mesh, &lengths)?;
    let after = morphoseg_mesh::topology::analyze(&repaired.mesh);
    let before = morphoseg_mesh::topology::analyze(&weld::clean(mesh, lengths.weld_tolerance).mesh)
        .components;
    let reason = if after.nonmanifold_edges > 0 || after.nonmanifold_vertices > 0 {
        Some(format!(
            "the local repair left {} non-manifold edges and {} vertices",
            after.nonmanifold_edges, after.nonmanifold_vertices
        ))
    } else if after.components > SOUP_COMPONENTS {
        Some(format!(
            "{} loose pieces after the local repair (a soup: more than {SOUP_COMPONENTS})",
            after.components
        ))
    } else if after.components > before {
        Some(format!(
            "cutting its non-manifold edges split it from {before} into {} pieces",
            after.components
        ))
    } else {
        None
    };
    match reason {
        Some(reason) => {
            // Freed first: on a large soup the voxel repair's peak would hold this copy too.
            drop(repaired);
            Ok((voxel::repair(mesh, params)?, format!("voxel: {reason}")))
        }
        None if repaired.provenance.is_identity() && repaired.mesh == *mesh => Ok((
            repaired,
            "none needed: already a clean 2-manifold".to_owned(),
        )),
        None => Ok((
            repaired,
            format!(
                "local: a 2-manifold in {} pieces after welding, dropping and cutting",
                after.components
            ),
        )),
    }
}

/// Distances between two surfaces, sampled at the vertices and face centroids of each.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Distances {
    /// Mean and largest distance from `a`'s samples to `b`.
    pub a_to_b: (f64, f64),
    /// Mean and largest distance from `b`'s samples to `a`.
    pub b_to_a: (f64, f64),
}

/// Sampled one-sided distances both ways between `a` and `b` (both with faces).
#[must_use]
pub fn surface_distances(a: &Mesh, b: &Mesh) -> Distances {
    use morphoseg_mesh::spatial::FaceIndex;
    let samples = |m: &Mesh| -> Vec<[f64; 3]> {
        let mut points: Vec<[f64; 3]> = m
            .faces
            .iter()
            .flatten()
            .map(|&v| m.positions[v as usize])
            .collect();
        points.sort_by(|x, y| {
            x.iter()
                .zip(y)
                .fold(std::cmp::Ordering::Equal, |o, (p, q)| {
                    o.then(p.total_cmp(q))
                })
        });
        points.dedup();
        points.extend((0..m.faces.len()).map(|f| {
            let [x, y, z] = m.triangle(f);
            std::array::from_fn(|i| (x[i] + y[i] + z[i]) / 3.0)
        }));
        points
    };
    let one_way = |from: &Mesh, to: &Mesh| {
        let distances: Vec<f64> = FaceIndex::new(to)
            .closest_many(&samples(from))
            .into_iter()
            .map(|hit| hit.map_or(f64::INFINITY, |(_, d)| d))
            .collect();
        let n = distances.len().max(1) as f64;
        (
            distances.iter().sum::<f64>() / n,
            distances.iter().copied().fold(0.0, f64::max),
        )
    };
    Distances {
        a_to_b: one_way(a, b),
        b_to_a: one_way(b, a),
    }
}

/// The local repair (see the crate documentation), with `params.weld` and
/// `params.fill_holes`.
pub fn local(mesh: &Mesh, params: &RepairParams) -> Result<Repaired, RepairError> {
    at_unit_scale(
        mesh,
        |unit| local::repair(unit, &LocalLengths::on(unit, params)),
        |r| r,
    )
}

/// The volumetric repair (see the crate documentation), with the voxel options of `params`.
pub fn voxel(mesh: &Mesh, params: &RepairParams) -> Result<Repaired, RepairError> {
    at_unit_scale(mesh, |unit| voxel::repair(unit, params), |r| r)
}

/// Checks that `mesh` can be repaired at all: valid, with at least one face of positive area.
fn check_input(mesh: &Mesh) -> Result<(), RepairError> {
    mesh.validate()?;
    if mesh.faces.is_empty() {
        return Err(RepairError::NoFaces(mesh.positions.len()));
    }
    let threshold = weld::degenerate_area(mesh);
    if (0..mesh.faces.len()).all(|f| weld::is_degenerate(mesh, f, threshold)) {
        return Err(RepairError::OnlyDegenerateFaces(mesh.faces.len()));
    }
    Ok(())
}

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::rc::Rc;

    use super::*;

    #[test]
    fn an_observer_sees_every_step_in_order_and_only_while_it_is_set() {
        // Three faces on one edge: the local repair cuts it, and the voxel repair runs too.
        let mesh = morphoseg_test_support::shapes::three_faces_on_one_edge();
        let params = RepairParams {
            repair: RepairMode::Voxel,
            resolution: 16i64.try_into().unwrap(),
            ..RepairParams::default()
        };
        let seen = Rc::new(RefCell::new(Vec::new()));
        let log = Rc::clone(&seen);
        let outcome = observing_steps(
            move |step: &str| log.borrow_mut().push(step.to_owned()),
            || repair(&mesh, &params),
        )
        .unwrap();
        let steps: Vec<String> = outcome
            .report
            .steps
            .iter()
            .map(|(name, _)| (*name).to_owned())
            .collect();
        assert!(steps.contains(&"decimate".to_owned()), "{steps:?}");
        assert_eq!(*seen.borrow(), steps);
        // Gone once the call returned.
        let before = seen.borrow().len();
        repair(&mesh, &params).unwrap();
        assert_eq!(seen.borrow().len(), before);
        // Nested: the inner observer sees the inner repair, then the outer one is back; an
        // observer may itself repair.
        let (outer, inner) = (Rc::new(RefCell::new(0)), Rc::new(RefCell::new(0)));
        let (o, i) = (Rc::clone(&outer), Rc::clone(&inner));
        let nested = mesh.clone();
        let nested_params = params.clone();
        observing_steps(
            move |_: &str| *o.borrow_mut() += 1,
            || {
                observing_steps(
                    move |_: &str| {
                        *i.borrow_mut() += 1;
                        if *i.borrow() == 1 {
                            repair(&nested, &nested_params).unwrap();
                        }
                    },
                    || repair(&mesh, &params).unwrap(),
                );
                let after_inner = *outer.borrow();
                repair(&mesh, &params).unwrap();
                assert!(*outer.borrow() > after_inner);
            },
        );
        assert_eq!(*inner.borrow(), 2 * steps.len());
    }
}
