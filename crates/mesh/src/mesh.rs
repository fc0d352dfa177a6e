//! The triangle mesh as flat arrays, in the exact vertex and face order of the input file.

use serde::{Deserialize, Serialize};

/// A triangle mesh stored as flat arrays.
///
/// Vertex `i` is `positions[i]` and face `j` is `faces[j]`, in the order of the input file:
/// per-face data such as the benchmark's `.seg` labels is indexed by that order, so no reader or
/// writer reorders anything. Polygons are fan-split in place (see
/// `morphoseg_io::LoadedMesh::polygon_of_face`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct Mesh {
    /// #V vertex positions (x, y, z), in file units.
    pub positions: Vec<[f64; 3]>,
    /// #F triangles as indices into `positions`, counter-clockwise seen from outside when the
    /// file is consistently oriented. May contain degenerate triangles (repeated indices).
    pub faces: Vec<[u32; 3]>,
}

/// A broken structural invariant of an in-memory value (not a defect of the surface itself).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum InvariantError {
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but the mesh has {vertex_count} vertices")]
    FaceIndexOutOfRange {
        /// Offending face (0-based).
        face: usize,
        /// Offending vertex index.
        index: u32,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A vertex position is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinitePosition {
        /// Offending vertex (0-based).
        vertex: usize,
    },
    /// Two arrays that must have the same length do not.
    #[error("{what}: expected length {expected}, found {found}")]
    LengthMismatch {
        /// Which array.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// Any other structural rule, described in words.
    #[error("{0}")]
    Other(String),
}

impl Mesh {
    /// Number of vertices (#V).
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles (#F).
    #[must_use]
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// Checks that every index is in range and every coordinate finite.
    pub fn validate(&self) -> Result<(), InvariantError> {
        if let Some(vertex) = self
            .positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(InvariantError::NonFinitePosition { vertex });
        }
        let vertex_count = self.positions.len();
        for (face, tri) in self.faces.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= vertex_count) {
                return Err(InvariantError::FaceIndexOutOfRange {
                    face,
                    index,
                    vertex_count,
                });
            }
        }
        Ok(())
    }

    /// The three corner positions of face `face`.
    ///
    /// # Panics
    /// If `face` or one of its indices is out of range (call [`Mesh::validate`] on untrusted data).
    #[must_use]
    pub fn triangle(&self, face: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.faces[face];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Area of face `face` (half the norm of the edge cross product).
    #[must_use]
    pub fn face_area(&self, face: usize) -> f64 {
        triangle_area(self.triangle(face))
    }

    /// Total surface area: the sum of all face areas.
    #[must_use]
    pub fn area(&self) -> f64 {
        (0..self.faces.len()).map(|f| self.face_area(f)).sum()
    }

    /// The positions of the vertices that faces use (every vertex of a mesh without faces): a
    /// stray unreferenced vertex far away must not set the mesh's size.
    fn referenced_positions(&self) -> impl Iterator<Item = &[f64; 3]> {
        let mut used = vec![self.faces.is_empty(); self.positions.len()];
        for &v in self.faces.iter().flatten() {
            if let Some(u) = used.get_mut(v as usize) {
                *u = true;
            }
        }
        self.positions
            .iter()
            .zip(used)
            .filter_map(|(p, u)| u.then_some(p))
    }

    /// The power of two that brings the largest absolute coordinate of a referenced vertex
    /// into [1, 2) (1 for a mesh without vertices or at the origin). Multiplying by a power of two is exact, so a stage
    /// that computes on [`Mesh::normalised`] gives the same result for the mesh at any scale
    /// and never overflows or underflows (squared lengths of 1e-100 or 1e100 would).
    #[must_use]
    pub fn unit_scale(&self) -> f64 {
        let largest = self
            .referenced_positions()
            .flatten()
            .fold(0.0f64, |m, c| m.max(c.abs()));
        if largest == 0.0 || !largest.is_finite() {
            return 1.0;
        }
        // The binary exponent of `largest`, from its bits (normal numbers) or its log.
        let exponent = if largest >= f64::MIN_POSITIVE {
            ((largest.to_bits() >> 52) & 0x7ff) as i32 - 1023
        } else {
            largest.log2().floor() as i32
        };
        power_of_two(-exponent.clamp(-1022, 1023))
    }

    /// This mesh with every coordinate multiplied by `factor`.
    #[must_use]
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            positions: self
                .positions
                .iter()
                .map(|p| p.map(|c| c * factor))
                .collect(),
            faces: self.faces.clone(),
        }
    }

    /// The mesh at its [`Mesh::unit_scale`], and that scale (borrowed when it is 1).
    #[must_use]
    pub fn normalised(&self) -> (std::borrow::Cow<'_, Self>, f64) {
        let scale = self.unit_scale();
        if scale == 1.0 {
            (std::borrow::Cow::Borrowed(self), 1.0)
        } else {
            (std::borrow::Cow::Owned(self.scaled(scale)), scale)
        }
    }

    /// Axis-aligned bounding box `(min, max)` of the vertices that faces use (of all vertices
    /// when there is no face); `None` when there is none.
    #[must_use]
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        let mut positions = self.referenced_positions();
        let first = *positions.next()?;
        Some(positions.fold((first, first), |(mut lo, mut hi), p| {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
            (lo, hi)
        }))
    }
}

impl Mesh {
    /// Length of the bounding box's diagonal: the mesh's one measure of size, which every
    /// length given as a fraction is a fraction of (0 without vertices).
    #[must_use]
    pub fn diagonal(&self) -> f64 {
        self.diagonal_squared().sqrt()
    }

    /// The squared length of the bounding box's diagonal (what area thresholds scale with).
    #[must_use]
    pub fn diagonal_squared(&self) -> f64 {
        self.bounding_box().map_or(0.0, |(lo, hi)| {
            let d = sub(hi, lo);
            dot(d, d)
        })
    }
}

/// `2^n` for `n` in −1022..=1023, exactly.
#[must_use]
pub fn power_of_two(n: i32) -> f64 {
    f64::from_bits(((n.clamp(-1022, 1023) + 1023) as u64) << 52)
}

/// Area of a triangle given by its corners (half the norm of the edge cross product).
#[must_use]
pub fn triangle_area([a, b, c]: [[f64; 3]; 3]) -> f64 {
    0.5 * norm(cross(sub(b, a), sub(c, a)))
}

/// Centroid of a triangle given by its corners.
#[must_use]
pub fn triangle_centroid([a, b, c]: [[f64; 3]; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (a[i] + b[i] + c[i]) / 3.0)
}

/// `a − b`.
#[must_use]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Cross product `a × b`.
#[must_use]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean norm.
#[must_use]
pub fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// `a + b`.
#[must_use]
pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `s · a`.
#[must_use]
pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Dot product.
#[must_use]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a / |a|`, or the zero vector when `a` is zero.
#[must_use]
pub fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 { scale(a, 1.0 / n) } else { [0.0; 3] }
}

/// `Ok` when `found == expected`, else the length mismatch of `what`.
pub fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), InvariantError> {
    if expected == found {
        Ok(())
    } else {
        Err(InvariantError::LengthMismatch {
            what,
            expected,
            found,
        })
    }
}
