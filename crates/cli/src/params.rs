//! The parameters of every pipeline stage, declared once.
//!
//! Each stage has one struct that derives both `clap::Args` and serde: its doc comments are the
//! `--help` text, its serde form is the `run` file's `[segment]` keys, the report's
//! `parameters` and the text hashed into the stage's cache key. Every number is a checked type
//! whose one rule ([`checked_number!`]) serves the command line and the pipeline file alike.
//! [`SegmentParams`] composes them; its keys are flat (`--rings`, `rings = 6`) and unique
//! across stages (a test checks).

use std::fmt;
use std::str::FromStr;

use morphoseg_graph::maps::CurvatureMap;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// What every stage's parameter struct offers the pipeline.
pub trait StageParams:
    Clone + Default + PartialEq + fmt::Debug + Serialize + DeserializeOwned + 'static
{
    /// The same parameters with every option that does not change this stage's result reset
    /// to its default (e.g. `rings` without the quadric fit), so it stays out of cache keys
    /// and labels.
    #[must_use]
    fn effective(&self) -> Self {
        self.clone()
    }

    /// Rules that involve two options (one option's range is checked by its type).
    fn check(&self) -> Result<(), String> {
        Ok(())
    }

    /// The text hashed into the cache key: the effective parameters as compact JSON.
    fn key_text(&self) -> String {
        serde_json::to_string(&self.effective()).unwrap_or_default()
    }

    /// `key=value` pairs of the effective parameters, for labels (`method=quadric rings=6`).
    fn describe(&self) -> String {
        describe_value(&serde_json::to_value(self.effective()).unwrap_or_default())
    }
}

/// `a=1 b=x` for a JSON object (nested objects flattened, nulls left out).
pub fn describe_value(value: &serde_json::Value) -> String {
    let mut parts = Vec::new();
    if let serde_json::Value::Object(map) = value {
        for (key, value) in map {
            match value {
                serde_json::Value::Null => {}
                serde_json::Value::String(s) => parts.push(format!("{key}={s}")),
                serde_json::Value::Object(_) => parts.push(describe_value(value)),
                other => parts.push(format!("{key}={other}")),
            }
        }
    }
    parts.retain(|p| !p.is_empty());
    parts.join(" ")
}

/// A number type with one validity rule, shared by clap (`FromStr`) and serde (`try_from`).
macro_rules! checked_number {
    ($(#[$doc:meta])* $name:ident($repr:ty, wide $wide:ty) = $default:expr; $valid:expr, $rule:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
        pub struct $name($repr);

        impl Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                self.0.serialize(serializer)
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                let value = <$wide>::deserialize(deserializer)?;
                Self::try_from(value).map_err(serde::de::Error::custom)
            }
        }

        impl $name {
            /// What every value must satisfy, in words.
            pub const RULE: &'static str = $rule;

            /// The value.
            #[must_use]
            pub fn get(self) -> $repr {
                self.0
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self($default)
            }
        }

        impl TryFrom<$wide> for $name {
            type Error = String;

            #[allow(clippy::redundant_closure_call, clippy::cast_lossless)]
            fn try_from(value: $wide) -> Result<Self, String> {
                let valid: fn($wide) -> bool = $valid;
                if valid(value) {
                    Ok(Self(value as $repr))
                } else {
                    Err(format!("must be {}", $rule))
                }
            }
        }

        impl From<$name> for $wide {
            #[allow(clippy::cast_lossless)]
            fn from(value: $name) -> $wide {
                value.0 as $wide
            }
        }

        impl FromStr for $name {
            type Err = String;

            fn from_str(text: &str) -> Result<Self, String> {
                let value: $wide = text
                    .trim()
                    .parse()
                    .map_err(|_| format!("must be {}", $rule))?;
                Self::try_from(value)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

/// The load stage has no parameters yet; its struct is the place for them.
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoadParams {}

impl StageParams for LoadParams {}

/// `--repair` values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RepairMode {
    /// Local first (nothing on a clean mesh); voxel when the result is still not a 2-manifold,
    /// was cut into more pieces than it had, or is a soup of loose pieces.
    #[default]
    Auto,
    /// Keep the input's faces: weld, drop degenerate and duplicate faces, cut non-manifold
    /// edges and vertices, orient.
    Local,
    /// Rebuild a closed surface from a voxelization.
    Voxel,
    /// Use the mesh as it is.
    None,
}

impl fmt::Display for RepairMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Auto => "auto",
            Self::Local => "local",
            Self::Voxel => "voxel",
            Self::None => "none",
        })
    }
}

