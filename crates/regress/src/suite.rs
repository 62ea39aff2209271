//! Suite files: which model to render, at which clip times, how, and how close to the golden.
//!
//! ```toml
//! golden_dir = "golden"                       # optional; relative to this file
//!
//! [defaults]                                  # any case key except name and model
//! size = "256x256"
//! camera = "three-quarter"
//! overlay = "none"
//! threshold = { mean = 0.005, p99 = 0.05 }   # FLIP; percentile = 0.99 by default
//!
//! [[case]]
//! name = "fox-walk"
//! model = "models/Fox.glb"                    # relative to this file
//! clip = "Walk"                               # a name or an index
//! times = [0.0, 0.3]                          # one golden per time: golden/fox-walk@0.3.png
//! ik = ["LeftArm..LeftHand=0.3,1.2,0.4"]
//! ```
//!
//! Loading is `text ─▶ toml (spans kept) ─▶ raw tables ─▶ defaults ← case merge ─▶ Case`.
//! Every unknown key and every bad value is an error naming the file, line and column.
//! Values are checked while they are read, so a typo in a camera name or a size string points
//! at the value itself.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::compare::Thresholds;

/// Why a suite could not be loaded. Every variant maps to exit code 2 ([`SuiteError::exit_code`]).
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// The suite file could not be read.
    #[error("cannot read suite {path}: {source}")]
    Read {
        /// The suite file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax error, unknown key or bad value.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The suite file.
        path: PathBuf,
        /// 1-based line of the offending key or value.
        line: usize,
        /// 1-based column (in characters) of the offending key or value.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A rule across keys was broken (missing `times`, duplicate case name …).
    #[error("{path}:{line}: case {case:?}: {message}")]
    Invalid {
        /// The suite file.
        path: PathBuf,
        /// 1-based line of the case's `name`.
        line: usize,
        /// The case's name.
        case: String,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A file the suite names (model, rig or script) does not exist.
    #[error("{path}:{line}: case {case:?}: {what} {file} not found")]
    MissingFile {
        /// The suite file.
        path: PathBuf,
        /// 1-based line of the key naming the file.
        line: usize,
        /// The case's name.
        case: String,
        /// `model`, `rig` or `script`.
        what: &'static str,
        /// The resolved path that does not exist.
        file: PathBuf,
    },
}

impl SuiteError {
    /// The process exit code for this error: always 2 ("the suite or a model could not be read").
    #[must_use]
    pub fn exit_code(&self) -> i32 {
        2
    }
}

/// Image size in pixels, written `"WxH"` (each 1..=16384).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Size {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl std::str::FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!("bad size {s:?}: expected \"WxH\" with W and H in 1..=16384, e.g. \"256x256\"")
        };
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        let w: u32 = w.trim().parse().map_err(|_| bad())?;
        let h: u32 = h.trim().parse().map_err(|_| bad())?;
        if !(1..=16_384).contains(&w) || !(1..=16_384).contains(&h) {
            return Err(bad());
        }
        Ok(Self {
            width: w,
            height: h,
        })
    }
}

impl fmt::Display for Size {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

impl<'de> Deserialize<'de> for Size {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(de::Error::custom)
    }
}

/// Which clip to play: by name, or by its index in the file's animation list.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum ClipRef {
    /// The clip's name in the glTF file.
    Name(String),
    /// The clip's 0-based index in the glTF file.
    Index(usize),
}

impl<'de> Deserialize<'de> for ClipRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = ClipRef;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a clip name or a clip index >= 0")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<ClipRef, E> {
                Ok(ClipRef::Name(v.to_owned()))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ClipRef, E> {
                usize::try_from(v)
                    .map(ClipRef::Index)
                    .map_err(|_| E::custom(format!("bad clip index {v}: must be >= 0")))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ClipRef, E> {
                Ok(ClipRef::Index(v as usize))
            }
        }
        d.deserialize_any(V)
    }
}

