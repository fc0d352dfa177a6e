//! Face provenance: where every face of the working mesh comes from in the input file, and
//! which working face speaks for every input face.
//!
//! Readers split polygons into triangle fans and a repair may drop, merge or replace faces, but
//! every per-face output a user reads (`.seg`, coloured meshes, reports, evaluations) is indexed by
//! the faces of the *input file*. This module is the one place where that correspondence lives
//! and where two of them are composed.

use std::borrow::Cow;

use rayon::prelude::*;

use crate::curvature::CurvatureField;
use crate::locality::{gather, inverse};
use crate::{InvariantError, Mesh};

/// Marks a working face that comes from no input face (a face a repair added to fill a hole).
pub const NO_FACE: u32 = u32::MAX;

/// The correspondence between the faces of a working mesh and the faces of the input file.
///
/// Both directions are kept because neither is the inverse of the other: a fan-split polygon has
/// several triangles, a dropped duplicate face has none, and a voxel repair's faces each come
/// from the nearest input face while each input face takes the label of the nearest output face.
/// An empty vector means the identity (the common case of a triangle file used as it is), so the
/// map costs nothing there.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct FaceProvenance {
    /// Number of faces (polygons) in the input file.
    pub input_faces: u32,
    /// #F working faces: the input face each one comes from ([`NO_FACE`] for none). Empty when
    /// working face `i` is input face `i`.
    pub input_of_face: Vec<u32>,
    /// #`input_faces`: the working face whose label input face `p` takes. Empty when input face
    /// `p` takes the label of working face `p`.
    pub face_of_input: Vec<u32>,
}

impl FaceProvenance {
    /// Working faces are the input faces, in the same order.
    #[must_use]
    pub fn identity(faces: usize) -> Self {
        Self {
            input_faces: faces as u32,
            input_of_face: Vec::new(),
            face_of_input: Vec::new(),
        }
    }

    /// The fan split of a reader: `polygon_of_face[t]` is the polygon of triangle `t` (empty
    /// when every polygon was a triangle); each polygon speaks through its first triangle.
    #[must_use]
    pub fn fan_split(polygon_of_face: Vec<u32>, polygons: usize, triangles: usize) -> Self {
        if polygon_of_face.is_empty() {
            return Self::identity(triangles);
        }
        let mut face_of_input = Vec::with_capacity(polygons);
        for (t, &p) in polygon_of_face.iter().enumerate() {
            if p as usize == face_of_input.len() {
                face_of_input.push(t as u32);
            }
        }
        Self {
            input_faces: polygons as u32,
            input_of_face: polygon_of_face,
            face_of_input,
        }
    }

