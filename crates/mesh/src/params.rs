//! What every stage's parameter struct shares: the [`StageParams`] trait the pipeline composes
//! them by, and [`checked_number!`](crate::checked_number), one number type per validity rule.
//!
//! A stage crate declares its parameters once: one struct deriving serde (and `clap::Args`
//! behind its `clap` feature), field names that are the keys everywhere (`--rings`,
//! `rings = 6` in a pipeline file, the report's `parameters`, Python keyword arguments), doc
//! comments that are the help text, and a checked type per number whose one rule serves the
//! command line (`FromStr`) and every deserializer alike. The pipeline derives everything else
//! (keys, labels, tables) from that struct.

/// serde, for the expansion of [`checked_number!`](crate::checked_number) in other crates.
#[doc(hidden)]
pub use serde as __serde;

/// What every stage's parameter struct offers the pipeline.
pub trait StageParams:
    Clone
    + Default
    + PartialEq
    + std::fmt::Debug
    + serde::Serialize
    + serde::de::DeserializeOwned
    + Send
    + Sync
    + 'static
{
    /// The same parameters with every option that does not change this stage's result reset
    /// to its default (e.g. `rings` without the quadric fit), so that it stays out of cache keys
    /// and labels.
    #[must_use]
    fn effective(&self) -> Self {
        self.clone()
    }

    /// Rules that involve two options (one option's range is checked by its type).
    fn check(&self) -> Result<(), String> {
        Ok(())
    }

    /// The keys of options set away from their default that have no effect with the others
    /// (what [`StageParams::effective`] resets), so that a front end can say so.
    fn ignored(&self) -> Vec<&'static str> {
        Vec::new()
    }

    /// A short label for reports (`quadric rings=5`), when the generic `key=value` list of the
    /// effective parameters would say it less well.
    fn label(&self) -> Option<String> {
        None
    }
}

/// A number type with one validity rule, shared by the command line (`FromStr`), every
/// deserializer (`try_from` the wide type) and `Display`:
///
/// ```ignore
/// checked_number! {
///     /// Neighbourhood of the quadric fit in edge rings.
///     Rings(u32, wide i64) = 6;
///     |v| (1..=64).contains(&v), "an integer from 1 to 64"
/// }
/// ```
///
/// The value is read in the wide type, checked with the closure, then narrowed, so
/// `1000000000000` is refused by the rule rather than wrapped.
#[macro_export]
macro_rules! checked_number {
    ($(#[$doc:meta])* $name:ident($repr:ty, wide $wide:ty) = $default:expr; $valid:expr, $rule:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
        pub struct $name($repr);

        impl $crate::params::__serde::Serialize for $name {
            fn serialize<S: $crate::params::__serde::Serializer>(
                &self,
                serializer: S,
            ) -> ::std::result::Result<S::Ok, S::Error> {
                $crate::params::__serde::Serialize::serialize(&self.0, serializer)
            }
        }

        impl<'de> $crate::params::__serde::Deserialize<'de> for $name {
            fn deserialize<D: $crate::params::__serde::Deserializer<'de>>(
                deserializer: D,
            ) -> ::std::result::Result<Self, D::Error> {
                let value = <$wide as $crate::params::__serde::Deserialize>::deserialize(deserializer)?;
                Self::try_from(value).map_err(<D::Error as $crate::params::__serde::de::Error>::custom)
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

        impl ::std::default::Default for $name {
            fn default() -> Self {
                Self($default)
            }
        }

        impl ::std::convert::TryFrom<$wide> for $name {
            type Error = String;

            #[allow(clippy::redundant_closure_call, clippy::cast_lossless)]
            fn try_from(value: $wide) -> ::std::result::Result<Self, String> {
                let valid: fn($wide) -> bool = $valid;
                if valid(value) {
                    Ok(Self(value as $repr))
                } else {
                    Err(format!("must be {}", $rule))
                }
            }
        }

        impl ::std::convert::From<$name> for $wide {
            #[allow(clippy::cast_lossless)]
            fn from(value: $name) -> $wide {
                value.0 as $wide
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = String;

            fn from_str(text: &str) -> ::std::result::Result<Self, String> {
                let value: $wide = text
                    .trim()
                    .parse()
                    .map_err(|_| format!("must be {}", $rule))?;
                Self::try_from(value)
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

checked_number! {
    /// A length as a fraction of the bounding-box diagonal of the mesh the stage computes on:
    /// relative, so the result does not depend on the mesh's scale.
    DiagonalFraction(f64, wide f64) = 0.0;
    |v| v.is_finite() && (0.0..=1.0).contains(&v), "a fraction of the bounding-box diagonal from 0 to 1"
}

/// A crate's identity in cache keys, as a `&'static str`: its name, version and the digest of
/// its sources that its `build.rs` set with `morphoseg_build_id::emit_source_digest()`. Fixed at
/// build time, so a changed stage is recomputed without anyone bumping a number. Expands in the
/// calling crate (its `env!`s are the caller's).
#[macro_export]
macro_rules! implementation {
    () => {
        concat!(
            env!("CARGO_PKG_NAME"),
            " ",
            env!("CARGO_PKG_VERSION"),
            "+",
            env!("MORPHOSEG_SOURCE_DIGEST")
        )
    };
}
