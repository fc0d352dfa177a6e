//! Input polygons written back whole: the runs of consecutive triangles that the reader's fan
//! split made of one polygon become that polygon again, so a labelled output has one face per
//! input polygon, as the `.seg` has one label per input polygon.

use morphoseg_mesh::Mesh;

/// Most vertices a polygon is written with (PLY's `list uchar` counts to 255); longer fans
/// are written in pieces.
const MAX_VERTICES: usize = 255;

/// The faces a writer writes, in order: each a fan of consecutive triangles of one input
/// polygon (`[a, b, c], [a, c, d], …` → `a b c d …`) or a lone triangle.
pub(crate) enum Polygons {
    /// Every triangle a face of its own.
    Triangles(usize),
    /// First triangle of every face, and the triangle count at the end.
    Runs(Vec<u32>),
}

impl Polygons {
    /// The faces of `mesh` given the input polygon of each triangle (`None`, or a map of
    /// another length: triangles).
    pub(crate) fn new(mesh: &Mesh, polygon_of_face: Option<&[u32]>) -> Self {
        let n = mesh.faces.len();
        let Some(polygon) = polygon_of_face.filter(|p| p.len() == n) else {
            return Self::Triangles(n);
        };
        if polygon.windows(2).all(|w| w[0] != w[1]) {
            return Self::Triangles(n);
        }
        let mut starts = Vec::new();
        let mut f = 0;
        while f < n {
            starts.push(f as u32);
            let [a, _, mut last] = mesh.faces[f];
            let mut end = f + 1;
            while end < n
                && polygon[end] == polygon[f]
                && mesh.faces[end][0] == a
                && mesh.faces[end][1] == last
                && end - f + 3 <= MAX_VERTICES
            {
                last = mesh.faces[end][2];
                end += 1;
            }
            f = end;
        }
        starts.push(n as u32);
        Self::Runs(starts)
    }

    /// Faces to write.
    pub(crate) fn len(&self) -> usize {
        match self {
            Self::Triangles(n) => *n,
            Self::Runs(starts) => starts.len() - 1,
        }
    }

    /// Face `i`'s vertices, into `vertices`; returns its first triangle (whose label it takes).
    pub(crate) fn face(&self, mesh: &Mesh, i: usize, vertices: &mut Vec<u32>) -> usize {
        vertices.clear();
        let (start, end) = match self {
            Self::Triangles(_) => (i, i + 1),
            Self::Runs(starts) => (starts[i] as usize, starts[i + 1] as usize),
        };
        vertices.extend_from_slice(&mesh.faces[start]);
        vertices.extend(mesh.faces[start + 1..end].iter().map(|t| t[2]));
        start
    }
}

#[cfg(test)]
mod tests {
    use super::Polygons;
    use morphoseg_mesh::Mesh;

    fn faces(mesh: &Mesh, polygons: &Polygons) -> Vec<(usize, Vec<u32>)> {
        let mut vertices = Vec::new();
        (0..polygons.len())
            .map(|i| {
                let first = polygons.face(mesh, i, &mut vertices);
                (first, vertices.clone())
            })
            .collect()
    }

    #[test]
    fn fans_of_one_polygon_come_back_whole() {
        // A pentagon split into a fan (polygon 0), a triangle (1), a quad (2), and two
        // triangles of polygon 3 that are no fan of one corner.
        let mesh = Mesh {
            positions: vec![[0.0; 3]; 9],
            faces: vec![
                [0, 1, 2],
                [0, 2, 3],
                [0, 3, 4],
                [5, 6, 7],
                [1, 5, 8],
                [1, 8, 6],
                [2, 3, 4],
                [4, 3, 5],
            ],
        };
        let polygons = Polygons::new(&mesh, Some(&[0, 0, 0, 1, 2, 2, 3, 3]));
        assert_eq!(
            faces(&mesh, &polygons),
            [
                (0, vec![0, 1, 2, 3, 4]),
                (3, vec![5, 6, 7]),
                (4, vec![1, 5, 8, 6]),
                (6, vec![2, 3, 4]),
                (7, vec![4, 3, 5]),
            ]
        );
        // Without a map, or with one polygon per triangle: triangles.
        for map in [None, Some(&[0, 1, 2, 3, 4, 5, 6, 7][..])] {
            let triangles = Polygons::new(&mesh, map);
            assert!(matches!(triangles, Polygons::Triangles(8)));
            assert_eq!(faces(&mesh, &triangles)[1], (1, vec![0, 2, 3]));
        }
    }

    #[test]
    fn long_fans_are_cut_to_what_ply_can_count() {
        let n = 300u32;
        let mesh = Mesh {
            positions: vec![[0.0; 3]; n as usize + 2],
            faces: (1..=n).map(|k| [0, k, k + 1]).collect(),
        };
        let polygons = Polygons::new(&mesh, Some(&vec![0; n as usize]));
        let written = faces(&mesh, &polygons);
        assert_eq!(written.len(), 2);
        assert_eq!(written[0].1.len(), 255);
        // The rest of the fan starts where the first piece stopped.
        assert_eq!(written[1].0, 253);
        assert_eq!(written[1].1.len(), 300 - 253 + 2);
    }
}
