//! Pictures of segmented meshes without a GPU or a display: a small software rasterizer.
//!
//! [`render`] draws `views` orthographic views around the vertical (y) axis, side by side in
//! one RGB image: flat shading with a headlight (two-sided, so inconsistently oriented meshes
//! still look solid), each region in its own colour — adjacent regions always get different
//! palette entries (a greedy colouring of the region adjacency graph) — and one-pixel dark
//! borders where the visible region changes. Without labels the mesh is drawn in one grey.
//!
//! A pure function of a mesh and labels returning pixels; encoding them (PNG) is the CLI's job.

pub mod palette;

use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{cross, dot, normalize, sub};
use morphoseg_mesh::topology::EdgeTable;
use rayon::prelude::*;

/// What to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderOptions {
    /// Width of the whole image in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Views around the vertical axis, side by side (each `width / views` wide).
    pub views: u32,
    /// The axis drawn upright (0 x, 1 y, 2 z); `None`: [`upright_axis`].
    pub up: Option<usize>,
}

impl RenderOptions {
    /// Checks the size before any work: each view at least 8×8 pixels, the image at most 2^26.
    pub fn check(&self) -> Result<(), RenderError> {
        let Self {
            width,
            height,
            views,
            up: _,
        } = *self;
        let tile = width.checked_div(views).unwrap_or(0);
        if tile < 8 || height < 8 || u64::from(width) * u64::from(height) > 1 << 26 {
            return Err(RenderError::BadSize {
                width,
                height,
                views,
            });
        }
        Ok(())
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 1600,
            height: 600,
            views: 4,
            up: None,
        }
    }
}

/// An 8-bit RGB image, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `3 · width · height` bytes.
    pub rgb: Vec<u8>,
}

impl Image {
    /// `images` side by side, left to right, top-aligned on a white ground as tall as the
    /// tallest.
    #[must_use]
    pub fn side_by_side(images: &[Image]) -> Image {
        let width: u32 = images.iter().map(|i| i.width).sum();
        let height = images.iter().map(|i| i.height).max().unwrap_or(0);
        let mut rgb = vec![255u8; 3 * width as usize * height as usize];
        let mut left = 0usize;
        for image in images {
            let row = 3 * image.width as usize;
            for (y, source) in image.rgb.chunks_exact(row.max(1)).enumerate() {
                let start = 3 * (y * width as usize + left);
                rgb[start..start + row].copy_from_slice(source);
            }
            left += image.width as usize;
        }
        Image { width, height, rgb }
    }
}

/// Why nothing can be drawn.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// Sizes out of range.
    #[error(
        "image {width}×{height} with {views} views: each view needs at least 8×8 pixels and the image at most 2^26 pixels"
    )]
    BadSize {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Views.
        views: u32,
    },
    /// Labels do not match the mesh.
    #[error("{found} labels for {faces} faces")]
    LabelCount {
        /// Faces.
        faces: usize,
        /// Labels.
        found: usize,
    },
    /// The mesh breaks an invariant.
    #[error("invalid mesh: {0}")]
    InvalidMesh(#[from] morphoseg_mesh::InvariantError),
}

const BACKGROUND: [u8; 3] = [255, 255, 255];
const BORDER: [u8; 3] = [25, 25, 25];
const NO_FACE: u32 = u32::MAX;

/// Labels renumbered `0..k` in increasing order of the `k` distinct labels (dense labels are
/// unchanged).
fn compact_labels(labels: &[u32]) -> Vec<u32> {
    let mut distinct = labels.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct
        .last()
        .is_none_or(|&m| m as usize + 1 == distinct.len())
    {
        return labels.to_vec();
    }
    labels
        .iter()
        .map(|l| distinct.binary_search(l).map_or(0, |i| i as u32))
        .collect()
}

