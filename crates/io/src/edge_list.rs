//! Edge lists: one `u v w` edge per line (0-based vertex ids, a finite weight), separated by
//! spaces or tabs; `#` starts a comment; blank lines are skipped. A first comment line that
//! ends in `(N vertices)` gives the vertex count (isolated vertices included), as
//! `morphoseg graph --export-tsv` writes it. The input of `morphoseg graph-watershed`.

use std::path::{Path, PathBuf};

use morphoseg_mesh::graph::EdgeWeightedGraph;

/// Why an edge list cannot be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct EdgeListError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong, and where.
    pub kind: EdgeListErrorKind,
}

/// What is wrong with an edge list (lines are 1-based).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EdgeListErrorKind {
    /// The operating system refused.
    #[error("cannot read: {0}")]
    Io(String),
    /// No edge and no vertex count.
    #[error("no edges (an empty edge list needs --vertices)")]
    Empty,
    /// A line is not `u v w`.
    #[error("line {line}: {reason} (expected `u v w`: two vertex ids and a weight)")]
    Malformed {
        /// Line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A vertex id too large for any graph here (ids are 32-bit).
    #[error("line {line}: vertex id {vertex} is too large (ids are below 4294967295)")]
    VertexIdTooLarge {
        /// Line number.
        line: usize,
        /// The id.
        vertex: u64,
    },
    /// More vertices than the edges can back: isolated vertices beyond a margin would only
    /// allocate memory for labels nobody asked for.
    #[error(
        "{vertex_count} vertices for {edges} edges: at most 2 × edges + {ISOLATED_MARGIN} vertices \
         ({what})"
    )]
    TooManyVertices {
        /// The count asked for.
        vertex_count: u64,
        /// Edges read.
        edges: usize,
        /// Where the count came from.
        what: &'static str,
    },
    /// A vertex id is not below the vertex count.
    #[error("line {line}: vertex {vertex} is not below the vertex count {vertex_count}")]
    VertexOutOfRange {
        /// Line number.
        line: usize,
        /// The id.
        vertex: u64,
        /// The count.
        vertex_count: u64,
    },
    /// A weight is NaN or infinite.
    #[error("line {line}: weight {weight} is not finite")]
    NonFiniteWeight {
        /// Line number.
        line: usize,
        /// The weight.
        weight: f64,
    },
    /// An edge joins a vertex to itself.
    #[error("line {line}: self-loop on vertex {vertex}")]
    SelfLoop {
        /// Line number.
        line: usize,
        /// The vertex.
        vertex: u32,
    },
}

/// Isolated vertices allowed beyond the two ends of every edge.
pub const ISOLATED_MARGIN: u64 = 1 << 20;

/// The vertex count of a header comment `# … (N vertices)`.
fn header_vertex_count(text: &[u8]) -> Option<u64> {
    let first = text.split(|&b| b == b'\n').next()?;
    let line = std::str::from_utf8(first).ok()?.trim_end();
    let inner = line.strip_prefix('#')?.strip_suffix(" vertices)")?;
    inner.rsplit('(').next()?.trim().parse().ok()
}

/// Parses an edge list; `vertex_count` is the number of vertices, else the header's, else one
/// more than the largest id. Parallel edges are kept; edge ids are line order. The count is at
/// most 2 × edges + [`ISOLATED_MARGIN`], so memory stays bounded by the file.
pub fn parse_edge_list(
    text: &[u8],
    vertex_count: Option<u32>,
) -> Result<EdgeWeightedGraph, EdgeListErrorKind> {
    let header = header_vertex_count(text);
    let (given, what) = match (vertex_count, header) {
        (Some(n), _) => (Some(u64::from(n)), "--vertices"),
        (None, Some(n)) => (Some(n), "the header's count"),
        (None, None) => (None, "the largest vertex id + 1"),
    };
    let mut edges = Vec::new();
    let mut weights = Vec::new();
    for (index, raw) in text.split(|&b| b == b'\n').enumerate() {
        let line = index + 1;
        let content = raw.split(|&b| b == b'#').next().unwrap_or_default();
        let content = std::str::from_utf8(content).map_err(|_| EdgeListErrorKind::Malformed {
            line,
            reason: "not UTF-8 text".into(),
        })?;
        let mut fields = content.split_ascii_whitespace();
        let Some(first) = fields.next() else {
            continue;
        };
        let malformed = |reason: String| EdgeListErrorKind::Malformed { line, reason };
        let (Some(second), Some(third)) = (fields.next(), fields.next()) else {
            return Err(malformed("fewer than three fields".into()));
        };
        if fields.next().is_some() {
            return Err(malformed("more than three fields".into()));
        }
        let id = |field: &str| -> Result<u32, EdgeListErrorKind> {
            let value: u64 = field
                .parse()
                .map_err(|_| malformed(format!("`{field}` is not a vertex id")))?;
            let Some(limit) = given else {
                if value >= u64::from(u32::MAX) {
                    return Err(EdgeListErrorKind::VertexIdTooLarge {
                        line,
                        vertex: value,
                    });
                }
                return Ok(value as u32);
            };
            if value >= limit {
                return Err(EdgeListErrorKind::VertexOutOfRange {
                    line,
                    vertex: value,
                    vertex_count: limit,
                });
            }
            Ok(value as u32)
        };
        let (u, v) = (id(first)?, id(second)?);
        let weight: f64 = third
            .parse()
            .map_err(|_| malformed(format!("`{third}` is not a number")))?;
        if !weight.is_finite() {
            return Err(EdgeListErrorKind::NonFiniteWeight { line, weight });
        }
        if u == v {
            return Err(EdgeListErrorKind::SelfLoop { line, vertex: u });
        }
        edges.push([u, v]);
        weights.push(weight);
    }
    let vertex_count = match given {
        Some(n) => n,
        None => match edges.iter().flatten().max() {
            Some(&max) => u64::from(max) + 1,
            None => return Err(EdgeListErrorKind::Empty),
        },
    };
    if vertex_count > 2 * edges.len() as u64 + ISOLATED_MARGIN || vertex_count > u64::from(u32::MAX)
    {
        return Err(EdgeListErrorKind::TooManyVertices {
            vertex_count,
            edges: edges.len(),
            what,
        });
    }
    let vertex_count = vertex_count as u32;
    EdgeWeightedGraph::from_edges(vertex_count, edges, weights).map_err(|e| {
        EdgeListErrorKind::Malformed {
            line: 0,
            reason: e.to_string(),
        }
    })
}

