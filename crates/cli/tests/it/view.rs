//! `morphoseg view`: the page it writes, and what it refuses before any work.

use super::{morphoseg, succeeded, testdata};

/// The panels' JSON a page embeds.
pub(super) fn panels(html: &str) -> Vec<serde_json::Value> {
    let open = "id=\"morphoseg-data\">";
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    data["panels"].as_array().unwrap().clone()
}

#[test]
fn a_page_shows_the_labels_it_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let figure = testdata("meshes/figure.obj");
    let seg = dir.path().join("figure.seg");
    let page = dir.path().join("figure.html");
    succeeded(&morphoseg(&[
        "-q",
        "segment",
        figure.to_str().unwrap(),
        "--regions",
        "4",
        "--seg",
        seg.to_str().unwrap(),
    ]));
    let out = morphoseg(&[
        "view",
        figure.to_str().unwrap(),
        "--seg",
        seg.to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
    ]);
    succeeded(&out);
    let summary = String::from_utf8(out.stdout).unwrap();
    assert!(
        summary.starts_with(&format!("{}: 1 mesh with 4 regions (", page.display())),
        "{summary}"
    );
    let html = std::fs::read_to_string(&page).unwrap();
    let panels = panels(&html);
    assert_eq!(panels.len(), 1);
    assert_eq!(panels[0]["title"], "figure.obj");
    // The .seg's label counts, region by region.
    let labels: Vec<u32> = std::fs::read_to_string(&seg)
        .unwrap()
        .split_whitespace()
        .map(|l| l.parse().unwrap())
        .collect();
    for region in panels[0]["regions"].as_array().unwrap() {
        let id = region["id"].as_u64().unwrap() as u32;
        let faces = labels.iter().filter(|&&l| l == id).count();
        assert_eq!(region["faces"].as_u64().unwrap() as usize, faces);
    }
}

#[test]
fn several_meshes_are_segmented_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("two.html");
    let out = morphoseg(&[
        "-q",
        "view",
        testdata("meshes/figure.obj").to_str().unwrap(),
        testdata("meshes/cube_quads.obj").to_str().unwrap(),
        "--regions",
        "2",
        "-o",
        page.to_str().unwrap(),
    ]);
    succeeded(&out);
    assert!(out.stdout.is_empty(), "-q prints nothing");
    let panels = panels(&std::fs::read_to_string(&page).unwrap());
    let titles: Vec<&str> = panels
        .iter()
        .map(|p| p["title"].as_str().unwrap())
        .collect();
    assert_eq!(titles, ["figure.obj", "cube_quads.obj"]);
    for p in &panels {
        assert_eq!(p["regions"].as_array().unwrap().len(), 2, "{}", p["title"]);
    }
}

#[test]
fn refusals_come_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let figure = testdata("meshes/figure.obj");
    let figure = figure.to_str().unwrap();
    let jpg = dir.path().join("figure.jpg");
    let out = morphoseg(&["view", figure, "-o", jpg.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        format!(
            "error: {}: the page is written as HTML (use a .html name)\n",
            jpg.display()
        )
    );
    let page = dir.path().join("two.html");
    let out = morphoseg(&[
        "view",
        figure,
        figure,
        "--seg",
        "x.seg",
        "-o",
        page.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("--seg labels one mesh, and 2 were given")
    );
    // Labels for another mesh: named, and nothing written.
    let seg = dir.path().join("short.seg");
    std::fs::write(&seg, "0\n1\n").unwrap();
    let out = morphoseg(&[
        "view",
        figure,
        "--seg",
        seg.to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8(out.stderr).unwrap().contains("short.seg"));
    assert!(!page.exists());
}
