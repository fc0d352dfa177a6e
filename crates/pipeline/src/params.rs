//! [`PipelineParams`] as every front end sees it, derived from the stages' own declarations:
//! the flat keys (`rings`, `merge_thickness`), the `[segment]` table of a pipeline file with
//! errors at their line, a flat JSON object (the report's `parameters`, Python keyword
//! arguments), labels (`map negk2c smooth=2 …`) and the text each stage's cache key hashes.

use serde::de::DeserializeOwned;

use crate::error::{Error, Result};
use crate::table::{PipelineParams, StageId};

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
    #[must_use]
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

impl PipelineParams {
    /// Every key, in stage order.
    #[must_use]
    pub fn keys() -> Vec<&'static str> {
        StageId::ALL
            .iter()
            .flat_map(|id| id.param_keys().iter().copied())
            .collect()
    }

    /// The stage that declares `key`.
    #[must_use]
    pub fn stage_of_key(key: &str) -> Option<StageId> {
        StageId::ALL
            .iter()
            .copied()
            .find(|id| id.param_keys().contains(&key))
    }

    /// Every stage's rules that involve two of its options.
    pub fn check(&self) -> Result<()> {
        for &id in StageId::ALL {
            self.check_stage(id).map_err(Error::parameters)?;
        }
        Ok(())
    }

    /// One line for each option that is set but has no effect with the others (`fill_holes`
    /// with the voxel repair, `rings` with Rusinkiewicz's curvature), for a front end to warn.
    #[must_use]
    pub fn ignored(&self) -> Vec<String> {
        StageId::ALL
            .iter()
            .flat_map(|&id| {
                let label = self.stage_label(id).unwrap_or_else(|| id.name().to_owned());
                self.ignored_of_stage(id).into_iter().map(move |key| {
                    let flag = key.replace('_', "-");
                    format!(
                        "--{flag} (`{key}`) has no effect with this {} ({label})",
                        id.name()
                    )
                })
            })
            .collect()
    }

    /// The effective parameters of `stages` as one flat JSON object (options that do not
    /// apply reset, an optional stage that is off left out but for its switch where off is not
    /// its default: `part_merge = 0`). It reads back with [`PipelineParams::from_json`] and as
    /// a `[segment]` table.
    #[must_use]
    pub fn to_json_of(&self, stages: &[StageId]) -> serde_json::Value {
        let mut all = serde_json::Map::new();
        for &id in stages {
            if !id.is_on(self) {
                if let Some((key, value)) = self.off_switch(id) {
                    all.insert(key, value);
                }
                continue;
            }
            if let serde_json::Value::Object(map) = self.effective_json(id) {
                all.extend(map);
            }
        }
        serde_json::Value::Object(all)
    }

    /// The switch of an off optional stage and its off value, when the default has it on (left
    /// out, it would read back as on).
    fn off_switch(&self, id: StageId) -> Option<(String, serde_json::Value)> {
        let row = crate::table::OPTIONAL_ROWS
            .iter()
            .find(|row| row.id == id)?;
        let (ours, default) = (self.effective_json(id), Self::default().effective_json(id));
        let value = ours.get(row.switch)?;
        (Some(value) != default.get(row.switch)).then(|| (row.switch.to_owned(), value.clone()))
    }

    /// [`PipelineParams::to_json_of`] every stage.
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        self.to_json_of(StageId::ALL)
    }

    /// The text stage `id`'s cache key hashes: its effective parameters as compact JSON.
    #[must_use]
    pub fn key_text(&self, id: StageId) -> String {
        serde_json::to_string(&self.effective_json(id)).unwrap_or_default()
    }

    /// Stage `id`'s parameters in words: its own label, or `key=value` pairs.
    #[must_use]
    pub fn label(&self, id: StageId) -> String {
        self.stage_label(id)
            .unwrap_or_else(|| describe_value(&self.effective_json(id)))
    }

    /// Reads a flat JSON object of keys (Python keyword arguments, a report's `parameters`):
    /// each key goes to the stage whose struct declares it; an unknown key or a value that
    /// breaks its rule is an error naming the key.
    pub fn from_json(object: &serde_json::Map<String, serde_json::Value>) -> Result<Self> {
        if let Some(key) = object.keys().find(|k| Self::stage_of_key(k).is_none()) {
            return Err(Error::parameters(format!(
                "unknown key `{key}` (keys: {})",
                Self::keys().join(", ")
            )));
        }
        let mut params = Self::default();
        for &id in StageId::ALL {
            let mut own = serde_json::Map::new();
            for &key in id.param_keys() {
                if let Some(value) = object.get(key) {
                    // Each key alone first, so that the error names it.
                    let alone = serde_json::Map::from_iter([(key.to_owned(), value.clone())]);
                    let mut probe = Self::default();
                    probe
                        .set_stage_json(id, serde_json::Value::Object(alone))
                        .map_err(|e| Error::parameters(format!("{key} = {value}: {e}")))?;
                    own.insert(key.to_owned(), value.clone());
                }
            }
            params
                .set_stage_json(id, serde_json::Value::Object(own))
                .map_err(|e| Error::parameters(e.to_string()))?;
        }
        params.check()?;
        Ok(params)
    }

    /// Reads a flat `[segment]` table: each key goes to the stage whose struct declares it,
    /// an unknown key is an error, and a value that breaks its rule is an error at its span.
    pub fn from_table(
        table: toml::de::DeTable<'_>,
        table_span: std::ops::Range<usize>,
    ) -> Result<Self, TableError> {
        let mut remaining = table;
        let mut params = Self::default();
        for &id in StageId::ALL {
            params.take_stage(id, &mut remaining, &table_span)?;
        }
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
        params.check().map_err(|e| TableError {
            key: None,
            span: Some(table_span),
            message: e.message,
        })?;
        Ok(params)
    }

    /// The effective parameters as the body of a `[segment]` table (one `key = value` a line),
    /// which [`PipelineParams::from_toml`] reads back to the same parameters.
    #[must_use]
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
    pub fn from_toml(text: &str) -> Result<Self> {
        let table = toml::de::DeTable::parse(text).map_err(|e| Error::parameters(e.to_string()))?;
        let span = table.span();
        Self::from_table(table.into_inner(), span).map_err(|e| Error::parameters(e.describe(text)))
    }
}

