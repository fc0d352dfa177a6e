//! `morphoseg batch`: JSON lines in and out, one output line per input line in order, the
//! labels those of `segment`, failures on their own lines.

use std::io::Write;
use std::process::{Command, Stdio};

use super::{morphoseg, succeeded, testdata};

#[test]
fn batch_lines_give_segment_labels_and_errors_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let figure = testdata("meshes/figure.obj");
    let torus = testdata("meshes/wavy_torus.obj");
    let at = |name: &str| dir.path().join(name).display().to_string();
    let lines = [
        serde_json::json!({"mesh": figure, "seg": at("figure.seg"), "params": {"regions": 4}})
            .to_string(),
        "not json".to_owned(),
        serde_json::json!({"mesh": torus, "seg": at("torus.seg"), "output": at("torus.ply"),
            "report": at("torus.json")})
        .to_string(),
        serde_json::json!({"mesh": at("missing.obj"), "seg": at("missing.seg")}).to_string(),
        serde_json::json!({"mesh": figure, "seg": at("bad.seg"), "params": {"regions": "lots"}})
            .to_string(),
        String::new(),
        serde_json::json!({"mesh": figure}).to_string(),
    ];
    let mut child = Command::new(env!("CARGO_BIN_EXE_morphoseg"))
        .args(["batch", "--sharp", "0"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all((lines.join("\n") + "\n").as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "a failed line fails the command"
    );
    let results: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let numbers: Vec<u64> = results
        .iter()
        .map(|r| r["line"].as_u64().unwrap())
        .collect();
    assert_eq!(numbers, [1, 2, 3, 4, 5, 7], "the blank line gives nothing");
    let ok: Vec<bool> = results.iter().map(|r| r["ok"].as_bool().unwrap()).collect();
    assert_eq!(ok, [true, false, true, false, false, false]);
    assert_eq!(results[0]["regions"], 4);
    assert_eq!(results[0]["outputs"]["seg"], at("figure.seg"));
    assert!(
        results[1]["error"]
            .as_str()
            .unwrap()
            .contains("not a batch line")
    );
    assert!(
        results[3]["error"]
            .as_str()
            .unwrap()
            .contains("missing.obj")
    );
    assert!(
        results[4]["error"]
            .as_str()
            .unwrap()
            .starts_with("regions = \"lots\"")
    );
    assert!(
        results[5]["error"]
            .as_str()
            .unwrap()
            .contains("nothing to write")
    );
    assert!(!dir.path().join("bad.seg").exists());

    // The labels are segment's with the same options (the line's over the command's).
    for (mesh, seg, extra) in [
        (&figure, "figure.seg", vec!["--regions", "4"]),
        (&torus, "torus.seg", vec![]),
    ] {
        let direct = at(&format!("direct-{seg}"));
        let mut args = vec![
            "segment",
            mesh.to_str().unwrap(),
            "--sharp",
            "0",
            "--seg",
            &direct,
        ];
        args.extend(extra);
        succeeded(&morphoseg(&args));
        assert_eq!(
            std::fs::read(at(seg)).unwrap(),
            std::fs::read(&direct).unwrap(),
            "{seg}"
        );
    }
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(at("torus.json")).unwrap()).unwrap();
    assert_eq!(report["command"], "batch");
    assert!(dir.path().join("torus.ply").exists());
}
