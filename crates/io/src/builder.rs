//! Accumulates vertices and polygons while a reader walks a file, and turns them into a
//! [`LoadedMesh`] with the fan split, range checks and polygon map done in one place.

use super::{Encoding, FormatError, FormatResult, LoadedMesh, Location, MeshFormat};
use morphoseg_mesh::Mesh;

pub(super) struct MeshBuilder {
    pub positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    polygon_of_face: Vec<u32>,
    /// Set at the first polygon that is not a triangle: from then on every triangle records
    /// its polygon (before, triangle i was polygon i).
    tracks_polygons: bool,
    polygon_count: usize,
    /// Vertex count promised by a header; indices are checked against it as they come.
    declared_vertices: Option<usize>,
    pub warnings: Vec<String>,
}

/// More triangles than this are refused: face ids are `u32` everywhere.
const MAX_FACES: usize = u32::MAX as usize;

impl MeshBuilder {
    /// `vertex_hint` and `face_hint` must already be bounded by the file size.
    pub fn new(vertex_hint: usize, face_hint: usize, declared_vertices: Option<usize>) -> Self {
        Self {
            positions: Vec::with_capacity(vertex_hint),
            faces: Vec::with_capacity(face_hint),
            polygon_of_face: Vec::new(),
            tracks_polygons: false,
            polygon_count: 0,
            declared_vertices,
            warnings: Vec::new(),
        }
    }

    /// Adds a vertex after checking that it is finite.
    pub fn push_vertex(&mut self, p: [f64; 3], at: Location) -> FormatResult<()> {
        if let Some(&value) = p.iter().find(|c| !c.is_finite()) {
            return Err(FormatError::NonFiniteCoordinate {
                vertex: self.positions.len(),
                value,
                at,
            });
        }
        if self.positions.len() >= u32::MAX as usize {
            return Err(FormatError::TooManyVertices(
                self.positions.len() as u64 + 1,
            ));
        }
        self.positions.push(p);
        Ok(())
    }

    /// Adds one polygon of the file given by 0-based indices (negative = invalid).
    pub fn push_polygon(&mut self, indices: &[i64], at: Location) -> FormatResult<()> {
        let face = self.polygon_count;
        if indices.len() < 3 {
            return Err(FormatError::TooFewVertices {
                face,
                count: indices.len(),
                at,
            });
        }
        let limit = self.declared_vertices.unwrap_or(u32::MAX as usize);
        if let Some(&index) = indices.iter().find(|&&i| i < 0 || i as u64 >= limit as u64) {
            return Err(FormatError::IndexOutOfRange {
                face,
                index,
                vertex_count: self.declared_vertices.unwrap_or(self.positions.len()),
                at: Some(at),
            });
        }
        if self.faces.len() + indices.len() - 2 > MAX_FACES {
            return Err(FormatError::Unsupported(
                "more than 2^32 - 1 triangles".into(),
            ));
        }
        let first = indices[0] as u32;
        if indices.len() > 3 && !self.tracks_polygons {
            self.tracks_polygons = true;
            self.polygon_of_face.extend(0..self.faces.len() as u32);
        }
        for pair in indices[1..].windows(2) {
            self.faces.push([first, pair[0] as u32, pair[1] as u32]);
            if self.tracks_polygons {
                self.polygon_of_face.push(face as u32);
            }
        }
        self.polygon_count += 1;
        Ok(())
    }

    /// Adds one triangle that needs no checks beyond the vertex range (binary fast paths).
    pub fn push_triangle_unchecked_range(&mut self, tri: [u32; 3]) {
        self.faces.push(tri);
        if self.tracks_polygons {
            self.polygon_of_face.push(self.polygon_count as u32);
        }
        self.polygon_count += 1;
    }

    /// Indices at or past this are out of range (the header's vertex count, when it gave one).
    pub fn index_limit(&self) -> u64 {
        self.declared_vertices.unwrap_or(u32::MAX as usize) as u64
    }

    /// How many more triangles fit in `u32` face ids.
    pub fn triangles_left(&self) -> usize {
        MAX_FACES - self.faces.len()
    }

    /// Polygons added so far (the number the next polygon gets).
    pub fn face_count_polygons(&self) -> usize {
        self.polygon_count
    }

    pub fn finish(self, format: MeshFormat, encoding: Encoding) -> FormatResult<LoadedMesh> {
        let vertex_count = self.positions.len();
        if let Some(declared) = self.declared_vertices {
            debug_assert_eq!(declared, vertex_count);
        }
        // Forward references (OBJ) and fast paths are range-checked here.
        for (f, tri) in self.faces.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= vertex_count) {
                let face = if self.tracks_polygons {
                    self.polygon_of_face[f] as usize
                } else {
                    f
                };
                return Err(FormatError::IndexOutOfRange {
                    face,
                    index: i64::from(index),
                    vertex_count,
                    at: None,
                });
            }
        }
        Ok(LoadedMesh {
            mesh: Mesh {
                positions: self.positions,
                faces: self.faces,
            },
            format,
            encoding,
            polygon_count: self.polygon_count,
            polygon_of_face: self.polygon_of_face,
            welded_vertices: 0,
            warnings: self.warnings,
        })
    }
}