checked_number! {
    /// Cells on the longest side of the voxel grid.
    Resolution(u32, wide i64) = 256;
    |v| (1..=4096).contains(&v), "an integer from 1 to 4096"
}

checked_number! {
    /// Ray directions of the parity vote.
    RayDirections(u32, wide i64) = 3;
    |v| v == 3 || v == 13, "3 or 13"
}

checked_number! {
    /// Radius in cells of the morphological closing.
    ClosingRadius(u32, wide i64) = 0;
    |v| (0..=16).contains(&v), "an integer from 0 to 16"
}

checked_number! {
    /// Taubin λ|μ steps.
    TaubinSteps(u32, wide i64) = 10;
    |v| (0..=1000).contains(&v), "an integer from 0 to 1000"
}

checked_number! {
    /// A face count to decimate to.
    TargetFaces(u32, wide i64) = 5000;
    |v| (4..=2_000_000_000).contains(&v), "an integer from 4 to 2000000000"
}

checked_number! {
    /// A distance as a fraction of the bounding-box diagonal.
    DiagonalFraction(f64, wide f64) = 0.0;
    |v| v.is_finite() && (0.0..=1.0).contains(&v), "a fraction of the bounding-box diagonal from 0 to 1"
}

/// Repair stage.
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RepairParams {
    /// How to repair the mesh before the stages: auto, local, voxel or none.
    #[arg(long, value_enum, default_value_t)]
    pub repair: RepairMode,
    /// Voxel repair: cells on the longest side of the bounding box (1–4096).
    #[arg(long, value_name = "N", default_value_t)]
    pub resolution: Resolution,
    /// Voxel repair: ray directions of the parity vote, 3 (axes) or 13 (with diagonals).
    #[arg(long, value_name = "3|13", default_value_t)]
    pub directions: RayDirections,
    /// Voxel repair: radius in cells of a morphological closing, sealing gaps up to about
    /// twice as wide (0–16; 0: none).
    #[arg(long, value_name = "K", default_value_t)]
    pub closing: ClosingRadius,
    /// Voxel repair: Taubin λ|μ smoothing steps (λ 0.5, μ −0.53; 0–1000).
    #[arg(long, value_name = "N", default_value_t)]
    pub taubin: TaubinSteps,
    /// Voxel repair: faces to decimate to (default: the input's, at least 5000).
    #[arg(long, value_name = "N")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_faces: Option<TargetFaces>,
    /// Local repair: also weld vertices closer than this fraction of the diagonal (0: only
    /// identical positions).
    #[arg(long, value_name = "F", default_value_t)]
    pub weld: DiagonalFraction,
    /// Local repair: fill holes whose boundary is at most this fraction of the diagonal long
    /// (0: none).
    #[arg(long, value_name = "F", default_value_t)]
    pub fill_holes: DiagonalFraction,
}

impl RepairParams {
    /// The repair crate's parameters for a mesh whose bounding-box diagonal is `diagonal`.
    pub fn stage(
        &self,
        diagonal: f64,
    ) -> (
        morphoseg_mesh_repair::LocalParams,
        morphoseg_mesh_repair::VoxelParams,
    ) {
        (
            morphoseg_mesh_repair::LocalParams {
                weld_tolerance: self.weld.get() * diagonal,
                max_hole: self.fill_holes.get() * diagonal,
            },
            morphoseg_mesh_repair::VoxelParams {
                resolution: self.resolution.get(),
                directions: if self.directions.get() == 13 {
                    morphoseg_mesh_repair::Directions::Thirteen
                } else {
                    morphoseg_mesh_repair::Directions::Three
                },
                closing: self.closing.get(),
                smooth: self.taubin.get(),
                target_faces: self.target_faces.map(TargetFaces::get),
            },
        )
    }
}

