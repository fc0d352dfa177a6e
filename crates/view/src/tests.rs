//! The page's data block by hand on tiny meshes, its escaping, the proxy for big meshes.

use base64::Engine as _;
use morphoseg_mesh::Mesh;
use morphoseg_test_support::shapes;
use serde_json::Value;

use super::{BASE64, PageOptions, Panel, UNASSIGNED, ViewError, write_page};

fn options(max_faces: usize) -> PageOptions {
    PageOptions {
        title: "test".to_owned(),
        max_faces,
        up: None,
    }
}

fn page(panels: &[Panel<'_>], max_faces: usize) -> String {
    let mut out = Vec::new();
    write_page(&mut out, panels, &options(max_faces)).unwrap();
    String::from_utf8(out).unwrap()
}

/// The JSON block the page script reads.
fn data(html: &str) -> Value {
    let open = "<script type=\"application/json\" id=\"morphoseg-data\">";
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

fn words(base64: &Value) -> Vec<[u8; 4]> {
    let bytes = BASE64.decode(base64.as_str().unwrap()).unwrap();
    assert_eq!(bytes.len() % 4, 0);
    bytes
        .chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect()
}

fn unit_square() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            // Referenced by no face: not sent to the page.
            [9.0, 9.0, 9.0],
        ],
        faces: vec![[0, 1, 2], [0, 2, 3]],
    }
}

