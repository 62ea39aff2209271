//! A suite case's options: [`ModelSpec`], [`PoseSpec`] (with its [`RetargetSpec`]) and
//! [`RenderSpec`] read from one TOML
//! table, each key routed to the spec that declares it (a flatten that keeps every key's span
//! and refuses unknown keys, which serde's own `flatten` does not).

use super::{ModelSpec, PoseSpec, RenderSpec, RetargetSpec};
use puppetry_regress::OptionsError;
use serde::Deserialize;
use serde::de::{self, Visitor};
use std::path::PathBuf;
use toml::de::DeTable;

/// Everything a suite case sets besides its name, model, times and thresholds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseSpec {
    /// Scene and rig.
    pub model: ModelSpec,
    /// Clip, IK, script.
    pub pose: PoseSpec,
    /// The picture.
    pub render: RenderSpec,
}

/// The field names a `Deserialize` struct declares, read from what its derive passes to
/// `deserialize_struct`.
#[must_use]
pub fn field_names<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Probe(std::cell::Cell<&'static [&'static str]>);
    #[derive(Debug)]
    struct Stop;
    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("probe")
        }
    }
    impl std::error::Error for Stop {}
    impl de::Error for Stop {
        fn custom<M: std::fmt::Display>(_: M) -> Self {
            Stop
        }
    }
    impl<'de> de::Deserializer<'de> for &Probe {
        type Error = Stop;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            self.0.set(fields);
            Err(Stop)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let probe = Probe(std::cell::Cell::new(&[]));
    let _ = T::deserialize(&probe);
    probe.0.get()
}

impl CaseSpec {
    /// Every key a case may set, for messages.
    #[must_use]
    pub fn keys() -> Vec<&'static str> {
        let mut k: Vec<&'static str> = field_names::<ModelSpec>().to_vec();
        k.extend(field_names::<PoseSpec>());
        k.extend(field_names::<RetargetSpec>());
        k.extend(field_names::<RenderSpec>());
        k
    }
}

fn read<'a, T: Deserialize<'a>>(
    span: std::ops::Range<usize>,
    table: DeTable<'a>,
) -> Result<T, toml::de::Error> {
    T::deserialize(toml::de::Deserializer::from(toml::Spanned::new(
        span, table,
    )))
}

impl puppetry_regress::CaseOptions for CaseSpec {
    fn from_table(table: puppetry_regress::CaseTable<'_>) -> Result<Self, OptionsError> {
        let span = table.span();
        let (model_keys, pose_keys, retarget_keys, render_keys) = (
            field_names::<ModelSpec>(),
            field_names::<PoseSpec>(),
            field_names::<RetargetSpec>(),
            field_names::<RenderSpec>(),
        );
        let (mut m, mut p, mut t, mut r) = (
            DeTable::new(),
            DeTable::new(),
            DeTable::new(),
            DeTable::new(),
        );
        let mut unknown = None;
        for (k, v) in table.into_inner() {
            let name: &str = k.get_ref().as_ref();
            if model_keys.contains(&name) {
                m.insert(k, v);
            } else if pose_keys.contains(&name) {
                p.insert(k, v);
            } else if retarget_keys.contains(&name) {
                t.insert(k, v);
            } else if render_keys.contains(&name) {
                r.insert(k, v);
            } else if unknown.is_none() {
                unknown = Some(k);
            }
        }
        if let Some(k) = unknown {
            return Err(OptionsError {
                message: format!(
                    "unknown field `{}`, expected one of {}",
                    k.get_ref(),
                    Self::keys()
                        .iter()
                        .map(|k| format!("`{k}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                span: Some(k.span()),
            });
        }
        let mut pose: PoseSpec = read(span.clone(), p)?;
        pose.retarget = read(span.clone(), t)?;
        Ok(Self {
            model: read(span.clone(), m)?,
            pose,
            render: read(span, r)?,
        })
    }

    fn files_mut(&mut self) -> Vec<(&'static str, &mut PathBuf)> {
        let mut out = Vec::new();
        if let Some(r) = self.model.rig.as_mut() {
            out.push(("rig", r));
        }
        if let Some(s) = self.pose.script.as_mut() {
            out.push(("script", s));
        }
        if let super::EnvironmentArg::File(p) = &mut self.render.environment {
            out.push(("environment", p));
        }
        let r = &mut self.pose.retarget;
        if let Some(s) = r.retarget_from.as_mut() {
            out.push(("retarget_from", s));
        }
        if let Some(s) = r.map.as_mut() {
            out.push(("map", s));
        }
        if let Some(s) = r.source_map.as_mut() {
            out.push(("source_map", s));
        }
        out
    }

    fn validate(&self) -> Result<(), String> {
        self.pose.validate()?;
        self.render.validate()
    }
}