impl StageParams for RepairParams {
    fn effective(&self) -> Self {
        let defaults = Self::default();
        let local_only = Self {
            resolution: defaults.resolution,
            directions: defaults.directions,
            closing: defaults.closing,
            taubin: defaults.taubin,
            target_faces: None,
            ..self.clone()
        };
        match self.repair {
            RepairMode::None => Self {
                repair: RepairMode::None,
                ..defaults
            },
            RepairMode::Local => local_only,
            RepairMode::Voxel => Self {
                weld: defaults.weld,
                fill_holes: defaults.fill_holes,
                ..self.clone()
            },
            RepairMode::Auto => self.clone(),
        }
    }

    fn describe(&self) -> String {
        let e = self.effective();
        match e.repair {
            RepairMode::None => "none".into(),
            RepairMode::Local => format!("local weld={} fill_holes={}", e.weld, e.fill_holes),
            mode => format!(
                "{mode} resolution={} directions={} closing={} taubin={}",
                e.resolution, e.directions, e.closing, e.taubin
            ),
        }
    }
}

/// `--method` values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Rusinkiewicz 2004 (trimesh2): one ring, fast, exact on spheres; noise-sensitive.
    #[default]
    Rusinkiewicz,
    /// Quadric fit over --rings rings (libigl-style): robust on noisy scans, slower.
    Quadric,
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Rusinkiewicz => "rusinkiewicz",
            Self::Quadric => "quadric",
        })
    }
}

checked_number! {
    /// Neighbourhood of the quadric fit in edge rings.
    Rings(u32, wide i64) = morphoseg_curvature::DEFAULT_QUADRIC_RINGS;
    |v| (1..=64).contains(&v), "an integer from 1 to 64"
}

/// Curvature stage.
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CurvatureParams {
    /// Curvature estimator.
    #[arg(long, value_enum, default_value_t)]
    pub method: Method,
    /// Neighbourhood of the quadric fit, in edge rings (1–64; only with --method quadric).
    #[arg(long, value_name = "N", default_value_t)]
    pub rings: Rings,
}

impl CurvatureParams {
    /// The curvature crate's parameters.
    pub fn stage(&self) -> morphoseg_curvature::CurvatureParams {
        morphoseg_curvature::CurvatureParams {
            method: match self.method {
                Method::Rusinkiewicz => morphoseg_curvature::CurvatureMethod::Rusinkiewicz,
                Method::Quadric => morphoseg_curvature::CurvatureMethod::QuadricFit {
                    rings: self.rings.get(),
                },
            },
        }
    }
}

impl StageParams for CurvatureParams {
    fn effective(&self) -> Self {
        match self.method {
            Method::Rusinkiewicz => Self {
                rings: Rings::default(),
                ..self.clone()
            },
            Method::Quadric => self.clone(),
        }
    }

    fn describe(&self) -> String {
        match self.method {
            Method::Rusinkiewicz => "rusinkiewicz".into(),
            Method::Quadric => format!("quadric rings={}", self.rings),
        }
    }
}

checked_number! {
    /// Passes of one-ring curvature averaging.
    SmoothPasses(u32, wide i64) = 2;
    |v| (0..=100).contains(&v), "an integer from 0 to 100"
}

checked_number! {
    /// Weight of the concave dihedral term.
    DihedralWeight(f64, wide f64) = 0.5;
    |v| v.is_finite() && (0.0..=100.0).contains(&v), "a number from 0 to 100"
}

/// Dual-graph stage (the edge map).
#[derive(Clone, Debug, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraphParams {
    /// Edge map: h, k, d, hinv, m, si, c, or on the minimal curvature k2inv, negk2, negk2c.
    #[arg(long, default_value_t = CurvatureMap::ConcaveMinimal)]
    pub map: CurvatureMap,
    /// Passes of one-ring curvature averaging before the edge average (0–100).
    #[arg(long, value_name = "N", default_value_t)]
    pub smooth: SmoothPasses,
    /// Weight of the concave dihedral term W·(1 − cos θ) on valley edges (0 turns it off).
    #[arg(long, value_name = "W", default_value_t)]
    pub dihedral: DihedralWeight,
}

/// The defaults measured on the Princeton benchmark subset (README).
impl Default for GraphParams {
    fn default() -> Self {
        Self {
            map: CurvatureMap::ConcaveMinimal,
            smooth: SmoothPasses::default(),
            dihedral: DihedralWeight::default(),
        }
    }
}