/// Automatic camera framing presets (the camera frames the clip's animated bounds).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CameraPreset {
    /// Looking along -Z at the model's front (+Z side).
    Front,
    /// Looking along +Z at the model's back.
    Back,
    /// From the model's left (-X side).
    Left,
    /// From the model's right (+X side).
    Right,
    /// From above, looking down -Y.
    Top,
    /// Front-right and slightly above.
    ThreeQuarter,
}

/// One overlay layer drawn on top of the shaded model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OverlayItem {
    /// Bones from each joint to its children.
    Skeleton,
    /// Joints as dots.
    Joints,
    /// Joint-local axes.
    Axes,
    /// Joint names.
    Names,
    /// IK chains and targets.
    Targets,
    /// Animated bounds.
    Bounds,
    /// Every triangle edge of the skinned mesh.
    Wireframe,
    /// Vertex normals as short lines.
    Normals,
}

/// Overlay layers: `"none"`, `"all"`, `"skeleton,joints"` or `["skeleton", "joints"]`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Overlays(pub Vec<OverlayItem>);

impl<'de> Deserialize<'de> for Overlays {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let names: Vec<String> = StringOrList::deserialize(d)?.0;
        let mut items = Vec::new();
        for n in names.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
            if n == "none" {
                continue;
            }
            if n == "all" {
                items.extend([
                    OverlayItem::Skeleton,
                    OverlayItem::Joints,
                    OverlayItem::Axes,
                    OverlayItem::Names,
                    OverlayItem::Targets,
                    OverlayItem::Bounds,
                    OverlayItem::Wireframe,
                    OverlayItem::Normals,
                ]);
                continue;
            }
            let item = OverlayItem::deserialize(de::value::StrDeserializer::<de::value::Error>::new(n))
                .map_err(|_| {
                    de::Error::custom(format!(
                        "unknown overlay {n:?}: expected none, all, skeleton, joints, axes, names, targets, bounds, wireframe or normals"
                    ))
                })?;
            items.push(item);
        }
        Ok(Self(items))
    }
}

/// A comma-separated string or a list of strings.
struct StringOrList(Vec<String>);

impl<'de> Deserialize<'de> for StringOrList {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = StringOrList;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a comma-separated string or a list of strings")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<StringOrList, E> {
                Ok(StringOrList(v.split(',').map(str::to_owned).collect()))
            }
            fn visit_seq<A: de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<StringOrList, A::Error> {
                let mut out = Vec::new();
                while let Some(s) = seq.next_element::<String>()? {
                    out.push(s);
                }
                Ok(StringOrList(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// `N` finite floats from a list (`[0, 1.5, 3]`) or a comma-separated string (`"0,1.5,3"`).
fn floats<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
    what: &str,
) -> Result<[f32; N], D::Error> {
    struct V<const N: usize>;
    impl<'de, const N: usize> Visitor<'de> for V<N> {
        type Value = Vec<f32>;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "{N} numbers as a list or a comma-separated string")
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Vec<f32>, E> {
            v.split(',')
                .map(|p| {
                    p.trim()
                        .parse::<f32>()
                        .map_err(|_| E::custom(format!("bad number {:?} in {v:?}", p.trim())))
                })
                .collect()
        }
        fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f32>, A::Error> {
            let mut out = Vec::new();
            while let Some(x) = seq.next_element::<f32>()? {
                out.push(x);
            }
            Ok(out)
        }
    }
    let v = d.deserialize_any(V::<N>)?;
    if v.len() != N || v.iter().any(|x| !x.is_finite()) {
        return Err(de::Error::custom(format!(
            "bad {what}: expected {N} finite numbers, got {v:?}"
        )));
    }
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(out)
}

fn de_vec3<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 3]>, D::Error> {
    floats::<D, 3>(d, "vector").map(Some)
}

fn de_fov<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    if !(v > 0.0 && v < 180.0) {
        return Err(de::Error::custom(format!(
            "bad fov {v}: the vertical field of view in degrees must be in (0, 180)"
        )));
    }
    Ok(Some(v))
}

fn de_ortho<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    if !(v.is_finite() && v > 0.0) {
        return Err(de::Error::custom(format!(
            "bad ortho {v}: the orthographic view height in metres must be > 0"
        )));
    }
    Ok(Some(v))
}

