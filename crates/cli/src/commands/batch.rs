//! `morphoseg batch`: JSON lines in, JSON lines out — the map step of another engine.

use std::io::{BufRead, Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::{Map, Value, json};

use morphoseg_pipeline::PipelineParams;

use crate::Global;
use crate::commands::run::{MeshOutputs, segment_one};
use crate::outputs::check_coloured_extension;
use crate::staged::Staged;

/// Arguments of `morphoseg batch`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Reads one JSON object per line on standard input, segments its mesh and writes one JSON
object per line on standard output, in input order, as soon as each window of lines is done:

  in:  {\"mesh\": \"scans/a.ply\", \"seg\": \"out/a.seg\", \"output\": \"out/a.ply\",
        \"report\": \"out/a.json\", \"png\": \"out/a.png\", \"params\": {\"regions\": 8}}
  out: {\"line\": 1, \"mesh\": \"scans/a.ply\", \"ok\": true, \"faces\": 5000, \"regions\": 8,
        \"cached_stages\": [], \"milliseconds\": 41.2, \"outputs\": {\"seg\": \"out/a.seg\", ...}}
       {\"line\": 2, \"mesh\": \"scans/b.ply\", \"ok\": false, \"error\": \"...\"}

`mesh` and at least one of `seg`, `output` (.ply, .obj, .off or .glb), `report`, `png` are needed;
`params` takes the pipeline's keys (as a run file's [segment] table) over the options given
here. A line that fails (unreadable JSON, a bad parameter, a broken mesh) gives its error line
and the others go on; the exit code is then 1. Lines run in parallel (--threads) a window at a
time, so memory stays that of a few meshes however many lines come; each line's outputs are put
in place together when all are written. Spark's `pipe`, Ray and Dask map steps can drive it.")]
pub struct Args {
    #[command(flatten)]
    params: PipelineParams,
    /// Keep every stage's artifact here (shared by all lines).
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
}

/// One input line.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    mesh: PathBuf,
    seg: Option<PathBuf>,
    output: Option<PathBuf>,
    report: Option<PathBuf>,
    png: Option<PathBuf>,
    #[serde(default)]
    params: Map<String, Value>,
}

/// Longest input line accepted (a line is a path and a few options).
const MAX_LINE: u64 = 1 << 20;

pub fn run(args: &Args, global: Global) -> Result<()> {
    args.params.check()?;
    super::warn_ignored(&args.params, global);
    let Value::Object(base) = args.params.to_json() else {
        bail!("the pipeline's parameters are not an object");
    };
    let window = 4 * rayon::current_num_threads();
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut number = 0usize;
    let mut failed = 0usize;
    loop {
        let mut lines = Vec::with_capacity(window);
        while lines.len() < window {
            let mut bytes = Vec::new();
            let read = Read::by_ref(&mut input)
                .take(MAX_LINE + 1)
                .read_until(b'\n', &mut bytes)?;
            if read == 0 {
                break;
            }
            number += 1;
            if bytes.len() as u64 > MAX_LINE {
                // Skip the rest of an overlong line.
                let mut rest = Vec::new();
                while !rest.ends_with(b"\n") {
                    rest.clear();
                    if Read::by_ref(&mut input)
                        .take(MAX_LINE)
                        .read_until(b'\n', &mut rest)?
                        == 0
                    {
                        break;
                    }
                }
                lines.push((number, Err(format!("longer than {MAX_LINE} bytes"))));
                continue;
            }
            let text = String::from_utf8_lossy(&bytes);
            if !text.trim().is_empty() {
                lines.push((number, Ok(text.trim().to_owned())));
            }
        }
        if lines.is_empty() {
            break;
        }
        let results: Vec<Value> = lines
            .into_par_iter()
            .map(|(number, line)| {
                process(
                    number,
                    line,
                    &args.params,
                    &base,
                    args.work.as_deref(),
                    global,
                )
            })
            .collect();
        let stdout = std::io::stdout();
        let mut out = stdout.lock();
        for result in results {
            failed += usize::from(result["ok"] == false);
            writeln!(out, "{result}")?;
        }
        out.flush()?;
    }
    if failed > 0 {
        bail!("{failed} of {number} lines failed (see their output lines)");
    }
    Ok(())
}

/// The output line for input line `number`.
fn process(
    number: usize,
    line: std::result::Result<String, String>,
    params: &PipelineParams,
    base: &Map<String, Value>,
    work: Option<&Path>,
    global: Global,
) -> Value {
    let parsed = line.and_then(|text| {
        serde_json::from_str::<Line>(&text).map_err(|e| format!("not a batch line: {e}"))
    });
    let line = match parsed {
        Ok(line) => line,
        Err(error) => return json!({"line": number, "ok": false, "error": error}),
    };
    let mesh = line.mesh.display().to_string();
    match segment_line(&line, params, base, work, global) {
        Ok(outcome) => {
            let mut value = serde_json::to_value(outcome).unwrap_or_default();
            let outputs: Map<String, Value> = [
                ("seg", &line.seg),
                ("output", &line.output),
                ("report", &line.report),
                ("png", &line.png),
            ]
            .into_iter()
            .filter_map(|(key, path)| {
                path.as_ref()
                    .map(|p| (key.to_owned(), Value::from(p.display().to_string())))
            })
            .collect();
            if let Value::Object(map) = &mut value {
                map.insert("line".into(), number.into());
                map.insert("ok".into(), true.into());
                map.insert("outputs".into(), Value::Object(outputs));
            }
            value
        }
        Err(error) => {
            json!({"line": number, "mesh": mesh, "ok": false, "error": format!("{error:#}")})
        }
    }
}

/// `params` are the command's options, `base` the same as JSON (what a line's own `params`
/// are laid over).
fn segment_line(
    line: &Line,
    params: &PipelineParams,
    base: &Map<String, Value>,
    work: Option<&Path>,
    global: Global,
) -> Result<crate::commands::run::MeshOutcome> {
    let outputs = MeshOutputs {
        seg: line.seg.clone(),
        coloured: line.output.iter().cloned().collect(),
        png: line.png.clone(),
        report: line.report.clone(),
    };
    if outputs.seg.is_none()
        && outputs.coloured.is_empty()
        && outputs.png.is_none()
        && outputs.report.is_none()
    {
        bail!("nothing to write: give seg, output, report and/or png");
    }
    for path in &outputs.coloured {
        check_coloured_extension(path)?;
    }
    let params = if line.params.is_empty() {
        params.clone()
    } else {
        let mut merged = base.clone();
        merged.extend(line.params.clone());
        PipelineParams::from_json(&merged)?
    };
    let staged = Staged::new(&[&line.mesh]);
    segment_one(&line.mesh, staged, &params, work, &outputs, "batch", global)
}
