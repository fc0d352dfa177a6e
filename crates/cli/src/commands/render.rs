//! `morphoseg render`: a picture of a mesh and its regions, drawn in software.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use morphoseg_mesh::Mesh;
use morphoseg_render::{Image, RenderOptions, render};

use crate::Global;
use crate::commands::input_mesh;
use crate::staged::Staged;

/// Arguments of `morphoseg render`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Draws --views orthographic views around the vertical axis side by side, flat shaded, each
region in its own colour (adjacent regions always differ) with thin dark borders between
regions. No GPU or display is needed.")]
pub struct Args {
    /// Mesh file or mesh artifact.
    mesh: PathBuf,
    /// Labels to colour by (.seg: one per face of the input file).
    #[arg(long, value_name = "S")]
    seg: Option<PathBuf>,
    /// Output PNG.
    #[arg(short, long, value_name = "OUT.png")]
    output: PathBuf,
    #[command(flatten)]
    picture: PictureOptions,
}

/// Picture size and views, shared with `segment --png`.
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct PictureOptions {
    /// Number of views around the vertical axis.
    #[arg(long, value_name = "N", default_value_t = 4,
          value_parser = clap::value_parser!(u32).range(1..=16))]
    pub views: u32,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1600x600", value_parser = parse_size)]
    pub size: (u32, u32),
    /// The axis drawn upright (auto: the bounding box's longest side).
    #[arg(long, value_enum, default_value_t)]
    pub up: UpAxis,
}

/// The axis a picture or a page keeps upright.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum UpAxis {
    /// The bounding box's longest side (y on ties).
    #[default]
    Auto,
    /// x up.
    X,
    /// y up (most modelling tools).
    Y,
    /// z up (CAD, scanners, Blender).
    Z,
}

impl UpAxis {
    /// The axis index, or `None` for the mesh's own choice.
    #[must_use]
    pub fn index(self) -> Option<usize> {
        match self {
            Self::Auto => None,
            Self::X => Some(0),
            Self::Y => Some(1),
            Self::Z => Some(2),
        }
    }
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{text}`: expected WIDTHxHEIGHT, e.g. 1600x600"))?;
    let parse = |s: &str| {
        s.parse::<u32>()
            .map_err(|_| format!("`{text}`: expected WIDTHxHEIGHT, e.g. 1600x600"))
    };
    Ok((parse(w)?, parse(h)?))
}

impl PictureOptions {
    fn render_options(self) -> RenderOptions {
        RenderOptions {
            width: self.size.0,
            height: self.size.1,
            views: self.views,
            up: self.up.index(),
        }
    }

    /// Checks the size before any work.
    pub fn check(self) -> Result<()> {
        self.render_options().check()?;
        Ok(())
    }
}

/// Renders a PNG into a command's claimed outputs.
pub fn write_picture(
    staged: &mut Staged,
    path: &Path,
    mesh: &Mesh,
    labels: Option<&[u32]>,
    options: PictureOptions,
) -> Result<()> {
    let image = render(mesh, labels, &options.render_options())
        .with_context(|| format!("cannot draw {}", path.display()))?;
    staged.write(path, |w| write_png(w, &image))
}

/// Writes `image` as an 8-bit RGB PNG.
pub fn write_png(w: &mut dyn std::io::Write, image: &Image) -> std::io::Result<()> {
    let mut encoder = png::Encoder::new(w, image.width, image.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(&image.rgb)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    if !args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        bail!(
            "{}: the picture is written as PNG (use a .png name)",
            args.output.display()
        );
    }
    args.picture.check()?;
    let mut inputs = vec![args.mesh.as_path()];
    inputs.extend(args.seg.as_deref());
    let mut staged = Staged::new(&inputs);
    staged.file(Some(&args.output))?;
    let input = input_mesh(&args.mesh, &|w| global.warn(w))?;
    // Labels are per face of the input file; each triangle takes its face's.
    let labels = args
        .seg
        .as_deref()
        .map(|s| morphoseg_io::read_seg(s, Some(input.provenance.input_faces as usize)))
        .transpose()?
        .map(|per_face| input.provenance.per_working_face(&per_face, u32::MAX));
    write_picture(
        &mut staged,
        &args.output,
        &input.mesh,
        labels.as_deref(),
        args.picture,
    )?;
    staged.finish()
}
