//! Self-contained HTML pages that show segmented meshes in a browser.
//!
//! [`write_page`] turns one or more [`Panel`]s (a mesh and one label per face) into a single
//! HTML file: the mesh data as base64 arrays in a JSON block, and the page script — three.js and
//! `tools/view/src/viewer.js`, bundled by `tools/view/bundle.sh` into `assets/viewer.js` and
//! embedded here at compile time. The page needs no network and opens from a file URL: orbit,
//! zoom and pan, each region in its own colour (neighbours always differ, as in the pictures),
//! a region's id, area share and face count on hover or click, and a legend.
//!
//! Meshes larger than [`PageOptions::max_faces`] are shown through a vertex-clustered proxy
//! (each proxy face keeps the label of the face it was made from): the page stays a few
//! megabytes and loads in seconds; region areas and face counts are always the full mesh's.
//!
//! Owns the page format; depends on `core::mesh` and `render` (the colours, the upright axis)
//! only — never on the pipeline or the CLI, which choose the labels.

use std::io::Write;

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;
use morphoseg_mesh::Mesh;
use morphoseg_mesh::geometry::ClusteredProxy;
use morphoseg_render::{palette, region_colours, upright_axis};

/// The page script: three.js with OrbitControls and the viewer, one minified classic script.
const SCRIPT: &str = include_str!("../assets/viewer.js");

/// Label of a face that belongs to no region.
pub const UNASSIGNED: u32 = u32::MAX;

/// One mesh on the page.
#[derive(Clone, Copy, Debug)]
pub struct Panel<'a> {
    /// Heading above the view (the file name, or a query result's rank and score).
    pub title: &'a str,
    /// The mesh (triangles).
    pub mesh: &'a Mesh,
    /// One label per face of `mesh`; [`UNASSIGNED`] for none.
    pub labels: &'a [u32],
}

/// Page-wide settings.
#[derive(Clone, Debug)]
pub struct PageOptions {
    /// The page's title (browser tab).
    pub title: String,
    /// Above this many faces a panel shows a clustered proxy of about this many.
    pub max_faces: usize,
    /// The axis the camera keeps up (0 x, 1 y, 2 z); `None`: each mesh's [`upright_axis`].
    pub up: Option<usize>,
}

/// What a page shows, per panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PanelSummary {
    /// Faces of the mesh.
    pub faces: usize,
    /// Faces drawn (fewer when the mesh was shown through a proxy).
    pub shown_faces: usize,
    /// Regions (unassigned faces count as one).
    pub regions: usize,
}

/// Why no page was written.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// Labels do not match the mesh.
    #[error("panel {panel}: {found} labels for {faces} faces")]
    LabelCount {
        /// Panel index.
        panel: usize,
        /// Faces of its mesh.
        faces: usize,
        /// Labels given.
        found: usize,
    },
    /// The mesh breaks an invariant.
    #[error("panel {panel}: invalid mesh: {source}")]
    InvalidMesh {
        /// Panel index.
        panel: usize,
        /// What is wrong.
        source: morphoseg_mesh::InvariantError,
    },
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// A region as the page lists it.
#[derive(serde::Serialize)]
struct RegionEntry {
    /// The label (`None` for unassigned faces).
    id: Option<u32>,
    colour: String,
    /// Share of the mesh's area.
    area: f64,
    /// Faces of the full mesh.
    faces: usize,
}

#[derive(serde::Serialize)]
struct PanelData {
    title: String,
    subtitle: String,
    /// Index of the upright axis (0 x, 1 y, 2 z).
    up: usize,
    /// Little-endian f32 triples, centred on the bounding box.
    positions: String,
    /// Little-endian u32 triangles, sorted by region.
    indices: String,
    /// Per region (in `regions` order): first index and index count in `indices`.
    groups: Vec<[usize; 2]>,
    regions: Vec<RegionEntry>,
}

#[derive(serde::Serialize)]
struct PageData {
    panels: Vec<PanelData>,
}