impl GraphParams {
    /// The graph crate's parameters.
    pub fn stage(&self) -> morphoseg_graph::GraphParams {
        morphoseg_graph::GraphParams {
            map: self.map,
            smoothing_passes: self.smooth.get(),
            concave_dihedral: self.dihedral.get(),
        }
    }
}

impl StageParams for GraphParams {
    fn describe(&self) -> String {
        format!(
            "map {} smooth={} dihedral={}",
            self.map, self.smooth, self.dihedral
        )
    }
}

checked_number! {
    /// Rays per face of the shape diameter.
    SdfRays(u32, wide i64) = 16;
    |v| (1..=256).contains(&v), "an integer from 1 to 256"
}

checked_number! {
    /// Opening angle of the shape diameter's cone, degrees.
    SdfCone(f64, wide f64) = 120.0;
    |v| v.is_finite() && v > 0.0 && v < 180.0, "a number of degrees above 0 and below 180"
}

checked_number! {
    /// Faces that cast rays.
    SdfSamples(u32, wide i64) = 2000;
    |v| (0..=u32::MAX as i64).contains(&v), "0 (every face) or a positive integer below 2^32"
}

checked_number! {
    /// Faces of the proxy large meshes are probed against.
    SdfProxy(u32, wide i64) = 50_000;
    |v| (0..=u32::MAX as i64).contains(&v), "0 (never a proxy) or a positive integer below 2^32"
}

/// Thickness stage (the Shape Diameter Function): computed only when a term uses it.
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(clippy::struct_field_names)] // keys are flat across stages: `sdf_rays`, not `rays`
pub struct ThicknessParams {
    /// Shape diameter: rays cast inwards from each face (1–256).
    #[arg(long, value_name = "N", default_value_t)]
    pub sdf_rays: SdfRays,
    /// Shape diameter: full opening angle of the cone of rays, in degrees.
    #[arg(long, value_name = "DEG", default_value_t)]
    pub sdf_cone: SdfCone,
    /// Shape diameter: at most this many faces cast rays, spread over the mesh (0: every
    /// face).
    #[arg(long, value_name = "N", default_value_t)]
    pub sdf_samples: SdfSamples,
    /// Shape diameter: a mesh with more faces is probed against a vertex-clustered proxy of
    /// about this many faces, so the cost does not grow with the tessellation (0: never).
    #[arg(long, value_name = "N", default_value_t)]
    pub sdf_proxy: SdfProxy,
}

impl ThicknessParams {
    /// The thickness crate's parameters.
    pub fn stage(&self) -> morphoseg_thickness::ThicknessParams {
        morphoseg_thickness::ThicknessParams {
            rays: self.sdf_rays.get(),
            cone_degrees: self.sdf_cone.get(),
            samples: self.sdf_samples.get(),
            proxy_faces: self.sdf_proxy.get(),
        }
    }
}

impl StageParams for ThicknessParams {}

/// `--attribute` values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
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
    /// The component-tree crate's attribute.
    pub fn attribute(self) -> morphoseg_comptree::Attribute {
        match self {
            Self::Area => morphoseg_comptree::Attribute::Area,
            Self::Depth => morphoseg_comptree::Attribute::Depth,
            Self::Volume => morphoseg_comptree::Attribute::Volume,
        }
    }
}

impl fmt::Display for AttributeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.attribute().name())
    }
}

checked_number! {
    /// Weight of the thickness contrast between merging basins.
    MergeThickness(f64, wide f64) = 2.0;
    |v| v.is_finite() && (0.0..=100.0).contains(&v), "a number from 0 to 100"
}

/// The default of `--merge-thickness` where segmentations feed retrieval (`index build`,
/// `retrieval-eval`): 0, the segmentation the retrieval weights were fitted on.
pub fn retrieval_default(arg: clap::Arg) -> clap::Arg {
    arg.default_value("0")
}

/// Component-tree stage.
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HierarchyParams {
    /// What ranks the minima.
    #[arg(long, value_enum, default_value_t)]
    pub attribute: AttributeName,
    /// Thickness contrast: where two basins merge, the one that goes extinct counts
    /// 1 + C·|Δ mean ln thickness| times more, so a thin part joining a thick one (a leg, a
    /// handle, a fin) outranks a split of one part (0 turns it off, and the thickness stage
    /// with it).
    #[arg(long, value_name = "C", default_value_t)]
    pub merge_thickness: MergeThickness,
}