/// Colour of every region: its own palette colour when there are at most 20, else a greedy
/// colouring in label order such that regions sharing a mesh edge never share a colour.
/// Labels are dense (`0..k`; [`render`] renumbers any others), one per face.
#[must_use]
pub fn region_colours(mesh: &Mesh, labels: &[u32]) -> Vec<[u8; 3]> {
    let regions = labels.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); regions];
    let table = EdgeTable::new(mesh);
    for e in 0..table.len() {
        let sides = table.sides(e);
        for w in sides.windows(2) {
            let (a, b) = (labels[(w[0] / 3) as usize], labels[(w[1] / 3) as usize]);
            if a != b {
                neighbours[a as usize].push(b);
                neighbours[b as usize].push(a);
            }
        }
    }
    if regions <= 20 {
        // Few regions: every one its own palette colour.
        return (0..regions as u32).map(palette::label_colour).collect();
    }
    let mut colour_index = vec![u32::MAX; regions];
    for region in 0..regions {
        let taken: Vec<u32> = neighbours[region]
            .iter()
            .map(|&n| colour_index[n as usize])
            .collect();
        // Some colour among the first `taken.len() + 1` is always free.
        colour_index[region] = (0..=taken.len() as u32)
            .find(|c| !taken.contains(c))
            .unwrap_or(0);
    }
    colour_index
        .into_iter()
        .map(palette::label_colour)
        .collect()
}

/// The axis drawn upright (0 x, 1 y, 2 z): the bounding box's longest side, y on ties, so Z-up
/// scans and tall CAD parts stand as they were modelled.
#[must_use]
pub fn upright_axis(mesh: &Mesh) -> usize {
    let (low, high) = mesh.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
    let extent: [f64; 3] = std::array::from_fn(|i| high[i] - low[i]);
    (0..3).fold(1, |best, i| if extent[i] > extent[best] { i } else { best })
}

/// Where the mesh sits in every view: the bounding sphere fitted into a tile, the longest side
/// of the bounding box upright.
struct Frame {
    centre: [f64; 3],
    scale: f64,
    up: usize,
    side: usize,
    depth_axis: usize,
    width: usize,
    height: usize,
}

impl Frame {
    fn new(mesh: &Mesh, tile: u32, height: u32, up: usize) -> Self {
        let (low, high) = mesh.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
        let centre: [f64; 3] = std::array::from_fn(|i| 0.5 * (low[i] + high[i]));
        let radius = mesh
            .positions
            .iter()
            .map(|p| dot(sub(*p, centre), sub(*p, centre)).sqrt())
            .fold(0.0f64, f64::max)
            .max(1e-300);
        Self {
            centre,
            scale: 0.46 * f64::from(tile.min(height)) / radius,
            up,
            side: (up + 1) % 3,
            depth_axis: (up + 2) % 3,
            width: tile as usize,
            height: height as usize,
        }
    }

    /// Pixel coordinates (x right, y down) and depth in pixels (larger is nearer) of a point
    /// seen after turning by `angle` about the upright axis and tilting by 20° so tops show.
    fn project(&self, p: [f64; 3], (sa, ca): (f64, f64)) -> [f64; 3] {
        let (st, ct) = 0.35f64.sin_cos();
        let d = sub(p, self.centre);
        let (dx, dy, dz) = (d[self.side], d[self.up], d[self.depth_axis]);
        let x = ca * dx + sa * dz;
        let z = -sa * dx + ca * dz;
        let y = ct * dy - st * z;
        let z = st * dy + ct * z;
        [
            0.5 * self.width as f64 + self.scale * x,
            0.5 * self.height as f64 - self.scale * y,
            self.scale * z,
        ]
    }
}

