//! The counting sorts over the sides of a mesh, on the 1,310,720-face icosphere numbered as
//! the guide's benchmark (neighbours far apart in memory, as in a file written by subdivision).
//!
//! `cargo bench -p morphoseg-mesh`.

use std::sync::LazyLock;

use morphoseg_mesh::Mesh;
use morphoseg_mesh::topology::EdgeTable;
use morphoseg_test_support::shapes;

static SCATTERED: LazyLock<Mesh> = LazyLock::new(|| shapes::benchmark_icosphere(8));

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn edge_table_scattered_faces_1310720() -> EdgeTable {
    EdgeTable::new(divan::black_box(&SCATTERED))
}