#[test]
fn two_triangles_by_hand() {
    let mesh = unit_square();
    let html = page(
        &[Panel {
            title: "square.obj",
            mesh: &mesh,
            labels: &[5, 2],
        }],
        1000,
    );
    let panel = &data(&html)["panels"][0];
    assert_eq!(panel["title"], "square.obj");
    assert_eq!(panel["subtitle"], "2 regions · 2 faces");
    // x is the longest side.
    assert_eq!(panel["up"], 0);
    let regions = panel["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 2);
    assert_eq!(regions[0]["id"], 2);
    assert_eq!(regions[1]["id"], 5);
    for r in regions {
        assert_eq!(r["area"], 0.5);
        assert_eq!(r["faces"], 1);
    }
    assert_ne!(regions[0]["colour"], regions[1]["colour"]);
    // Region 2 (the second face) first; vertices numbered in order of first use by face.
    assert_eq!(panel["groups"], serde_json::json!([[0, 3], [3, 3]]));
    let indices: Vec<u32> = words(&panel["indices"])
        .into_iter()
        .map(u32::from_le_bytes)
        .collect();
    assert_eq!(indices, [0, 2, 3, 0, 1, 2]);
    let positions: Vec<f32> = words(&panel["positions"])
        .into_iter()
        .map(f32::from_le_bytes)
        .collect();
    // Centred on the bounding box of the faces' vertices (the stray vertex 4 is not in it).
    let centre = [1.0f32, 0.5, 0.0];
    let expected: Vec<f32> = [0usize, 1, 2, 3]
        .iter()
        .flat_map(|&v| {
            let p = mesh.positions[v];
            (0..3).map(move |i| p[i] as f32 - centre[i])
        })
        .collect();
    assert_eq!(positions, expected);
}

#[test]
fn unassigned_faces_come_last_in_grey() {
    let mesh = shapes::tetrahedron();
    let html = page(
        &[Panel {
            title: "t",
            mesh: &mesh,
            labels: &[UNASSIGNED, 0, 0, 1],
        }],
        1000,
    );
    let regions = data(&html)["panels"][0]["regions"].clone();
    assert_eq!(regions[2]["id"], Value::Null);
    assert_eq!(regions[2]["faces"], 1);
    assert_eq!(regions[2]["colour"], "#a0a0a0");
    assert_eq!(regions[0]["faces"], 2);
}

#[test]
fn titles_cannot_end_the_blocks_early() {
    let mesh = shapes::tetrahedron();
    let title = "a</script><script>alert(1)</script>&\"";
    let mut out = Vec::new();
    write_page(
        &mut out,
        &[Panel {
            title,
            mesh: &mesh,
            labels: &[0; 4],
        }],
        &PageOptions {
            title: title.to_owned(),
            max_faces: 1000,
            up: Some(2),
        },
    )
    .unwrap();
    let html = String::from_utf8(out).unwrap();
    // The data block's and the script's own ends, nothing else.
    assert_eq!(html.matches("</script>").count(), 2);
    assert!(html.contains(
        "<title>a&lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt;&amp;&quot;</title>"
    ));
    assert_eq!(data(&html)["panels"][0]["title"], title);
    // Asked for, the up axis is every panel's.
    assert_eq!(data(&html)["panels"][0]["up"], 2);
}

#[test]
fn big_meshes_are_shown_through_a_proxy_with_full_statistics() {
    let mesh = shapes::benchmark_icosphere(5);
    let faces = mesh.faces.len();
    // Hemispheres by the first vertex's height.
    let labels: Vec<u32> = mesh
        .faces
        .iter()
        .map(|f| u32::from(mesh.positions[f[0] as usize][1] > 0.0))
        .collect();
    let mut out = Vec::new();
    let summary = write_page(
        &mut out,
        &[Panel {
            title: "sphere",
            mesh: &mesh,
            labels: &labels,
        }],
        &options(2000),
    )
    .unwrap();
    assert_eq!(summary[0].faces, faces);
    assert_eq!(summary[0].regions, 2);
    assert!(
        summary[0].shown_faces < faces / 4 && summary[0].shown_faces > 500,
        "{summary:?}"
    );
    let html = String::from_utf8(out).unwrap();
    let panel = &data(&html)["panels"][0];
    let regions = panel["regions"].as_array().unwrap();
    let counted: u64 = regions.iter().map(|r| r["faces"].as_u64().unwrap()).sum();
    assert_eq!(counted as usize, faces);
    let area: f64 = regions.iter().map(|r| r["area"].as_f64().unwrap()).sum();
    assert!((area - 1.0).abs() < 1e-12);
    let shown = words(&panel["indices"]).len();
    assert_eq!(shown, 3 * summary[0].shown_faces);
    let groups = panel["groups"].as_array().unwrap();
    let covered: u64 = groups.iter().map(|g| g[1].as_u64().unwrap()).sum();
    assert_eq!(covered as usize, shown);
    // Both hemispheres survive the clustering, each about half.
    for g in groups {
        let share = g[1].as_u64().unwrap() as f64 / shown as f64;
        assert!((0.35..0.65).contains(&share), "{groups:?}");
    }
    let max_vertex = words(&panel["indices"])
        .into_iter()
        .map(u32::from_le_bytes)
        .max()
        .unwrap();
    assert_eq!(
        words(&panel["positions"]).len(),
        3 * (max_vertex as usize + 1)
    );
}

#[test]
fn several_panels_and_wrong_label_counts() {
    let a = shapes::tetrahedron();
    let b = shapes::octahedron();
    let html = page(
        &[
            Panel {
                title: "query",
                mesh: &a,
                labels: &[0; 4],
            },
            Panel {
                title: "1. result",
                mesh: &b,
                labels: &[0, 0, 0, 0, 1, 1, 1, 1],
            },
        ],
        1000,
    );
    let panels = data(&html)["panels"].as_array().unwrap().clone();
    assert_eq!(panels.len(), 2);
    assert_eq!(panels[1]["subtitle"], "2 regions · 8 faces");
    let error = write_page(
        &mut Vec::new(),
        &[Panel {
            title: "bad",
            mesh: &a,
            labels: &[0; 3],
        }],
        &options(1000),
    )
    .unwrap_err();
    assert!(matches!(
        error,
        ViewError::LabelCount {
            panel: 0,
            faces: 4,
            found: 3
        }
    ));
    assert_eq!(error.to_string(), "panel 0: 3 labels for 4 faces");
}

#[test]
fn the_page_embeds_the_bundled_script() {
    let mesh = shapes::tetrahedron();
    let html = page(
        &[Panel {
            title: "t",
            mesh: &mesh,
            labels: &[0; 4],
        }],
        1000,
    );
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.contains("Three.js Authors"));
    assert!(html.contains("morphoseg-data"));
    // No network at view time: nothing fetched from elsewhere.
    assert!(!html.contains("src=\"http"));
    assert!(!html.contains("<link"));
}