/// Reads an edge list file ([`parse_edge_list`]).
pub fn read_edge_list(
    path: &Path,
    vertex_count: Option<u32>,
) -> Result<EdgeWeightedGraph, EdgeListError> {
    let in_file = |kind| EdgeListError {
        path: path.to_path_buf(),
        kind,
    };
    let text = std::fs::read(path).map_err(|e| in_file(EdgeListErrorKind::Io(e.to_string())))?;
    parse_edge_list(&text, vertex_count).map_err(in_file)
}

#[cfg(test)]
mod tests {
    use super::{EdgeListErrorKind, parse_edge_list};

    #[test]
    fn reads_comments_blanks_and_parallel_edges() {
        let g =
            parse_edge_list(b"# u v w\n0 1 0.5\n\n1\t2 -3 # trailing\n0 1 2e3\n", None).unwrap();
        assert_eq!(g.vertex_count, 3);
        assert_eq!(g.edges, vec![[0, 1], [1, 2], [0, 1]]);
        assert_eq!(g.weights, vec![0.5, -3.0, 2000.0]);
        assert_eq!(parse_edge_list(b"", Some(4)).unwrap().vertex_count, 4);
    }

    #[test]
    fn the_header_count_keeps_isolated_vertices_and_counts_are_bounded() {
        let g = parse_edge_list(b"# u\tv\tw (4 vertices)\n0 1 0.5\n", None).unwrap();
        assert_eq!(g.vertex_count, 4);
        assert_eq!(
            parse_edge_list(b"# (4 vertices)\n0 1 1\n", Some(2))
                .unwrap()
                .vertex_count,
            2,
            "--vertices wins over the header"
        );
        assert!(matches!(
            parse_edge_list(b"0 4000000000 1\n", None),
            Err(EdgeListErrorKind::TooManyVertices { edges: 1, .. })
        ));
        assert!(matches!(
            parse_edge_list(b"", Some(3_000_000_000)),
            Err(EdgeListErrorKind::TooManyVertices { edges: 0, .. })
        ));
        let huge = parse_edge_list(b"0 4294967296 1\n", None).unwrap_err();
        assert_eq!(
            huge,
            EdgeListErrorKind::VertexIdTooLarge {
                line: 1,
                vertex: 4_294_967_296
            }
        );
        assert!(!huge.to_string().contains("count"), "{huge}");
    }

    #[test]
    fn every_bad_line_is_named() {
        let cases: [(&[u8], Option<u32>, EdgeListErrorKind); 4] = [
            (
                b"0 1 1\n0 9 1\n",
                Some(5),
                EdgeListErrorKind::VertexOutOfRange {
                    line: 2,
                    vertex: 9,
                    vertex_count: 5,
                },
            ),
            (
                b"0 1 nan\n",
                None,
                EdgeListErrorKind::NonFiniteWeight {
                    line: 1,
                    weight: f64::NAN,
                },
            ),
            (
                b"\n\n3 3 1\n",
                None,
                EdgeListErrorKind::SelfLoop { line: 3, vertex: 3 },
            ),
            (b"# nothing\n", None, EdgeListErrorKind::Empty),
        ];
        for (text, n, expected) in cases {
            let error = parse_edge_list(text, n).unwrap_err();
            // NaN != NaN: compare the messages.
            assert_eq!(error.to_string(), expected.to_string());
        }
        for (text, line) in [
            (&b"0 1\n"[..], 1),
            (b"0 1 1\n0 1 1 1\n", 2),
            (b"a 1 1\n", 1),
            (b"0 1 x\n", 1),
            (b"-1 2 0\n", 1),
        ] {
            assert!(
                matches!(parse_edge_list(text, None), Err(EdgeListErrorKind::Malformed { line: l, .. }) if l == line),
                "{}",
                String::from_utf8_lossy(text)
            );
        }
        assert!(parse_edge_list(b"0 1 inf\n", None).is_err());
    }
}