    /// True when working faces and input faces are the same, in the same order.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.input_of_face.is_empty() && self.face_of_input.is_empty()
    }

    /// The input face of working face `f` ([`NO_FACE`] for none).
    #[must_use]
    pub fn input_of(&self, f: usize) -> u32 {
        self.input_of_face.get(f).copied().unwrap_or(f as u32)
    }

    /// The working face input face `p` takes its label from.
    #[must_use]
    pub fn face_of(&self, p: usize) -> u32 {
        self.face_of_input.get(p).copied().unwrap_or(p as u32)
    }

    /// This provenance followed by `next`, whose "input" is this one's working mesh: the result
    /// maps `next`'s working faces straight to the original input file.
    #[must_use]
    pub fn then(&self, next: &Self) -> Self {
        if self.is_identity() {
            return Self {
                input_faces: self.input_faces,
                ..next.clone()
            };
        }
        if next.is_identity() {
            return self.clone();
        }
        let through = |f: u32| {
            if f == NO_FACE {
                NO_FACE
            } else {
                self.input_of(f as usize)
            }
        };
        let working_faces = if next.input_of_face.is_empty() {
            next.input_faces as usize
        } else {
            next.input_of_face.len()
        };
        Self {
            input_faces: self.input_faces,
            input_of_face: (0..working_faces)
                .map(|f| through(next.input_of(f)))
                .collect(),
            face_of_input: (0..self.input_faces as usize)
                .map(|p| next.face_of(self.face_of(p) as usize))
                .collect(),
        }
    }

    /// One label per input face, from one label per working face.
    #[must_use]
    pub fn labels_per_input_face(&self, labels: &[u32]) -> Vec<u32> {
        if self.face_of_input.is_empty() {
            return labels.to_vec();
        }
        self.face_of_input
            .iter()
            .map(|&f| labels.get(f as usize).copied().unwrap_or(u32::MAX))
            .collect()
    }

    /// One value per working face, from one per input face (`missing` where a working face
    /// comes from none).
    #[must_use]
    pub fn per_working_face<T: Copy>(&self, per_input: &[T], missing: T) -> Vec<T> {
        if self.input_of_face.is_empty() {
            return per_input.to_vec();
        }
        self.input_of_face
            .iter()
            .map(|&p| per_input.get(p as usize).copied().unwrap_or(missing))
            .collect()
    }

    /// Checks the map against a working mesh of `faces` faces.
    pub fn validate(&self, faces: usize) -> Result<(), InvariantError> {
        let inputs = self.input_faces as usize;
        if self.input_of_face.is_empty() {
            if self.face_of_input.is_empty() && inputs != faces {
                return Err(InvariantError::LengthMismatch {
                    what: "input faces of an identity provenance",
                    expected: faces,
                    found: inputs,
                });
            }
        } else if self.input_of_face.len() != faces {
            return Err(InvariantError::LengthMismatch {
                what: "provenance: input face of each face",
                expected: faces,
                found: self.input_of_face.len(),
            });
        }
        // Without a map, input face `p` takes the label of working face `p`: there are no more
        // input faces than working faces (and nothing is sized by a count the map cannot back).
        if self.face_of_input.is_empty() && inputs > faces {
            return Err(InvariantError::LengthMismatch {
                what: "input faces without a map to the working faces",
                expected: faces,
                found: inputs,
            });
        }
        if !self.face_of_input.is_empty() && self.face_of_input.len() != inputs {
            return Err(InvariantError::LengthMismatch {
                what: "provenance: face of each input face",
                expected: inputs,
                found: self.face_of_input.len(),
            });
        }
        if let Some(f) = self
            .input_of_face
            .iter()
            .position(|&p| p != NO_FACE && p as usize >= inputs)
        {
            return Err(InvariantError::Other(format!(
                "provenance: face {f} comes from input face {}, but the input has {inputs}",
                self.input_of_face[f]
            )));
        }
        if let Some(p) = self.face_of_input.iter().position(|&f| f as usize >= faces) {
            return Err(InvariantError::Other(format!(
                "provenance: input face {p} takes the label of face {}, but the mesh has {faces}",
                self.face_of_input[p]
            )));
        }
        Ok(())
    }
}

/// Where the vertices of a loaded mesh are in its input file: the load renumbers a scattered
/// mesh's vertices in the order its faces first use them
/// ([`crate::locality::renumber_by_first_use`]), so that every stage reads nearby vertices together;
/// what a user is shown of them (a written mesh, per-vertex values) is put back in the file's
/// order through this map. The faces are not moved, so the [`FaceProvenance`] is unchanged.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct VertexOrder {
    /// For each vertex of the input file, its index in the mesh. Empty when the mesh keeps the
    /// file's order (every mesh a repair made keeps its own).
    pub in_mesh: Vec<u32>,
}