impl StageParams for HierarchyParams {}

/// How many regions to cut: `auto`, `all` or a count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Regions {
    /// Chosen from the tree (`--auto-fraction`).
    #[default]
    Auto,
    /// One region per minimum.
    All,
    /// Exactly this many (all minima when there are fewer; at least one per component).
    Exact(u32),
}

impl Regions {
    const RULE: &'static str = "`auto`, `all` or a positive integer below 2^32";

    fn from_integer(n: i64) -> Result<Self, String> {
        u32::try_from(n)
            .ok()
            .filter(|&n| n > 0)
            .map(Self::Exact)
            .ok_or_else(|| format!("must be {}", Self::RULE))
    }
}

impl FromStr for Regions {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        match text.trim() {
            "auto" => Ok(Self::Auto),
            "all" => Ok(Self::All),
            other => other
                .parse::<i64>()
                .map_err(|_| format!("must be {}", Self::RULE))
                .and_then(Self::from_integer),
        }
    }
}

impl fmt::Display for Regions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Auto => f.write_str("auto"),
            Self::All => f.write_str("all"),
            Self::Exact(n) => write!(f, "{n}"),
        }
    }
}

impl Serialize for Regions {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Exact(n) => serializer.serialize_u32(*n),
            other => serializer.serialize_str(&other.to_string()),
        }
    }
}

