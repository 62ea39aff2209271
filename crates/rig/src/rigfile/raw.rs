//! The TOML shape of a rig file, as serde reads it: every value with its span, unknown keys
//! refused, fixed-length arrays exactly that long ([`Exact`]). Nothing here is checked yet;
//! `joints`, `dh_rows` and `parse` turn it into the checked [`RigFile`](super::RigFile).

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRigFile {
    #[serde(default)]
    pub(super) joints: BTreeMap<Spanned<String>, Spanned<RawJoint>>,
    #[serde(default)]
    pub(super) chains: BTreeMap<Spanned<String>, Spanned<RawChain>>,
    #[serde(default)]
    pub(super) dh: Vec<Spanned<RawDhRow>>,
}

/// A TOML array of exactly `N` values. (serde's `[T; N]` reads the first `N` and, through
/// the TOML deserializer, ignores the rest: `axis = [1, 0, 0, 5]` would pass as `[1, 0, 0]`.)
pub(super) struct Exact<T, const N: usize>(pub(super) [T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Elements<T, const N: usize>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> serde::de::Visitor<'de> for Elements<T, N> {
            type Value = Exact<T, N>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "an array of {N} elements")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Self::Value, A::Error> {
                use serde::de::Error;
                let mut out = Vec::with_capacity(N);
                while out.len() < N {
                    match seq.next_element()? {
                        Some(x) => out.push(x),
                        None => return Err(A::Error::invalid_length(out.len(), &self)),
                    }
                }
                let mut len = N;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len > N {
                    return Err(A::Error::invalid_length(len, &self));
                }
                out.try_into()
                    .map(Exact)
                    .map_err(|_| A::Error::invalid_length(N, &self))
            }
        }
        deserializer.deserialize_seq(Elements(std::marker::PhantomData))
    }
}

impl<const N: usize> Exact<f32, N> {
    pub(super) fn get(&self) -> [f32; N] {
        self.0
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawJoint {
    pub(super) kind: Spanned<String>,
    pub(super) axis: Option<Spanned<Exact<f32, 3>>>,
    pub(super) axes: Option<Spanned<Exact<Exact<f32, 3>, 2>>>,
    pub(super) limits_deg: Option<Spanned<toml::Value>>,
    pub(super) swing_deg: Option<Spanned<f32>>,
    pub(super) twist_deg: Option<Spanned<Exact<f32, 2>>>,
    pub(super) range: Option<Spanned<Exact<f32, 2>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawChain {
    pub(super) root: Spanned<String>,
    pub(super) effector: Spanned<String>,
    pub(super) solver: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDhRow {
    pub(super) name: Option<Spanned<String>>,
    pub(super) joint: Spanned<String>,
    pub(super) theta_deg: Option<Spanned<f32>>,
    pub(super) d: Option<Spanned<f32>>,
    pub(super) a: Option<Spanned<f32>>,
    pub(super) alpha_deg: Option<Spanned<f32>>,
    pub(super) limits_deg: Option<Spanned<Exact<f32, 2>>>,
    pub(super) range: Option<Spanned<Exact<f32, 2>>>,
}