fn de_msaa<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    let v = u32::deserialize(d)?;
    if v != 1 && v != 4 {
        return Err(de::Error::custom(format!("bad msaa {v}: expected 1 or 4")));
    }
    Ok(Some(v))
}

fn de_floor<'de, D: Deserializer<'de>>(d: D) -> Result<Option<bool>, D::Error> {
    struct V;
    impl Visitor<'_> for V {
        type Value = bool;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("true, false, \"on\" or \"off\"")
        }
        fn visit_bool<E: de::Error>(self, v: bool) -> Result<bool, E> {
            Ok(v)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<bool, E> {
            match v {
                "on" => Ok(true),
                "off" => Ok(false),
                _ => Err(E::custom(format!(
                    "bad floor {v:?}: expected true, false, \"on\" or \"off\""
                ))),
            }
        }
    }
    d.deserialize_any(V).map(Some)
}

/// Background behind the model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Background {
    /// Alpha 0 where nothing is drawn.
    Transparent,
    /// A colour, straight-alpha RGBA in 0..1 (sRGB-encoded values, as written in the file).
    Colour([f32; 4]),
}

impl<'de> Deserialize<'de> for Background {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Background;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "\"transparent\", \"R,G,B,A\" (0-1), \"#rrggbb[aa]\" or a list of 3-4 numbers",
                )
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Background, E> {
                let bad = || {
                    E::custom(format!(
                        "bad background {v:?}: expected \"transparent\", \"R,G,B,A\" with 0-1 values, or \"#rrggbb[aa]\""
                    ))
                };
                if v == "transparent" {
                    return Ok(Background::Transparent);
                }
                let c: Vec<f32> = if let Some(hex) = v.strip_prefix('#') {
                    if !(hex.len() == 6 || hex.len() == 8) || !hex.is_ascii() {
                        return Err(bad());
                    }
                    (0..hex.len() / 2)
                        .map(|i| {
                            u8::from_str_radix(&hex[2 * i..2 * i + 2], 16)
                                .map(|b| f32::from(b) / 255.0)
                        })
                        .collect::<Result<_, _>>()
                        .map_err(|_| bad())?
                } else {
                    v.split(',')
                        .map(|p| p.trim().parse::<f32>())
                        .collect::<Result<_, _>>()
                        .map_err(|_| bad())?
                };
                rgba(c).ok_or_else(bad)
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<Background, A::Error> {
                let mut c = Vec::new();
                while let Some(x) = seq.next_element::<f32>()? {
                    c.push(x);
                }
                rgba(c.clone()).ok_or_else(|| {
                    de::Error::custom(format!(
                        "bad background {c:?}: expected 3 or 4 numbers in 0..1"
                    ))
                })
            }
        }
        d.deserialize_any(V)
    }
}

fn rgba(mut c: Vec<f32>) -> Option<Background> {
    if c.len() == 3 {
        c.push(1.0);
    }
    if c.len() != 4 || c.iter().any(|x| !(0.0..=1.0).contains(x)) {
        return None;
    }
    Some(Background::Colour([c[0], c[1], c[2], c[3]]))
}

/// One IK target: pull the chain from `root` to `tip` toward `target`.
/// Written `"ROOT..TIP=X,Y,Z"`, e.g. `"LeftArm..LeftHand=0.3,1.2,0.4"`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IkTarget {
    /// Name of the chain's first joint.
    pub root: String,
    /// Name of the chain's last joint (the end effector).
    pub tip: String,
    /// Target position of the tip, in world space, metres.
    pub target: [f32; 3],
}

impl std::str::FromStr for IkTarget {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "bad ik target {s:?}: expected \"ROOT..TIP=X,Y,Z\", e.g. \"LeftArm..LeftHand=0.3,1.2,0.4\""
            )
        };
        let (chain, pos) = s.split_once('=').ok_or_else(bad)?;
        let (root, tip) = chain.split_once("..").ok_or_else(bad)?;
        let (root, tip) = (root.trim(), tip.trim());
        if root.is_empty() || tip.is_empty() {
            return Err(bad());
        }
        let p: Vec<f32> = pos
            .split(',')
            .map(|x| x.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?;
        if p.len() != 3 || p.iter().any(|x| !x.is_finite()) {
            return Err(bad());
        }
        Ok(Self {
            root: root.to_owned(),
            tip: tip.to_owned(),
            target: [p[0], p[1], p[2]],
        })
    }
}