impl<'de> Deserialize<'de> for Regions {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Regions;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(Regions::RULE)
            }
            fn visit_i64<E: serde::de::Error>(self, n: i64) -> Result<Regions, E> {
                Regions::from_integer(n).map_err(E::custom)
            }
            fn visit_u64<E: serde::de::Error>(self, n: u64) -> Result<Regions, E> {
                self.visit_i64(i64::try_from(n).unwrap_or(i64::MAX))
            }
            fn visit_str<E: serde::de::Error>(self, text: &str) -> Result<Regions, E> {
                match text {
                    "auto" | "all" => text.parse().map_err(E::custom),
                    _ => Err(E::custom(format!("must be {}", Regions::RULE))),
                }
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

checked_number! {
    /// The extinction fraction of the automatic region count.
    AutoFraction(f64, wide f64) = 0.05;
    |v| v > 0.0 && v <= 1.0, "a number above 0 and at most 1"
}

checked_number! {
    /// A minimum extinction value.
    Threshold(f64, wide f64) = 0.0;
    |v| v.is_finite() && v >= 0.0, "a finite number ≥ 0"
}

/// Selection and watershed stage: which minima to keep, and the cut.
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CutParams {
    /// Regions: a count N (exactly N; all minima when there are fewer, at least one per
    /// connected component), `auto` (chosen from the tree: the default for meshes) or `all`
    /// (one per minimum: the default of graph-watershed).
    #[arg(long, value_name = "N|auto|all", conflicts_with = "threshold")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regions: Option<Regions>,
    /// Keep the minima whose extinction value (of the attribute) is at least T.
    #[arg(long, value_name = "T")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threshold: Option<Threshold>,
    /// With `auto`: keep the minima whose extinction is at least this fraction of the largest
    /// finite one (above 0, at most 1).
    #[arg(long, value_name = "F", default_value_t)]
    pub auto_fraction: AutoFraction,
    /// The same as `--regions auto` (the default).
    #[arg(long, conflicts_with_all = ["regions", "threshold"])]
    #[serde(skip)]
    pub auto: bool,
}

impl CutParams {
    /// Cut exactly `n` regions.
    #[must_use]
    pub fn exact(n: u32) -> Self {
        Self {
            regions: Some(Regions::Exact(n)),
            ..Self::default()
        }
    }

    /// The component-tree crate's selection.
    pub fn selection(&self) -> morphoseg_comptree::Selection {
        use morphoseg_comptree::Selection;
        match (self.regions, self.threshold) {
            (_, Some(t)) => Selection::Threshold(t.get()),
            (Some(Regions::All), None) => Selection::All,
            (Some(Regions::Exact(n)), None) => Selection::Regions(n),
            (Some(Regions::Auto) | None, None) => Selection::Relative(self.auto_fraction.get()),
        }
    }
}

impl StageParams for CutParams {
    fn effective(&self) -> Self {
        let auto = matches!(self.regions, None | Some(Regions::Auto)) && self.threshold.is_none();
        Self {
            regions: match self.threshold {
                Some(_) => None,
                None => Some(self.regions.unwrap_or_default()),
            },
            auto_fraction: if auto {
                self.auto_fraction
            } else {
                AutoFraction::default()
            },
            threshold: self.threshold,
            auto: false,
        }
    }

    fn check(&self) -> Result<(), String> {
        if self.regions.is_some() && self.threshold.is_some() {
            return Err("give `regions` or `threshold`, not both".into());
        }
        Ok(())
    }
}

/// Descriptor stage: no options yet (its bins are part of the index format; see
/// `morphoseg-descriptors`).
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DescribeParams {}

impl StageParams for DescribeParams {}

/// Every parameter of the segmentation, one struct per stage, with flat keys.
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct SegmentParams {
    #[command(flatten)]
    pub load: LoadParams,
    #[command(flatten)]
    pub repair: RepairParams,
    #[command(flatten)]
    pub curvature: CurvatureParams,
    #[command(flatten)]
    pub graph: GraphParams,
    #[command(flatten)]
    pub thickness: ThicknessParams,
    #[command(flatten)]
    pub hierarchy: HierarchyParams,
    #[command(flatten)]
    pub cut: CutParams,
    #[command(flatten)]
    pub describe: DescribeParams,
}

/// A `[segment]` value that failed its rule, with where it is.
#[derive(Debug)]
pub struct TableError {
    /// The offending key, when one is to blame.
    pub key: Option<String>,
    /// Byte range of the offending value (or key, or table) in the file.
    pub span: Option<std::ops::Range<usize>>,
    /// What is wrong.
    pub message: String,
}

impl TableError {
    /// `rings = 0: must be …` with the value as written in `text`.
    pub fn describe(&self, text: &str) -> String {
        match (&self.key, &self.span) {
            (Some(key), Some(span)) => {
                let value = text.get(span.clone()).unwrap_or("").trim();
                format!("{key} = {value}: {}", self.message)
            }
            (Some(key), None) => format!("{key}: {}", self.message),
            (None, _) => self.message.clone(),
        }
    }
}

impl SegmentParams {
    /// The effective parameters of every stage as one flat JSON object (the report's
    /// `parameters`; it reads back as a `[segment]` table).
    pub fn to_json(&self) -> serde_json::Value {
        let mut all = serde_json::Map::new();
        let mut merge = |value: serde_json::Value| {
            if let serde_json::Value::Object(map) = value {
                all.extend(map);
            }
        };
        merge(serde_json::to_value(self.load.effective()).unwrap_or_default());
        merge(serde_json::to_value(self.repair.effective()).unwrap_or_default());
        merge(serde_json::to_value(self.curvature.effective()).unwrap_or_default());
        merge(serde_json::to_value(self.graph.effective()).unwrap_or_default());
        if self.needs_thickness() {
            merge(serde_json::to_value(self.thickness.effective()).unwrap_or_default());
        }
        merge(serde_json::to_value(self.hierarchy.effective()).unwrap_or_default());
        merge(serde_json::to_value(self.cut.effective()).unwrap_or_default());
        merge(serde_json::to_value(self.describe.effective()).unwrap_or_default());
        serde_json::Value::Object(all)
    }

    /// Whether a term reads the thickness stage (else it is never computed).
    pub fn needs_thickness(&self) -> bool {
        self.hierarchy.merge_thickness.get() != 0.0
    }

    /// Every stage's cross-option rules.
    pub fn check(&self) -> Result<(), String> {
        self.load.check()?;
        self.repair.check()?;
        self.curvature.check()?;
        self.graph.check()?;
        self.thickness.check()?;
        self.hierarchy.check()?;
        self.cut.check()?;
        self.describe.check()
    }

    /// Reads a flat `[segment]` table: each key goes to the stage whose struct declares it,
    /// an unknown key is an error, and a value that breaks its rule is an error at its span.
    pub fn from_table(
        table: toml::de::DeTable<'_>,
        table_span: std::ops::Range<usize>,
    ) -> Result<Self, TableError> {
        let mut remaining = table;
        let params = Self {
            load: take_stage(&mut remaining, &table_span)?,
            repair: take_stage(&mut remaining, &table_span)?,
            curvature: take_stage(&mut remaining, &table_span)?,
            graph: take_stage(&mut remaining, &table_span)?,
            thickness: take_stage(&mut remaining, &table_span)?,
            hierarchy: take_stage(&mut remaining, &table_span)?,
            cut: take_stage(&mut remaining, &table_span)?,
            describe: take_stage(&mut remaining, &table_span)?,
        };
        if let Some((key, _)) = remaining.into_iter().next() {
            return Err(TableError {
                key: None,
                span: Some(key.span()),
                message: format!(
                    "unknown key `{}` (keys: {})",
                    key.get_ref(),
                    Self::keys().join(", ")
                ),
            });
        }
        params.check().map_err(|message| TableError {
            key: None,
            span: Some(table_span),
            message,
        })?;
        Ok(params)
    }

    /// Every key, in stage order.
    pub fn keys() -> Vec<&'static str> {
        [
            field_names::<LoadParams>(),
            field_names::<RepairParams>(),
            field_names::<CurvatureParams>(),
            field_names::<GraphParams>(),
            field_names::<ThicknessParams>(),
            field_names::<HierarchyParams>(),
            field_names::<CutParams>(),
            field_names::<DescribeParams>(),
        ]
        .concat()
    }

    /// The effective parameters as the body of a `[segment]` table (one `key = value` a line),
    /// which [`SegmentParams::from_toml`] reads back to the same parameters.
    pub fn to_toml(&self) -> String {
        use std::fmt::Write;
        let mut text = String::new();
        if let serde_json::Value::Object(map) = self.to_json() {
            for (key, value) in map {
                let _infallible = writeln!(text, "{key} = {value}");
            }
        }
        text
    }

    /// Reads the body of a `[segment]` table.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let table = toml::de::DeTable::parse(text).map_err(|e| e.to_string())?;
        let span = table.span();
        Self::from_table(table.into_inner(), span).map_err(|e| e.describe(text))
    }
}