/// One view: z-buffered flat triangles, then colours, shading and region borders.
fn draw_view(
    mesh: &Mesh,
    labels: Option<&[u32]>,
    colours: Option<&[[u8; 3]]>,
    frame: &Frame,
    angle: f64,
) -> Vec<[u8; 3]> {
    let turn = angle.sin_cos();
    let screen: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .map(|&p| frame.project(p, turn))
        .collect();
    let (w, h) = (frame.width, frame.height);
    let mut depth = vec![f64::NEG_INFINITY; w * h];
    let mut face_at = vec![NO_FACE; w * h];
    let mut shade = vec![0.0f64; mesh.faces.len()];
    for (f, face) in mesh.faces.iter().enumerate() {
        let [a, b, c] = face.map(|v| screen[v as usize]);
        // Two-sided headlight from the viewer, plus ambient.
        shade[f] = 0.35 + 0.65 * normalize(cross(sub(b, a), sub(c, a)))[2].abs();
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil() as usize).min(w - 1);
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let y1 = (a[1].max(b[1]).max(c[1]).ceil() as usize).min(h - 1);
        for y in y0..=y1 {
            let py = y as f64 + 0.5;
            for x in x0..=x1 {
                let px = x as f64 + 0.5;
                let edge = |p: [f64; 3], q: [f64; 3]| {
                    ((q[0] - p[0]) * (py - p[1]) - (q[1] - p[1]) * (px - p[0])) / area
                };
                let (wa, wb, wc) = (edge(b, c), edge(c, a), edge(a, b));
                if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                    continue;
                }
                let z = wa * a[2] + wb * b[2] + wc * c[2];
                let i = y * w + x;
                if z > depth[i] {
                    depth[i] = z;
                    face_at[i] = f as u32;
                }
            }
        }
    }
    let region_of = |f: u32| labels.map_or(0, |l| l[f as usize]);
    let colour_of = |f: u32| match (labels, colours) {
        (Some(l), Some(c)) => c[l[f as usize] as usize],
        _ => [190, 190, 190],
    };
    let mut pixels = vec![BACKGROUND; w * h];
    for y in 0..h {
        for x in 0..w {
            let f = face_at[y * w + x];
            if f == NO_FACE {
                continue;
            }
            let region = region_of(f);
            let differs = |nx: usize, ny: usize| {
                nx < w && ny < h && {
                    let g = face_at[ny * w + nx];
                    g != NO_FACE && region_of(g) != region
                }
            };
            pixels[y * w + x] = if labels.is_some() && (differs(x + 1, y) || differs(x, y + 1)) {
                BORDER
            } else {
                colour_of(f).map(|c| (f64::from(c) * shade[f as usize]).round().min(255.0) as u8)
            };
        }
    }
    pixels
}

/// Draws the mesh (coloured by `labels` when given).
pub fn render(
    mesh: &Mesh,
    labels: Option<&[u32]>,
    options: &RenderOptions,
) -> Result<Image, RenderError> {
    mesh.validate()?;
    let RenderOptions {
        width,
        height,
        views,
        up,
    } = *options;
    options.check()?;
    let tile = width / views;
    if let Some(l) = labels
        && l.len() != mesh.faces.len()
    {
        return Err(RenderError::LabelCount {
            faces: mesh.faces.len(),
            found: l.len(),
        });
    }
    // Sized by the regions present, not by the largest label a file may hold.
    let compact = labels.map(compact_labels);
    let labels = compact.as_deref();
    let colours = labels.map(|l| region_colours(mesh, l));
    let frame = Frame::new(
        mesh,
        tile,
        height,
        up.map_or_else(|| upright_axis(mesh), |a| a % 3),
    );
    let tiles: Vec<Vec<[u8; 3]>> = (0..views)
        .into_par_iter()
        .map(|view| {
            let angle = std::f64::consts::TAU * f64::from(view) / f64::from(views);
            draw_view(mesh, labels, colours.as_deref(), &frame, angle)
        })
        .collect();
    let mut rgb = vec![0u8; 3 * width as usize * height as usize];
    for y in 0..height as usize {
        for x in 0..width as usize {
            let (view, tx) = (x / tile as usize, x % tile as usize);
            let colour = tiles
                .get(view)
                .map_or(BACKGROUND, |t| t[y * tile as usize + tx]);
            let i = 3 * (y * width as usize + x);
            rgb[i..i + 3].copy_from_slice(&colour);
        }
    }
    Ok(Image { width, height, rgb })
}
