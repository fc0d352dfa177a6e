//! `morphoseg view`: one self-contained HTML page showing segmented meshes in a browser.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Result, bail};
use morphoseg_artifact::MeshArtifact;
use morphoseg_pipeline::{PipelineParams, Segmented};
use morphoseg_view::{PageOptions, Panel, PanelSummary, write_page};

use crate::Global;
use crate::commands::render::UpAxis;
use crate::commands::{input_mesh, plural};
use crate::staged::Staged;

/// Faces drawn per mesh before a page shows a clustered proxy instead: a 1.3M-face mesh then
/// loads in about 1–2.5 s in software WebGL on 2 cores (README).
pub const PAGE_MAX_FACES: usize = 400_000;

/// Arguments of `morphoseg view`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Writes one HTML file that needs no network and no server: open it in any browser (it uses
WebGL). Drag to orbit, scroll to zoom, right-drag to pan; hover or click a region for its id,
share of the area and face count; click a legend entry to find it. Several meshes are shown
side by side. Each is segmented with the usual pipeline options, unless --seg gives its labels
(one per face of the input file, as `segment --seg` writes them).

Meshes above --max-faces faces are drawn through a vertex-clustered proxy of about that many
faces (each proxy face keeps its source face's region), so the page stays a few megabytes;
region areas and face counts on the page are always the full mesh's.

  morphoseg view model.obj -o model.html
  morphoseg view model.ply --seg model.seg -o model.html
  morphoseg view a.off b.off c.off --regions 6 -o three.html")]
pub struct Args {
    /// Mesh files (.obj, .ply, .off, .stl) or artifacts, shown side by side.
    #[arg(required = true, value_name = "MESH")]
    meshes: Vec<PathBuf>,
    /// The page to write (.html).
    #[arg(short, long, value_name = "PAGE.html")]
    output: PathBuf,
    /// Labels of the one mesh (.seg, one per input face) instead of segmenting it.
    #[arg(long, value_name = "S")]
    seg: Option<PathBuf>,
    /// Draw meshes above this many faces through a clustered proxy of about this many.
    #[arg(long, value_name = "N", default_value_t = PAGE_MAX_FACES as u64,
          value_parser = clap::value_parser!(u64).range(1_000..=20_000_000))]
    max_faces: u64,
    /// The axis the camera keeps up (auto: each mesh's longest side).
    #[arg(long, value_enum, default_value_t)]
    up: UpAxis,
    #[command(flatten)]
    params: PipelineParams,
    /// Keep every stage's artifact here and reuse it when nothing it depends on changed.
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    check_page_name(&args.output)?;
    if args.seg.is_some() && args.meshes.len() != 1 {
        bail!(
            "--seg labels one mesh, and {} were given: segment the others, or view them one by one",
            args.meshes.len()
        );
    }
    args.params.check()?;
    if args.seg.is_none() {
        super::warn_ignored(&args.params, global);
    }
    let mut inputs: Vec<&Path> = args.meshes.iter().map(PathBuf::as_path).collect();
    inputs.extend(args.seg.as_deref());
    let mut staged = Staged::new(&inputs);
    staged.work_folder(args.work.as_deref());
    staged.file(Some(&args.output))?;
    let warn = |w: &str| global.warn(w);
    let mut shown = Vec::with_capacity(args.meshes.len());
    for path in &args.meshes {
        let (mesh, labels) = match &args.seg {
            Some(seg) => {
                let input = input_mesh(path, &warn)?;
                let per_face =
                    morphoseg_io::read_seg(seg, Some(input.provenance.input_faces as usize))?;
                let labels = input.provenance.per_working_face(&per_face, u32::MAX);
                (input, labels)
            }
            None => segmented(path, &args.params, args.work.as_deref(), global)?,
        };
        shown.push(Shown {
            title: file_name(path),
            mesh,
            labels,
        });
    }
    let page = PageOptions {
        title: String::new(),
        max_faces: args.max_faces as usize,
        up: args.up.index(),
    };
    let summaries = write_view(&mut staged, &args.output, &shown, page)?;
    staged.finish()?;
    if !global.quiet {
        crate::outln!("{}", summary_line(&args.output, &summaries))?;
    }
    Ok(())
}

/// One mesh for a page: its heading, the mesh as loaded, one label per triangle.
pub struct Shown {
    /// Heading.
    pub title: String,
    /// The input mesh.
    pub mesh: Arc<MeshArtifact>,
    /// Per triangle of `mesh`.
    pub labels: Vec<u32>,
}

/// The input mesh of `path` and its regions per triangle, by the pipeline with `params`.
pub fn segmented(
    path: &Path,
    params: &PipelineParams,
    work: Option<&Path>,
    global: Global,
) -> Result<(Arc<MeshArtifact>, Vec<u32>)> {
    let stages = crate::progress::Stages::new(path, global);
    let mut run = stages.open(path, params, work)?;
    let result = Segmented::of(&mut run)?;
    for note in &run.notes {
        stages.warn(note);
    }
    let labels = result.per_input_triangle();
    Ok((result.input, labels))
}

/// Stages the page of `shown` at `path` (claimed in `staged`), titled after them.
pub fn write_view(
    staged: &mut Staged,
    path: &Path,
    shown: &[Shown],
    mut options: PageOptions,
) -> Result<Vec<PanelSummary>> {
    let panels: Vec<Panel<'_>> = shown
        .iter()
        .map(|s| Panel {
            title: &s.title,
            mesh: &s.mesh.mesh,
            labels: &s.labels,
        })
        .collect();
    let titles: Vec<&str> = shown.iter().map(|s| s.title.as_str()).collect();
    options.title = page_title(&titles);
    let mut written = Ok(Vec::new());
    staged.write(path, |w| {
        written = write_page(w, &panels, &options);
        Ok(())
    })?;
    written.map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
}

/// `PAGE: 2 meshes with 9 regions (1.2 MB)`, after the page is in place.
pub fn summary_line(path: &Path, summaries: &[PanelSummary]) -> String {
    let regions: usize = summaries.iter().map(|s| s.regions).sum();
    let proxies = summaries.iter().filter(|s| s.shown_faces < s.faces).count();
    let size = std::fs::metadata(path).map_or(0, |m| m.len());
    format!(
        "{}: {} with {} ({:.1} MB){}",
        path.display(),
        plural(summaries.len(), "mesh", "meshes"),
        plural(regions, "region", "regions"),
        size as f64 / 1e6,
        match proxies {
            0 => String::new(),
            n => format!(", {} drawn through a proxy", plural(n, "mesh", "meshes")),
        }
    )
}

/// Refuses a page name that is not .html, before any work.
pub fn check_page_name(path: &Path) -> Result<()> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("html") || e.eq_ignore_ascii_case("htm"))
    {
        Ok(())
    } else {
        bail!(
            "{}: the page is written as HTML (use a .html name)",
            path.display()
        )
    }
}

pub fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

fn page_title(names: &[&str]) -> String {
    match names {
        [one] => format!("{one} — morphoseg"),
        [first, rest @ ..] => format!("{first} and {} more — morphoseg", rest.len()),
        [] => "morphoseg".to_owned(),
    }
}
