//! How the CLI runs the curvature and graph stages and names their artifacts: the parameter
//! strings and digests that make each artifact's cache key, and loading "a mesh or the
//! previous stage's artifact" for every command.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use morphoseg_core::artifact::{self, ArtifactKind, CurvatureArtifact, Digest};
use morphoseg_core::maps::CurvatureMap;
use morphoseg_curvature::{CurvatureMethod, CurvatureParams, DEFAULT_QUADRIC_RINGS};

use crate::input::{Input, parse_input};

/// `--method` values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodName {
    /// Rusinkiewicz 2004 (trimesh2): one ring, fast, exact on spheres; noise-sensitive.
    #[default]
    Rusinkiewicz,
    /// Quadric fit over --rings rings (libigl-style): robust on noisy scans, slower.
    Quadric,
}

/// Curvature options shared by every command that may compute curvature.
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct CurvatureOptions {
    /// Curvature estimator.
    #[arg(long, value_enum, default_value_t = MethodName::Rusinkiewicz)]
    pub method: MethodName,
    /// Neighbourhood of the quadric fit, in edge rings.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_QUADRIC_RINGS,
          value_parser = clap::value_parser!(u32).range(1..=64))]
    pub rings: u32,
}

impl CurvatureOptions {
    pub fn params(self) -> CurvatureParams {
        CurvatureParams {
            method: match self.method {
                MethodName::Rusinkiewicz => CurvatureMethod::Rusinkiewicz,
                MethodName::Quadric => CurvatureMethod::QuadricFit { rings: self.rings },
            },
        }
    }

    /// The method and the parameters it uses, e.g. `quadric rings=5` (rings mean nothing to
    /// Rusinkiewicz, so they do not enter its key).
    pub fn describe(self) -> String {
        match self.method {
            MethodName::Rusinkiewicz => "rusinkiewicz".to_owned(),
            MethodName::Quadric => format!("quadric rings={}", self.rings),
        }
    }
}

/// The two halves of an artifact's cache key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageKey {
    pub input: Digest,
    pub params: Digest,
}

impl StageKey {
    /// The key of the stage that consumes this one's output: its input digest covers everything
    /// upstream.
    pub fn then(self, params: &str) -> Self {
        Self {
            input: Digest::combine(&[self.input, self.params]),
            params: Digest::of_bytes(params.as_bytes()),
        }
    }
}

/// True when `--method` or `--rings` was typed (not defaulted).
pub fn curvature_options_given(matches: &clap::ArgMatches) -> bool {
    ["method", "rings"]
        .iter()
        .any(|id| matches.value_source(id) == Some(clap::parser::ValueSource::CommandLine))
}

/// Parameter string of the load stage (which has none).
pub const LOAD_PARAMS: &str = "morphoseg load v1";

pub fn curvature_params(options: CurvatureOptions) -> String {
    format!("morphoseg curvature v1 {}", options.describe())
}

pub fn graph_params(map: CurvatureMap) -> String {
    format!("morphoseg graph v1 map={}", map.name())
}

/// A curvature field and its mesh, computed now or read from an artifact.
pub struct Curvature {
    pub artifact: CurvatureArtifact,
    pub key: StageKey,
    /// Reading and parsing the input.
    pub load_time: Duration,
    /// Estimating curvature (zero when read from an artifact).
    pub compute_time: Duration,
}

/// Reads `path`: a curvature artifact is used as it is (then `options` must not ask for
/// another method); a mesh file or mesh artifact gets its curvature computed with `options`.
pub fn load_curvature(
    path: &Path,
    options: CurvatureOptions,
    options_given: bool,
    warn: impl Fn(&str),
) -> Result<Curvature> {
    let started = Instant::now();
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    if artifact::is_artifact(&bytes) {
        let header = artifact::decode_header(&bytes)
            .with_context(|| format!("{}: not a usable artifact", path.display()))?;
        if header.kind == ArtifactKind::Curvature {
            let (header, art) = artifact::decode::<CurvatureArtifact>(&bytes)
                .with_context(|| format!("{}: not a usable curvature artifact", path.display()))?;
            if options_given {
                bail!(
                    "{}: already holds curvature ({}); --method/--rings apply to meshes only",
                    path.display(),
                    art.method
                );
            }
            return Ok(Curvature {
                artifact: art,
                key: StageKey {
                    input: header.input_digest,
                    params: header.params_digest,
                },
                load_time: started.elapsed(),
                compute_time: Duration::ZERO,
            });
        }
    }
    let read_time = started.elapsed();
    let input = parse_input(path, &bytes, read_time, warn)?;
    let load_key = mesh_key(&bytes, &input);
    drop(bytes);
    let load_time = started.elapsed();
    let computed = Instant::now();
    let field = morphoseg_curvature::compute_curvature(&input.mesh, &options.params())
        .with_context(|| format!("{}: curvature", path.display()))?;
    Ok(Curvature {
        key: load_key.then(&curvature_params(options)),
        artifact: CurvatureArtifact {
            mesh: input.mesh,
            field,
            method: options.describe(),
            polygon_of_face: input.polygon_of_face,
        },
        load_time,
        compute_time: computed.elapsed(),
    })
}

