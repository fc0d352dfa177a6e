//! Principal curvatures per vertex: what the curvature stage computes and the graph stage reads.

use crate::{InvariantError, check_len};

/// Per-vertex principal curvatures, written by the curvature stage.
///
/// Signed, `kmax[v] ≥ kmin[v]`, positive on convex surfaces with outward faces (unit sphere:
/// both +1), in inverse file units.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct CurvatureField {
    /// #V maximal principal curvature.
    pub kmax: Vec<f64>,
    /// #V minimal principal curvature.
    pub kmin: Vec<f64>,
    /// #V unit direction of `kmax` (zero where undefined).
    pub dir_max: Vec<[f64; 3]>,
    /// #V unit direction of `kmin`, `normal × dir_max` (zero where undefined).
    pub dir_min: Vec<[f64; 3]>,
    /// #V unit vertex normal used by the estimator (zero where undefined).
    pub normals: Vec<[f64; 3]>,
}

impl CurvatureField {
    /// The field with vertex `v` taking vertex `index[v]`'s values: the field of a renumbered
    /// mesh carried back to another numbering (see [`crate::locality`]).
    #[must_use]
    pub fn gathered(&self, index: &[u32]) -> Self {
        use crate::locality::gather;
        Self {
            kmax: gather(&self.kmax, index),
            kmin: gather(&self.kmin, index),
            dir_max: gather(&self.dir_max, index),
            dir_min: gather(&self.dir_min, index),
            normals: gather(&self.normals, index),
        }
    }

    /// Number of vertices the field covers.
    #[must_use]
    pub fn len(&self) -> usize {
        self.kmax.len()
    }

    /// True for the field of a mesh without vertices.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.kmax.is_empty()
    }

    /// Checks lengths and that every value is finite with `kmax ≥ kmin`.
    pub fn validate(&self) -> Result<(), InvariantError> {
        let n = self.kmax.len();
        for (what, len) in [
            ("kmin", self.kmin.len()),
            ("dir_max", self.dir_max.len()),
            ("dir_min", self.dir_min.len()),
            ("normals", self.normals.len()),
        ] {
            check_len(what, n, len)?;
        }
        for v in 0..n {
            let (hi, lo) = (self.kmax[v], self.kmin[v]);
            if !(hi.is_finite() && lo.is_finite()) || hi < lo {
                return Err(InvariantError::Other(format!(
                    "vertex {v}: curvatures ({hi}, {lo}) must be finite with kmax ≥ kmin"
                )));
            }
        }
        let directions = self
            .dir_max
            .iter()
            .chain(&self.dir_min)
            .chain(&self.normals);
        if directions.flatten().any(|c| !c.is_finite()) {
            return Err(InvariantError::Other(
                "a curvature direction or normal is not finite".into(),
            ));
        }
        Ok(())
    }
}