impl VertexOrder {
    /// True when the mesh's vertices are in the file's order.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.in_mesh.is_empty()
    }

    /// Per-vertex values of the mesh, in the file's vertex order.
    #[must_use]
    pub fn per_file_vertex<'v, T: Copy + Send + Sync>(&self, values: &'v [T]) -> Cow<'v, [T]> {
        if self.is_identity() {
            Cow::Borrowed(values)
        } else {
            Cow::Owned(gather(values, &self.in_mesh))
        }
    }

    /// A curvature field of the mesh, in the file's vertex order.
    #[must_use]
    pub fn file_curvature<'f>(&self, field: &'f CurvatureField) -> Cow<'f, CurvatureField> {
        if self.is_identity() {
            Cow::Borrowed(field)
        } else {
            Cow::Owned(field.gathered(&self.in_mesh))
        }
    }

    /// Faces of the mesh with their corners numbered as in the file.
    #[must_use]
    pub fn file_faces<'f>(&self, faces: &'f [[u32; 3]]) -> Cow<'f, [[u32; 3]]> {
        if self.is_identity() {
            return Cow::Borrowed(faces);
        }
        let in_file = inverse(&self.in_mesh);
        Cow::Owned(
            faces
                .par_iter()
                .map(|face| face.map(|v| in_file[v as usize]))
                .collect(),
        )
    }

    /// `mesh` with its vertices back in the file's order (its faces, each with its corners in
    /// order, as they are).
    #[must_use]
    pub fn file_mesh<'m>(&self, mesh: &'m Mesh) -> Cow<'m, Mesh> {
        if self.is_identity() {
            return Cow::Borrowed(mesh);
        }
        Cow::Owned(Mesh {
            positions: self.per_file_vertex(&mesh.positions).into_owned(),
            faces: self.file_faces(&mesh.faces).into_owned(),
        })
    }

    /// Checks the map against a mesh of `vertices` vertices: empty, or a permutation of them.
    pub fn validate(&self, vertices: usize) -> Result<(), InvariantError> {
        if self.is_identity() {
            return Ok(());
        }
        if self.in_mesh.len() != vertices {
            return Err(InvariantError::LengthMismatch {
                what: "vertex order: index of each file vertex",
                expected: vertices,
                found: self.in_mesh.len(),
            });
        }
        let mut seen = vec![false; vertices];
        for (file, &v) in self.in_mesh.iter().enumerate() {
            if seen.get(v as usize).copied() != Some(false) {
                return Err(InvariantError::Other(format!(
                    "vertex order: file vertex {file} maps to vertex {v}, out of range or taken"
                )));
            }
            seen[v as usize] = true;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{FaceProvenance, NO_FACE};

    #[test]
    fn fan_split_speaks_through_the_first_triangle() {
        // Polygons: a quad (triangles 0, 1), a triangle (2), a pentagon (3, 4, 5).
        let p = FaceProvenance::fan_split(vec![0, 0, 1, 2, 2, 2], 3, 6);
        assert_eq!(p.face_of_input, vec![0, 2, 3]);
        p.validate(6).unwrap();
        assert_eq!(p.labels_per_input_face(&[7, 8, 9, 4, 5, 6]), vec![7, 9, 4]);
        assert_eq!(p.per_working_face(&[1, 2, 3], 0), vec![1, 1, 2, 3, 3, 3]);
        assert!(FaceProvenance::fan_split(Vec::new(), 4, 4).is_identity());
    }

    #[test]
    fn composition_follows_both_maps() {
        let load = FaceProvenance::fan_split(vec![0, 0, 1, 2, 2, 2], 3, 6);
        // A repair that keeps triangles 5, 1, 2 (in that order) and adds a fill face.
        let repair = FaceProvenance {
            input_faces: 6,
            input_of_face: vec![5, 1, 2, NO_FACE],
            face_of_input: vec![1, 1, 2, 0, 0, 0],
        };
        let both = load.then(&repair);
        both.validate(4).unwrap();
        assert_eq!(both.input_faces, 3);
        assert_eq!(both.input_of_face, vec![2, 0, 1, NO_FACE]);
        // Polygon 0 speaks through triangle 0 → repaired face 1; polygon 1 through triangle 2 →
        // face 2; polygon 2 through triangle 3 → face 0.
        assert_eq!(both.face_of_input, vec![1, 2, 0]);
        // Identity on either side changes nothing.
        assert_eq!(FaceProvenance::identity(6).then(&repair), repair);
        assert_eq!(load.then(&FaceProvenance::identity(6)), load);
    }

    #[test]
    fn validation_catches_short_and_out_of_range_maps() {
        let short = FaceProvenance {
            input_faces: 6,
            input_of_face: vec![0, 0, 1],
            face_of_input: vec![0, 2],
        };
        assert!(short.validate(6).is_err());
        assert!(FaceProvenance::identity(5).validate(6).is_err());
        let out_of_range = FaceProvenance::fan_split(vec![0, 0, 3], 2, 3);
        assert!(out_of_range.validate(3).is_err());
        // Issue 20: 4·10⁹ input faces claimed without a map to back them (composing or
        // resolving labels would allocate one entry each).
        let forged = FaceProvenance {
            input_faces: 4_000_000_000,
            input_of_face: vec![0, 1, 2],
            face_of_input: Vec::new(),
        };
        assert!(forged.validate(3).is_err());
        let dropped = FaceProvenance {
            input_faces: 3,
            input_of_face: vec![0, 2],
            face_of_input: vec![0, 0, 1],
        };
        dropped.validate(2).unwrap();
    }
}