/// Writes one self-contained HTML page showing `panels` side by side.
pub fn write_page(
    w: &mut dyn Write,
    panels: &[Panel<'_>],
    options: &PageOptions,
) -> Result<Vec<PanelSummary>, ViewError> {
    let mut data = PageData { panels: Vec::new() };
    let mut summaries = Vec::with_capacity(panels.len());
    for (index, panel) in panels.iter().enumerate() {
        let (entry, summary) = panel_data(index, panel, options)?;
        data.panels.push(entry);
        summaries.push(summary);
    }
    let json = serde_json::to_string(&data).map_err(std::io::Error::other)?;
    write!(
        w,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta name=\"generator\" content=\"morphoseg {version}\">\n<title>{title}</title>\n\
         <style>{STYLE}</style>\n</head>\n<body>\n<main id=\"panels\"></main>\n\
         <noscript>This page draws the mesh with JavaScript and WebGL.</noscript>\n\
         <script type=\"application/json\" id=\"morphoseg-data\">",
        version = env!("CARGO_PKG_VERSION"),
        title = escape_html(&options.title),
    )?;
    // '<' appears only inside JSON strings, where \u003c means the same: no `</script>` or
    // `<!--` can end the block early.
    w.write_all(json.replace('<', "\\u003c").as_bytes())?;
    w.write_all(b"</script>\n<script>")?;
    w.write_all(SCRIPT.as_bytes())?;
    w.write_all(b"</script>\n</body>\n</html>\n")?;
    Ok(summaries)
}

const STYLE: &str = "\
:root{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;color:#222;background:#fff}\
body{margin:0}main{display:grid;gap:12px;padding:12px;\
grid-template-columns:repeat(auto-fit,minmax(340px,1fr))}\
.panel{display:flex;flex-direction:column;border:1px solid #ddd;border-radius:6px;overflow:hidden}\
header{padding:8px 12px;border-bottom:1px solid #eee}h2{margin:0;font-size:15px;word-break:break-all}\
.subtitle{margin:2px 0 0;font-size:12px;color:#666}\
.stage{position:relative;height:min(70vh,560px);min-height:260px}\
.stage canvas{width:100%;height:100%;display:block;touch-action:none}\
.info{margin:0;padding:6px 12px;font-size:13px;background:#fafafa;border-top:1px solid #eee;min-height:1.3em}\
.legend{list-style:none;margin:0;padding:6px 12px;max-height:180px;overflow:auto;font-size:12px;\
columns:2 150px}.legend li{display:flex;gap:6px;align-items:center;padding:1px 2px;cursor:pointer;\
break-inside:avoid}.legend li.selected{background:#e8eefc}.legend .share{margin-left:auto;color:#666}\
.legend .more{cursor:default;color:#666}\
.swatch{width:12px;height:12px;border-radius:2px;flex:none;border:1px solid rgba(0,0,0,.25)}\
.error{color:#a00;padding:12px}";

fn escape_html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn panel_data(
    index: usize,
    panel: &Panel<'_>,
    options: &PageOptions,
) -> Result<(PanelData, PanelSummary), ViewError> {
    let max_faces = options.max_faces;
    let mesh = panel.mesh;
    mesh.validate().map_err(|source| ViewError::InvalidMesh {
        panel: index,
        source,
    })?;
    if panel.labels.len() != mesh.faces.len() {
        return Err(ViewError::LabelCount {
            panel: index,
            faces: mesh.faces.len(),
            found: panel.labels.len(),
        });
    }
    let regions = Regions::new(mesh, panel.labels);
    let proxy = (mesh.faces.len() > max_faces).then(|| ClusteredProxy::new(mesh, max_faces));
    let (shown, shown_region): (&Mesh, Vec<u32>) = match &proxy {
        Some(p) => (
            &p.mesh,
            p.origin
                .iter()
                .map(|&f| regions.of_face[f as usize])
                .collect(),
        ),
        None => (mesh, regions.of_face.clone()),
    };
    let (positions, indices, groups) = display_arrays(shown, &shown_region, regions.entries.len());
    let faces = mesh.faces.len();
    let shown_faces = shown.faces.len();
    let count = regions.entries.len();
    let proxy_note = match proxy {
        Some(_) => format!(
            " · shown through a clustered proxy of {}",
            plural(shown_faces, "face")
        ),
        None => String::new(),
    };
    let subtitle = format!(
        "{} · {}{proxy_note}",
        plural(count, "region"),
        plural(faces, "face")
    );
    let data = PanelData {
        title: panel.title.to_owned(),
        subtitle,
        up: options.up.map_or_else(|| upright_axis(mesh), |a| a % 3),
        positions: BASE64.encode(positions),
        indices: BASE64.encode(indices),
        groups,
        regions: regions.entries,
    };
    let summary = PanelSummary {
        faces,
        shown_faces,
        regions: count,
    };
    Ok((data, summary))
}

/// `n word` or `n words`, with thousands separators.
fn plural(n: usize, word: &str) -> String {
    let digits = n.to_string();
    let mut grouped = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            grouped.push(',');
        }
        grouped.push(c);
    }
    let s = if n == 1 { "" } else { "s" };
    format!("{grouped} {word}{s}")
}

