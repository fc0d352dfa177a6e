//! The parameters of the two stages this crate serves, declared once for every front end: the
//! component tree's ranking ([`HierarchyParams`]) and the selection of minima the cut keeps
//! ([`CutParams`]).

use std::fmt;
use std::str::FromStr;

use morphoseg_mesh::checked_number;
use morphoseg_mesh::params::StageParams;
use serde::{Deserialize, Serialize};

use crate::{Attribute, Selection};

checked_number! {
    /// Weight of the thickness contrast between merging basins (0: off, the default: its
    /// five-fold cross-validated gain on the 95 benchmark models is under two standard errors).
    MergeThickness(f64, wide f64) = 0.0;
    |v| v.is_finite() && (0.0..=100.0).contains(&v), "a number from 0 to 100"
}

impl MergeThickness {
    /// The contrast off.
    pub const OFF: Self = Self(0.0);
}

/// Parameters of the component-tree stage ([`crate::hierarchy`]): what ranks the minima.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct HierarchyParams {
    /// What ranks the minima.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t))]
    pub attribute: Attribute,
    /// Thickness contrast: where two basins merge, the one that goes extinct counts
    /// 1 + C·|Δ mean ln thickness| times more, so a thin part joining a thick one (a leg, a
    /// handle, a fin) outranks a split of one part (0 turns it off, and the thickness stage
    /// with it).
    #[cfg_attr(feature = "clap", arg(long, value_name = "C", default_value_t))]
    pub merge_thickness: MergeThickness,
}

impl HierarchyParams {
    /// The key of the option that switches the thickness contrast, and with it the thickness
    /// stage, on.
    pub const CONTRAST_KEY: &'static str = "merge_thickness";

    /// The weight of the thickness contrast, `None` when it is off (weight 0): the one place
    /// that says what 0 means.
    #[must_use]
    pub fn contrast_weight(&self) -> Option<f64> {
        (self.merge_thickness != MergeThickness::OFF).then_some(self.merge_thickness.get())
    }
}

impl StageParams for HierarchyParams {}

/// How many regions to cut: `auto`, `all` or a count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Regions {
    /// Chosen from the tree (`auto_fraction`).
    #[default]
    Auto,
    /// One region per minimum.
    All,
    /// Exactly this many (all minima when there are fewer; at least one per component).
    Exact(u32),
}

impl Regions {
    /// What every value must be, in words.
    pub const RULE: &'static str = "`auto`, `all` or a positive integer below 2^32";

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

/// Parameters of the cut: which minima to keep (the watershed then gives one region each).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct CutParams {
    /// Regions: a count N (exactly N; all minima when there are fewer, at least one per
    /// connected component), `auto` (chosen from the tree: the default for meshes) or `all`
    /// (one per minimum: the default of graph-watershed).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N|auto|all", conflicts_with = "threshold")
    )]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regions: Option<Regions>,
    /// Keep the minima whose extinction value (of the attribute) is at least T.
    #[cfg_attr(feature = "clap", arg(long, value_name = "T"))]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threshold: Option<Threshold>,
    /// With `auto`: keep the minima whose extinction is at least this fraction of the largest
    /// finite one (above 0, at most 1).
    #[cfg_attr(feature = "clap", arg(long, value_name = "F", default_value_t))]
    pub auto_fraction: AutoFraction,
    /// The same as `--regions auto` (the default).
    #[cfg_attr(feature = "clap", arg(long, conflicts_with_all = ["regions", "threshold"]))]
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

    /// Whether a selection was asked for (else a plain graph keeps every minimum).
    #[must_use]
    pub fn selects(&self) -> bool {
        self.regions.is_some() || self.threshold.is_some() || self.auto
    }

    /// The selection of minima these parameters ask for (`auto` when none is given).
    #[must_use]
    pub fn selection(&self) -> Selection {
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

/// Why `regions = n` did not give n regions: fewer minima than asked, or more connected
/// components than asked (each keeps a region). `None` when it did.
#[must_use]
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