/// `a=1 b=x` for a JSON object (nested objects flattened, nulls left out).
#[must_use]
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

/// Moves the keys `P` declares out of `table` and deserializes them; a value that breaks its
/// rule is reported with its key (each key is tried alone first, so the error names it).
pub(crate) fn take_stage<P: DeserializeOwned>(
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

/// The field names a serde-derived struct declares (serde hands them to `deserialize_struct`),
/// without the fields it skips.
#[must_use]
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
    use morphoseg_comptree::{AutoFraction, CutParams, Regions};
    use morphoseg_curvature::{CurvatureParams, Method, Rings};
    use morphoseg_graph::DihedralWeight;
    use morphoseg_mesh::params::StageParams;

    use super::*;

    fn table(text: &str) -> Result<PipelineParams, String> {
        let doc = toml::de::DeTable::parse(text).map_err(|e| e.to_string())?;
        let span = doc.span();
        PipelineParams::from_table(doc.into_inner(), span).map_err(|e| e.describe(text))
    }

    #[test]
    fn a_forged_resolution_is_refused_when_the_parameters_are_read() {
        // Issue 20, case 13: an index catalogue or run file from disk cannot impose a voxel
        // grid that would not finish.
        let err = PipelineParams::from_toml("resolution = 4096\n").unwrap_err();
        assert!(err.to_string().contains("1 to 512"), "{err}");
        assert!(PipelineParams::from_toml("resolution = 512\n").is_ok());
    }

    #[test]
    fn keys_are_unique_across_stages() {
        let mut keys = PipelineParams::keys();
        let n = keys.len();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), n, "{keys:?}");
        assert!(keys.contains(&"rings") && keys.contains(&"auto_fraction"));
        assert!(
            !keys.contains(&"auto"),
            "the --auto flag is not a pipeline key"
        );
        assert!(
            !keys.contains(&"object_samples"),
            "the descriptor layout is not a key"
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
    fn json_objects_follow_the_same_rules() {
        let object = |text: &str| {
            let value: serde_json::Value = serde_json::from_str(text).unwrap();
            PipelineParams::from_json(value.as_object().unwrap())
        };
        let params = object(r#"{"rings": 5, "method": "quadric", "regions": 7}"#).unwrap();
        assert_eq!(params.curvature.rings.get(), 5);
        assert_eq!(params.cut.regions, Some(Regions::Exact(7)));
        let error = object(r#"{"rings": 0}"#).unwrap_err();
        assert_eq!(error.kind, crate::ErrorKind::Parameters);
        assert!(error.message.starts_with("rings = 0: must be"), "{error}");
        let error = object(r#"{"colour": 1}"#).unwrap_err();
        assert!(error.message.contains("unknown key `colour`"), "{error}");
        assert!(object(r#"{"regions": 3, "threshold": 1.0}"#).is_err());
        // The report's `parameters` read back.
        let json = params.to_json();
        assert_eq!(
            PipelineParams::from_json(json.as_object().unwrap()).unwrap(),
            params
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
             method=quadric rings=5 map=hinv smooth=1 dihedral=0.0 sharp=0.5 attribute=area \
             merge_thickness=0.0 regions=7 auto_fraction=0.05 part_merge=2.0 part_size=0.25 \
             part_sight=1.0 part_crease=0.05 part_samples=8"
        );
        assert_eq!(table("").unwrap(), PipelineParams::default());
        // An off part merge says so (left out, it would read back as the default, on); the
        // other off rows are off by default and stay left out.
        let mut off = PipelineParams::default();
        off.parts = morphoseg_regions::PartParams::off();
        let text = off.to_toml();
        assert!(text.contains("part_merge = 0.0"), "{text}");
        assert!(
            !text.contains("part_size") && !text.contains("min_region"),
            "{text}"
        );
        let back = PipelineParams::from_toml(&text).unwrap();
        assert!(!back.parts.is_on());
        assert_eq!(back.to_toml(), text);
    }

    #[test]
    fn options_set_without_effect_are_named() {
        let repair = |mode: &str, extra: &[(&str, &str)]| {
            let mut params = PipelineParams::default();
            let mut value = serde_json::json!({ "repair": mode });
            for (k, v) in extra {
                value[*k] = serde_json::from_str(v).unwrap();
            }
            params
                .set_stage_json(StageId::Repair, value)
                .map(|()| params.ignored())
                .unwrap()
        };
        assert!(repair("auto", &[("weld", "0.01"), ("resolution", "64")]).is_empty());
        let local = repair("local", &[("weld", "0.01"), ("resolution", "64")]);
        assert_eq!(local.len(), 1, "{local:?}");
        assert!(
            local[0].starts_with("--resolution (`resolution`)"),
            "{local:?}"
        );
        let none = repair("none", &[("fill_holes", "0.1"), ("taubin", "3")]);
        assert_eq!(none.len(), 2, "{none:?}");
        assert!(repair("voxel", &[]).is_empty(), "defaults are never named");
    }

    #[test]
    fn options_that_do_not_apply_stay_out_of_the_key() {
        let rusink = CurvatureParams {
            rings: "3".parse().unwrap(),
            ..CurvatureParams::default()
        };
        assert_eq!(rusink.effective(), CurvatureParams::default().effective());
        let quadric = |rings: &str| CurvatureParams {
            method: Method::Quadric,
            rings: rings.parse().unwrap(),
        };
        assert_ne!(quadric("3").effective(), quadric("4").effective());
        let with = |curvature| PipelineParams {
            curvature,
            ..PipelineParams::default()
        };
        assert_eq!(
            with(rusink).key_text(StageId::Curvature),
            PipelineParams::default().key_text(StageId::Curvature)
        );
        let exact = CutParams {
            auto_fraction: "0.5".parse().unwrap(),
            ..CutParams::exact(4)
        };
        assert_eq!(exact.effective(), CutParams::exact(4).effective());
        let auto = |f: &str| CutParams {
            auto_fraction: f.parse().unwrap(),
            ..CutParams::default()
        };
        assert_ne!(auto("0.5").effective(), auto("0.25").effective());
        assert_eq!(
            CutParams {
                regions: Some(Regions::Auto),
                ..CutParams::default()
            }
            .effective(),
            CutParams::default().effective()
        );
    }
}