/// Key of a loaded mesh: the digest of its file (a mesh artifact keeps its own key).
fn mesh_key(bytes: &[u8], input: &Input) -> StageKey {
    if input.source.is_none()
        && let Ok(header) = artifact::decode_header(bytes)
    {
        return StageKey {
            input: header.input_digest,
            params: header.params_digest,
        };
    }
    StageKey {
        input: Digest::of_bytes(bytes),
        params: Digest::of_bytes(LOAD_PARAMS.as_bytes()),
    }
}

/// `--attribute` values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum AttributeName {
    /// Basin area (face areas for a mesh, 1 per vertex for a plain graph).
    Area,
    /// Basin depth (dynamics): the level where it meets a deeper basin minus its own minimum.
    Depth,
    /// Volume of the lake the basin holds (area × depth, summed over nested components).
    #[default]
    Volume,
}

impl AttributeName {
    pub fn attribute(self) -> morphoseg_comptree::Attribute {
        match self {
            Self::Area => morphoseg_comptree::Attribute::Area,
            Self::Depth => morphoseg_comptree::Attribute::Depth,
            Self::Volume => morphoseg_comptree::Attribute::Volume,
        }
    }
}

/// Filtering options shared by `tree` and `graph-watershed`.
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct FilterOptions {
    /// What ranks the minima.
    #[arg(long, value_enum, default_value_t = AttributeName::Volume)]
    pub attribute: AttributeName,
    /// Keep the N most significant minima: exactly N regions (at least one per connected
    /// component; all minima when there are fewer).
    #[arg(long, value_name = "N", conflicts_with = "threshold",
          value_parser = clap::value_parser!(u32).range(1..))]
    pub regions: Option<u32>,
    /// Keep the minima whose extinction value (of the attribute) is at least T.
    #[arg(long, value_name = "T")]
    pub threshold: Option<f64>,
}

impl FilterOptions {
    pub fn params(self) -> morphoseg_comptree::TreeParams {
        use morphoseg_comptree::Selection;
        morphoseg_comptree::TreeParams {
            attribute: self.attribute.attribute(),
            selection: match (self.regions, self.threshold) {
                (Some(n), _) => Selection::Regions(n),
                (None, Some(t)) => Selection::Threshold(t),
                (None, None) => Selection::All,
            },
        }
    }

    pub fn describe(self) -> String {
        let selection = match (self.regions, self.threshold) {
            (Some(n), _) => format!("regions={n}"),
            (None, Some(t)) => format!("threshold={t:e}"),
            (None, None) => "all".to_owned(),
        };
        format!(
            "attribute={} {selection}",
            self.attribute.attribute().name()
        )
    }

    /// Warnings a user should see when the request could not be met exactly.
    pub fn warnings(self, tree: &morphoseg_comptree::FilteredTree) -> Vec<String> {
        self.regions
            .and_then(|n| {
                region_count_warning(n, tree.minima.len() as u32, tree.kept, tree.components)
            })
            .into_iter()
            .collect()
    }
}

/// Why `--regions n` did not give n regions: fewer minima than asked, or more connected
/// components than asked (each keeps a region). `None` when it did.
pub fn region_count_warning(n: u32, minima: u32, kept: u32, components: u32) -> Option<String> {
    if n > minima {
        Some(format!(
            "--regions {n}: the map has only {minima} minima, so {minima} regions"
        ))
    } else if n < kept {
        Some(format!(
            "--regions {n}: the graph has {components} connected components, each keeps a region"
        ))
    } else {
        None
    }
}

pub fn tree_params(options: FilterOptions) -> String {
    format!("morphoseg tree v1 {}", options.describe())
}

pub const WATERSHED_PARAMS: &str = "morphoseg watershed v1 msf";