/// Moves the keys `P` declares out of `table` and deserializes them; a value that breaks its
/// rule is reported with its key (each key is tried alone first, so the error names it).
fn take_stage<P: StageParams>(
    table: &mut toml::de::DeTable<'_>,
    table_span: &std::ops::Range<usize>,
) -> Result<P, TableError> {
    let as_table = |entries: toml::de::DeTable<'_>| -> Result<P, toml::de::Error> {
        let value = toml::Spanned::new(table_span.clone(), toml::de::DeValue::Table(entries));
        P::deserialize(toml::de::ValueDeserializer::from(value))
    };
    let mut own = toml::de::DeTable::new();
    for &name in field_names::<P>() {
        if let Some((key, value)) = table.remove_entry(name) {
            let mut alone = toml::de::DeTable::new();
            alone.insert(key.clone(), value.clone());
            if let Err(e) = as_table(alone) {
                return Err(TableError {
                    key: Some(name.to_owned()),
                    span: Some(value.span()),
                    message: e.message().trim().to_owned(),
                });
            }
            own.insert(key, value);
        }
    }
    as_table(own).map_err(|e| TableError {
        key: None,
        span: e.span(),
        message: e.message().trim().to_owned(),
    })
}

/// The field names a serde-derived struct declares (serde hands them to `deserialize_struct`).
pub fn field_names<T: DeserializeOwned>() -> &'static [&'static str] {
    use serde::de::{Error, Visitor};
    struct Grab(&'static [&'static str]);
    impl<'de> serde::Deserializer<'de> for &mut Grab {
        type Error = serde::de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(Self::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            self.0 = fields;
            Err(Self::Error::custom("fields taken"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    let mut grab = Grab(&[]);
    let _fields_taken = T::deserialize(&mut grab);
    grab.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Result<SegmentParams, String> {
        let doc = toml::de::DeTable::parse(text).map_err(|e| e.to_string())?;
        let span = doc.span();
        SegmentParams::from_table(doc.into_inner(), span).map_err(|e| e.describe(text))
    }

    #[test]
    fn keys_are_unique_across_stages() {
        let mut keys = SegmentParams::keys();
        let n = keys.len();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), n, "{keys:?}");
        assert!(keys.contains(&"rings") && keys.contains(&"auto_fraction"));
        assert!(
            !keys.contains(&"auto"),
            "the --auto flag is not a pipeline key"
        );
    }

    #[test]
    fn one_rule_for_the_command_line_and_the_file() {
        assert_eq!("6".parse::<Rings>().unwrap().get(), 6);
        for bad in ["0", "65", "-1", "x", "1000000000000"] {
            let from_cli = bad.parse::<Rings>().unwrap_err();
            assert!(from_cli.contains(Rings::RULE), "{from_cli}");
        }
        for bad in ["rings = 0", "rings = 1000", "rings = 1000000000000"] {
            let from_file = table(bad).unwrap_err();
            assert_eq!(from_file, format!("{bad}: must be {}", Rings::RULE));
        }
        for bad in ["dihedral = nan", "dihedral = inf", "dihedral = -1"] {
            assert!(
                table(bad).unwrap_err().contains(DihedralWeight::RULE),
                "{bad}"
            );
            let flag = bad.split(" = ").nth(1).unwrap();
            assert!(flag.parse::<DihedralWeight>().is_err(), "{bad}");
        }
        for bad in [
            "auto_fraction = 2",
            "auto_fraction = 0",
            "auto_fraction = nan",
        ] {
            assert!(
                table(bad).unwrap_err().contains(AutoFraction::RULE),
                "{bad}"
            );
        }
        assert!(table("smooth = 1000000000").is_err());
        assert!(
            table("regions = 0")
                .unwrap_err()
                .contains("positive integer")
        );
        assert!(table("regions = \"some\"").is_err());
        assert!(table("regions = 3\nthreshold = 1.0").is_err());
        assert!(table("map = \"x\"").unwrap_err().contains("negk2c"));
        assert!(
            table("colour = 1")
                .unwrap_err()
                .contains("unknown key `colour`")
        );
    }

    #[test]
    fn a_table_reads_back_what_the_report_writes() {
        let params = table(
            "method = \"quadric\"\nrings = 5\nmap = \"hinv\"\nsmooth = 1\ndihedral = 0\n\
             attribute = \"area\"\nregions = 7\n",
        )
        .unwrap();
        assert_eq!(params.curvature.rings.get(), 5);
        assert_eq!(params.cut.regions, Some(Regions::Exact(7)));
        let json = params.to_json();
        let text = toml::to_string(&json).unwrap();
        assert_eq!(table(&text).unwrap(), params);
        assert_eq!(
            describe_value(&params.to_json()),
            "repair=auto resolution=256 directions=3 closing=0 taubin=10 weld=0.0 fill_holes=0.0 \
             method=quadric rings=5 map=hinv smooth=1 dihedral=0.0 sdf_rays=16 sdf_cone=120.0 \
             sdf_samples=2000 sdf_proxy=50000 attribute=area merge_thickness=2.0 regions=7 \
             auto_fraction=0.05"
        );
        assert_eq!(table("").unwrap(), SegmentParams::default());
    }

    #[test]
    fn options_that_do_not_apply_stay_out_of_the_key() {
        let rusink = CurvatureParams {
            rings: "3".parse().unwrap(),
            ..CurvatureParams::default()
        };
        assert_eq!(rusink.key_text(), CurvatureParams::default().key_text());
        let quadric = |rings: &str| CurvatureParams {
            method: Method::Quadric,
            rings: rings.parse().unwrap(),
        };
        assert_ne!(quadric("3").key_text(), quadric("4").key_text());
        let exact = CutParams {
            auto_fraction: "0.5".parse().unwrap(),
            ..CutParams::exact(4)
        };
        assert_eq!(exact.key_text(), CutParams::exact(4).key_text());
        let auto = |f: &str| CutParams {
            auto_fraction: f.parse().unwrap(),
            ..CutParams::default()
        };
        assert_ne!(auto("0.5").key_text(), auto("0.25").key_text());
        assert_eq!(
            CutParams {
                regions: Some(Regions::Auto),
                ..CutParams::default()
            }
            .key_text(),
            CutParams::default().key_text()
        );
    }
}
