//! The repair stage's parameters, declared once for every front end: which repair, and the
//! options of each. Lengths are fractions of the bounding-box diagonal, resolved on the mesh
//! the repair computes on (its exact power-of-two unit scale), so results do not depend on the
//! mesh's scale.

use std::fmt;

use morphoseg_mesh::checked_number;
use morphoseg_mesh::params::{DiagonalFraction, StageParams};
use serde::{Deserialize, Serialize};

/// Which repair (`repair`; `--method` of `morphoseg repair`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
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

impl RepairMode {
    /// The mode's name (`auto`, `local`, `voxel`, `none`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Local => "local",
            Self::Voxel => "voxel",
            Self::None => "none",
        }
    }
}

impl fmt::Display for RepairMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

checked_number! {
    /// Cells on the longest side of the voxel grid. At most 512: time and memory grow with the
    /// cube and the square of it (every cell is classified, the extracted surface has about
    /// area / cell² faces), and 512 finishes in about a minute and 0.6 GB on a 100k-face scan
    /// where 1024 ran past 5 minutes and 1.7 GB; so any value a run file or an index
    /// catalogue can carry finishes.
    Resolution(u32, wide i64) = 256;
    |v| (1..=512).contains(&v), "an integer from 1 to 512"
}

checked_number! {
    /// Ray directions of the parity vote: the 3 axes, or 13 with the diagonals.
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

/// Parameters of the repair stage ([`crate::repair`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct RepairParams {
    /// How to repair the mesh before the stages: auto, local, voxel or none.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t))]
    pub repair: RepairMode,
    /// Voxel repair: cells on the longest side of the bounding box (1–512).
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t))]
    pub resolution: Resolution,
    /// Voxel repair: ray directions of the parity vote, 3 (axes) or 13 (with diagonals).
    #[cfg_attr(feature = "clap", arg(long, value_name = "3|13", default_value_t))]
    pub directions: RayDirections,
    /// Voxel repair: radius in cells of a morphological closing, sealing gaps up to about
    /// twice as wide (0–16; 0: none).
    #[cfg_attr(feature = "clap", arg(long, value_name = "K", default_value_t))]
    pub closing: ClosingRadius,
    /// Voxel repair: Taubin λ|μ smoothing steps (λ 0.5, μ −0.53; 0–1000).
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t))]
    pub taubin: TaubinSteps,
    /// Voxel repair: faces to decimate to (default: the input's, at least 5000).
    #[cfg_attr(feature = "clap", arg(long, value_name = "N"))]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_faces: Option<TargetFaces>,
    /// Local repair: also weld vertices closer than this fraction of the diagonal (0: only
    /// identical positions).
    #[cfg_attr(feature = "clap", arg(long, value_name = "F", default_value_t))]
    pub weld: DiagonalFraction,
    /// Local repair: fill holes at most this fraction of the diagonal wide (the diagonal of the
    /// hole's bounding box; 0: none, 1: every hole).
    #[cfg_attr(feature = "clap", arg(long, value_name = "F", default_value_t))]
    pub fill_holes: DiagonalFraction,
}

impl RepairParams {
    /// The repair `mode` with every option at its default.
    #[must_use]
    pub fn mode(mode: RepairMode) -> Self {
        Self {
            repair: mode,
            ..Self::default()
        }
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
            RepairMode::None => Self::mode(RepairMode::None),
            RepairMode::Local => local_only,
            RepairMode::Voxel => Self {
                weld: defaults.weld,
                fill_holes: defaults.fill_holes,
                ..self.clone()
            },
            RepairMode::Auto => self.clone(),
        }
    }

    fn ignored(&self) -> Vec<&'static str> {
        let e = self.effective();
        [
            ("resolution", self.resolution != e.resolution),
            ("directions", self.directions != e.directions),
            ("closing", self.closing != e.closing),
            ("taubin", self.taubin != e.taubin),
            ("target_faces", self.target_faces != e.target_faces),
            ("weld", self.weld != e.weld),
            ("fill_holes", self.fill_holes != e.fill_holes),
        ]
        .into_iter()
        .filter(|&(_, reset)| reset)
        .map(|(key, _)| key)
        .collect()
    }

    fn label(&self) -> Option<String> {
        let e = self.effective();
        Some(match e.repair {
            RepairMode::None => "none".into(),
            RepairMode::Local => format!("local weld={} fill_holes={}", e.weld, e.fill_holes),
            mode => format!(
                "{mode} resolution={} directions={} closing={} taubin={}",
                e.resolution, e.directions, e.closing, e.taubin
            ),
        })
    }
}