impl fmt::Display for IkTarget {
    /// The suite-file form, `ROOT..TIP=X,Y,Z` (also what `puppetry render --ik` takes).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.target;
        write!(f, "{}..{}={x},{y},{z}", self.root, self.tip)
    }
}

impl<'de> Deserialize<'de> for IkTarget {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(de::Error::custom)
    }
}

fn de_times<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f32>>, D::Error> {
    let v = Vec::<f32>::deserialize(d)?;
    if v.is_empty() {
        return Err(de::Error::custom(
            "bad times []: list at least one clip time in seconds",
        ));
    }
    for (i, t) in v.iter().enumerate() {
        if !(t.is_finite() && *t >= 0.0) {
            return Err(de::Error::custom(format!(
                "bad time {t}: clip times are seconds >= 0"
            )));
        }
        if v[..i].contains(t) {
            return Err(de::Error::custom(format!("time {t} is listed twice")));
        }
    }
    Ok(Some(v))
}

fn de_limit<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    if !(v.is_finite() && v >= 0.0) {
        return Err(de::Error::custom(format!(
            "bad threshold {v}: must be a finite number >= 0"
        )));
    }
    Ok(Some(v))
}

fn de_percentile<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    if !(v > 0.0 && v <= 1.0) {
        return Err(de::Error::custom(format!(
            "bad percentile {v}: a fraction in (0, 1], e.g. 0.99"
        )));
    }
    Ok(Some(v))
}

/// `threshold = { mean = …, p99 = …, percentile = … }`; each key optional, merged field by field.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThresholdSpec {
    #[serde(default, deserialize_with = "de_limit")]
    mean: Option<f32>,
    #[serde(default, deserialize_with = "de_limit")]
    p99: Option<f32>,
    #[serde(default, deserialize_with = "de_percentile")]
    percentile: Option<f32>,
}

impl ThresholdSpec {
    fn over(self, base: Self) -> Self {
        Self {
            mean: self.mean.or(base.mean),
            p99: self.p99.or(base.p99),
            percentile: self.percentile.or(base.percentile),
        }
    }

    fn resolve(self) -> Thresholds {
        let d = Thresholds::default();
        Thresholds {
            mean: self.mean.unwrap_or(d.mean),
            p99: self.p99.unwrap_or(d.p99),
            percentile: self.percentile.unwrap_or(d.percentile),
        }
    }
}