/// The regions of a labelling, in label order with unassigned faces last.
struct Regions {
    entries: Vec<RegionEntry>,
    /// Per face, its index in `entries`.
    of_face: Vec<u32>,
}

impl Regions {
    fn new(mesh: &Mesh, labels: &[u32]) -> Self {
        let mut distinct = labels.to_vec();
        distinct.sort_unstable();
        distinct.dedup();
        let of_face: Vec<u32> = labels
            .iter()
            .map(|l| distinct.partition_point(|d| d < l) as u32)
            .collect();
        let mut colours = region_colours(mesh, &of_face);
        let mut area = vec![0.0f64; distinct.len()];
        let mut faces = vec![0usize; distinct.len()];
        for (f, &r) in of_face.iter().enumerate() {
            area[r as usize] += mesh.face_area(f);
            faces[r as usize] += 1;
        }
        let total: f64 = area.iter().sum();
        if distinct.last() == Some(&UNASSIGNED)
            && let Some(last) = colours.last_mut()
        {
            *last = palette::UNASSIGNED;
        }
        let entries = distinct
            .iter()
            .enumerate()
            .map(|(r, &label)| RegionEntry {
                id: (label != UNASSIGNED).then_some(label),
                colour: format!(
                    "#{:02x}{:02x}{:02x}",
                    colours[r][0], colours[r][1], colours[r][2]
                ),
                area: if total > 0.0 {
                    area[r] / total
                } else {
                    faces[r] as f64 / mesh.faces.len().max(1) as f64
                },
                faces: faces[r],
            })
            .collect();
        Self { entries, of_face }
    }
}

/// Vertex positions (referenced vertices only, centred, f32) and triangles sorted by region
/// (a counting sort: stable, so each region keeps the mesh's face order), little-endian bytes,
/// with each region's index range.
fn display_arrays(
    mesh: &Mesh,
    region_of_face: &[u32],
    regions: usize,
) -> (Vec<u8>, Vec<u8>, Vec<[usize; 2]>) {
    let (low, high) = mesh.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
    let centre: [f64; 3] = std::array::from_fn(|i| 0.5 * (low[i] + high[i]));
    let mut new_index = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    let mut kept = 0u32;
    for face in &mesh.faces {
        for &v in face {
            if new_index[v as usize] == u32::MAX {
                new_index[v as usize] = kept;
                kept += 1;
                for (i, x) in mesh.positions[v as usize].iter().enumerate() {
                    positions.extend_from_slice(&((x - centre[i]) as f32).to_le_bytes());
                }
            }
        }
    }
    let mut start = vec![0usize; regions + 1];
    for &r in region_of_face {
        start[r as usize + 1] += 1;
    }
    for r in 0..regions {
        start[r + 1] += start[r];
    }
    let groups = (0..regions)
        .map(|r| [3 * start[r], 3 * (start[r + 1] - start[r])])
        .collect();
    let mut order = vec![0u32; mesh.faces.len()];
    for (f, &r) in region_of_face.iter().enumerate() {
        order[start[r as usize]] = f as u32;
        start[r as usize] += 1;
    }
    let mut indices = Vec::with_capacity(12 * mesh.faces.len());
    for &f in &order {
        for &v in &mesh.faces[f as usize] {
            indices.extend_from_slice(&new_index[v as usize].to_le_bytes());
        }
    }
    (positions, indices, groups)
}

#[cfg(test)]
mod tests;