/// Declares [`RenderOptions`] plus the raw `[defaults]` and `[[case]]` tables from one field
/// list, so the three can never drift apart (serde's `flatten` would lose both
/// `deny_unknown_fields` and the spans).
macro_rules! render_options {
    ($( $(#[doc = $doc:literal])* #[serde($($attr:tt)*)] $field:ident : $ty:ty, )*) => {
        /// How to render a case: every key of `[defaults]` / `[[case]]` that is passed to the
        /// renderer. `None` means "the renderer's default". After [`crate::Suite::load`], paths
        /// (`rig`, `script`) are resolved relative to the suite file.
        ///
        /// Deserializes from a table with exactly these keys (unknown keys are errors), with
        /// the value formats of the suite file.
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct RenderOptions {
            $( $(#[doc = $doc])* #[serde($($attr)*)] pub $field: Option<$ty>, )*
        }

        impl RenderOptions {
            /// Field by field: `self` where set, else `base`.
            #[must_use]
            pub fn merged_over(&self, base: &RenderOptions) -> RenderOptions {
                RenderOptions { $( $field: self.$field.clone().or_else(|| base.$field.clone()), )* }
            }
        }

        #[derive(Debug, Default, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct RawDefaults {
            #[serde(default, deserialize_with = "de_times")]
            times: Option<Vec<f32>>,
            #[serde(default)]
            threshold: Option<ThresholdSpec>,
            $( #[serde($($attr)*)] $field: Option<$ty>, )*
        }

        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct RawCase {
            name: Spanned<String>,
            model: Option<Spanned<PathBuf>>,
            #[serde(default, deserialize_with = "de_times")]
            times: Option<Vec<f32>>,
            #[serde(default)]
            threshold: Option<ThresholdSpec>,
            $( #[serde($($attr)*)] $field: Option<$ty>, )*
        }

        impl RawDefaults {
            fn options(&self) -> RenderOptions {
                RenderOptions { $( $field: self.$field.clone(), )* }
            }
        }

        impl RawCase {
            fn options(&self) -> RenderOptions {
                RenderOptions { $( $field: self.$field.clone(), )* }
            }
        }
    };
}

render_options! {
    /// Clip to play, by name or index; `None`: the model's rest pose.
    #[serde(default)]
    clip: ClipRef,
    /// Output size in pixels (`"WxH"`); renderer default when `None`.
    #[serde(default)]
    size: Size,
    /// Camera framing preset; ignored when `eye` is set.
    #[serde(default)]
    camera: CameraPreset,
    /// Explicit camera position, world space, metres.
    #[serde(default, deserialize_with = "de_vec3")]
    eye: [f32; 3],
    /// Point the explicit camera looks at, world space, metres.
    #[serde(default, deserialize_with = "de_vec3")]
    look_at: [f32; 3],
    /// Up direction of the explicit camera, world space (default +Y).
    #[serde(default, deserialize_with = "de_vec3")]
    up: [f32; 3],
    /// Vertical field of view in degrees, in (0, 180); perspective only.
    #[serde(default, deserialize_with = "de_fov")]
    fov: f32,
    /// Orthographic projection with this view height in metres (> 0).
    #[serde(default, deserialize_with = "de_ortho")]
    ortho: f32,
    /// Overlay layers drawn on top of the model.
    #[serde(default)]
    overlay: Overlays,
    /// Background colour or transparency.
    #[serde(default)]
    background: Background,
    /// Multisample count: 1 or 4.
    #[serde(default, deserialize_with = "de_msaa")]
    msaa: u32,
    /// Draw the floor (grid and contact shadow).
    #[serde(default, deserialize_with = "de_floor")]
    floor: bool,
    /// Rig file (joint kinds and limits); path relative to the suite file.
    #[serde(default)]
    rig: PathBuf,
    /// IK targets applied after the clip is sampled.
    #[serde(default)]
    ik: Vec<IkTarget>,
    /// Script (IK targets and clip layering over time); path relative to the suite file.
    #[serde(default)]
    script: PathBuf,
    /// Adapter to force (matched by the renderer against adapter names, e.g. `"llvmpipe"`).
    #[serde(default)]
    adapter: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSuite {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    golden_dir: Option<PathBuf>,
    #[serde(default)]
    defaults: RawDefaults,
    #[serde(default)]
    case: Vec<RawCase>,
}

/// One case of a suite, with defaults merged in and paths resolved.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Case {
    /// The case's name (letters, digits, `.`, `_`, `-`); unique in the suite.
    pub name: String,
    /// The model file, resolved relative to the suite file.
    pub model: PathBuf,
    /// Clip times in seconds, one golden image each.
    pub times: Vec<f32>,
    /// Render options: the case's keys over `[defaults]`.
    pub options: RenderOptions,
    /// FLIP thresholds: the case's over `[defaults]` over [`Thresholds::default`].
    pub thresholds: Thresholds,
    /// 1-based line of the case's `name` key in the suite file.
    pub line: usize,
}

impl Case {
    /// The id of one image of this case: `<name>@<time>` (time as [`format_time`] writes it).
    #[must_use]
    pub fn shot_id(&self, time: f32) -> String {
        format!("{}@{}", self.name, format_time(time))
    }
}

/// A loaded suite.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Suite {
    /// The suite file as given.
    pub path: PathBuf,
    /// The suite's name: the `name` key, else the file stem.
    pub name: String,
    /// Folder of goldens, resolved relative to the suite file (default `golden`).
    pub golden_dir: PathBuf,
    /// The cases in file order.
    pub cases: Vec<Case>,
}

/// A time in seconds written minimally: `0.3` → `"0.3"`, `1.0` → `"1"`, `0.0` → `"0"`.
///
/// This is Rust's shortest round-trip form of the `f32`, so distinct times give distinct names.
#[must_use]
pub fn format_time(time: f32) -> String {
    format!("{}", time + 0.0) // `+ 0.0` turns -0 into 0
}

impl Suite {
    /// Reads and validates the suite at `path` (see the module docs); model, rig and script
    /// files must exist.
    pub fn load(path: &Path) -> Result<Suite, SuiteError> {
        let text = std::fs::read_to_string(path).map_err(|source| SuiteError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses suite `text` as if it were read from `path` (relative paths resolve against
    /// `path`'s folder); model, rig and script files must exist.
    pub fn parse(text: &str, path: &Path) -> Result<Suite, SuiteError> {
        let raw: RawSuite = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
            SuiteError::Parse {
                path: path.to_owned(),
                line,
                column,
                message: e.message().trim().to_owned(),
            }
        })?;
        let dir = path.parent().unwrap_or(Path::new("")).to_owned();
        let resolve = |p: &Path| {
            if p.is_absolute() {
                p.to_owned()
            } else {
                dir.join(p)
            }
        };
        let name = raw.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| "suite".to_owned(), |s| s.to_string_lossy().into_owned())
        });
        let golden_dir = resolve(raw.golden_dir.as_deref().unwrap_or(Path::new("golden")));
        let defaults = raw.defaults.options();
        let default_threshold = raw.defaults.threshold.unwrap_or_default();

        let mut cases: Vec<Case> = Vec::with_capacity(raw.case.len());
        for rc in &raw.case {
            let line = line_column(text, rc.name.span().start).0;
            let case_name = rc.name.get_ref().clone();
            let invalid = |message: String| SuiteError::Invalid {
                path: path.to_owned(),
                line,
                case: case_name.clone(),
                message,
            };
            let valid_name = !case_name.is_empty()
                && case_name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
            if !valid_name {
                return Err(invalid(
                    "names use only letters, digits, '.', '_' and '-' (they become file names)"
                        .to_owned(),
                ));
            }
            if let Some(prev) = cases.iter().find(|c| c.name == case_name) {
                return Err(invalid(format!(
                    "duplicate name (first used at line {})",
                    prev.line
                )));
            }
            let Some(model) = &rc.model else {
                return Err(invalid(
                    "no model: add model = \"path/to/model.glb\"".to_owned(),
                ));
            };
            let Some(times) = rc.times.clone().or_else(|| raw.defaults.times.clone()) else {
                return Err(invalid(
                    "no times: add times = [0.0] (seconds) here or in [defaults]".to_owned(),
                ));
            };
            let mut options = rc.options().merged_over(&defaults);
            let missing = |what: &'static str, file: PathBuf, at: usize| SuiteError::MissingFile {
                path: path.to_owned(),
                line: at,
                case: case_name.clone(),
                what,
                file,
            };
            let model_path = resolve(model.get_ref());
            if !model_path.is_file() {
                let at = line_column(text, model.span().start).0;
                return Err(missing("model", model_path, at));
            }
            for (what, p) in [("rig", &mut options.rig), ("script", &mut options.script)] {
                if let Some(p) = p {
                    *p = resolve(p);
                    if !p.is_file() {
                        return Err(missing(what, p.clone(), line));
                    }
                }
            }
            cases.push(Case {
                name: case_name.clone(),
                model: model_path,
                times,
                options,
                thresholds: rc
                    .threshold
                    .unwrap_or_default()
                    .over(default_threshold)
                    .resolve(),
                line,
            });
        }
        Ok(Suite {
            path: path.to_owned(),
            name,
            golden_dir,
            cases,
        })
    }

    /// Where the golden of `case` at `time` lives: `<golden_dir>/<name>@<time>.png`.
    #[must_use]
    pub fn golden_path(&self, case: &Case, time: f32) -> PathBuf {
        self.golden_dir.join(format!("{}.png", case.shot_id(time)))
    }
}

/// 1-based (line, column in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}
