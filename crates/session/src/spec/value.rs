//! Value types of the specs, each with one parser: [`FromStr`] for the command line and a
//! [`serde::Deserialize`] that accepts the same text (and the TOML-native form where one is
//! natural: a number, a bool, a list).

use glam::Vec3;
use serde::Deserialize;
use serde::de::{self, Deserializer, Visitor};
use std::fmt;
use std::str::FromStr;

/// Largest image side in pixels, for every image puppetry renders (`render --size`, suite
/// `size`, the viewer's 3-D view, contact sheets). wgpu's default `max_texture_dimension_2d`:
/// the frame is one texture.
pub const MAX_IMAGE_SIDE: u32 = 8192;

/// An image size, written `WxH` (each side 1..=[`MAX_IMAGE_SIDE`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Size {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Size {
    /// A size; `None` outside 1..=[`MAX_IMAGE_SIDE`].
    #[must_use]
    pub fn new(width: u32, height: u32) -> Option<Self> {
        let ok = |v: u32| (1..=MAX_IMAGE_SIDE).contains(&v);
        (ok(width) && ok(height)).then_some(Self { width, height })
    }

    /// Width over height.
    #[must_use]
    pub fn aspect(self) -> f32 {
        self.width as f32 / self.height as f32
    }
}

impl FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "bad size {s:?}: expected \"WxH\" with W and H in 1..={MAX_IMAGE_SIDE}, e.g. \"256x256\""
            )
        };
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        let w: u32 = w.trim().parse().map_err(|_| bad())?;
        let h: u32 = h.trim().parse().map_err(|_| bad())?;
        Self::new(w, h).ok_or_else(bad)
    }
}

impl fmt::Display for Size {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

impl<'de> Deserialize<'de> for Size {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_text(d)
    }
}

/// A pair of whole numbers `COLSxROWS` (contact sheets): each 1..=[`MAX_IMAGE_SIDE`].
pub type Grid = Size;

/// Multisampling: 1 or 4 samples per pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Msaa {
    /// One sample (no multisampling).
    #[default]
    X1,
    /// Four samples.
    X4,
}

impl Msaa {
    /// Samples per pixel.
    #[must_use]
    pub fn samples(self) -> u32 {
        match self {
            Self::X1 => 1,
            Self::X4 => 4,
        }
    }
}

impl FromStr for Msaa {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "1" => Ok(Self::X1),
            "4" => Ok(Self::X4),
            _ => Err(format!("bad msaa {s:?}: expected 1 or 4")),
        }
    }
}

impl fmt::Display for Msaa {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.samples())
    }
}

impl<'de> Deserialize<'de> for Msaa {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Msaa;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("1 or 4")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Msaa, E> {
                v.to_string().parse().map_err(E::custom)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Msaa, E> {
                v.to_string().parse().map_err(E::custom)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Msaa, E> {
                Err(E::custom(format!(
                    "bad msaa {v:?}: expected the number 1 or 4"
                )))
            }
        }
        d.deserialize_any(V)
    }
}

/// A switch written `on` / `off` (also `true` / `false`; a TOML bool).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OnOff(pub bool);

impl FromStr for OnOff {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "on" | "true" => Ok(Self(true)),
            "off" | "false" => Ok(Self(false)),
            _ => Err(format!("bad switch {s:?}: expected on or off")),
        }
    }
}

impl fmt::Display for OnOff {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0 { "on" } else { "off" })
    }
}

impl<'de> Deserialize<'de> for OnOff {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = OnOff;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("true, false, \"on\" or \"off\"")
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<OnOff, E> {
                Ok(OnOff(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<OnOff, E> {
                v.parse().map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

/// Parses `n` comma-separated finite numbers.
///
/// # Errors
/// A number that does not parse or is not finite, or the wrong count.
pub fn parse_floats(s: &str, n: usize) -> Result<Vec<f32>, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| match t.trim().parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(format!("{:?} in {s:?} is not a finite number", t.trim())),
            Err(_) => Err(format!("bad number {:?} in {s:?}", t.trim())),
        })
        .collect::<Result<_, _>>()?;
    if v.len() != n {
        return Err(format!(
            "{s:?}: expected {n} finite numbers, got {}",
            v.len()
        ));
    }
    Ok(v)
}

/// A point or direction, `X,Y,Z` (a TOML list of 3 numbers too).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3Arg(pub Vec3);

impl FromStr for Vec3Arg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let v = parse_floats(s, 3)?;
        Ok(Self(Vec3::new(v[0], v[1], v[2])))
    }
}

impl fmt::Display for Vec3Arg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{},{}", self.0.x, self.0.y, self.0.z)
    }
}

impl<'de> Deserialize<'de> for Vec3Arg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = numbers_or_text(d)?;
        text.parse().map_err(de::Error::custom)
    }
}

/// A value written as text in both front ends: a TOML string goes through [`FromStr`].
///
/// # Errors
/// Whatever `T::from_str` says.
pub fn from_text<'de, D, T>(d: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: FromStr,
    T::Err: fmt::Display,
{
    let s = String::deserialize(d)?;
    s.parse().map_err(de::Error::custom)
}

/// A comma-separated string, a list of strings or a list of numbers, as one comma-separated
/// string (so the command line's parser reads the TOML forms too).
///
/// # Errors
/// Anything else.
pub fn numbers_or_text<'de, D: Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    struct V;
    impl<'de> Visitor<'de> for V {
        type Value = String;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a comma-separated string or a list")
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<String, E> {
            Ok(v.to_owned())
        }
        fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<String, A::Error> {
            let mut parts: Vec<String> = Vec::new();
            while let Some(item) = seq.next_element::<Item>()? {
                parts.push(item.0);
            }
            Ok(parts.join(","))
        }
    }
    d.deserialize_any(V)
}

/// One list element: a string, or a number written back as text.
struct Item(String);

impl<'de> Deserialize<'de> for Item {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Item;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a string or a number")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Item, E> {
                Ok(Item(v.to_owned()))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Item, E> {
                Ok(Item(v.to_string()))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Item, E> {
                Ok(Item(v.to_string()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Item, E> {
                Ok(Item(format!("{v:?}")))
            }
        }
        d.deserialize_any(V)
    }
}

/// Declares a `Deserialize` through [`FromStr`] for a newtype around a foreign type.
macro_rules! text_newtype {
    ($(#[$m:meta])* $name:ident($inner:ty), $de:ident) => {
        $(#[$m])*
        #[derive(Clone, Debug, PartialEq)]
        pub struct $name(pub $inner);

        impl FromStr for $name {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                s.parse::<$inner>().map(Self).map_err(|e| e.to_string())
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = $de(d)?;
                s.parse().map_err(de::Error::custom)
            }
        }
    };
}

fn plain_text<'de, D: Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    String::deserialize(d)
}

text_newtype!(
    /// A camera preset (`front`, `back`, `left`, `right`, `top`, `three-quarter`).
    Preset(puppetry_render::CameraPreset),
    plain_text
);
text_newtype!(
    /// Overlay layers: `none`, `all`, `skeleton,joints,…` (a TOML list of names too).
    Overlays(puppetry_render::OverlayLayers),
    numbers_or_text
);
text_newtype!(
    /// An adapter: `auto`, `vulkan`, `gl`, or part of an adapter name.
    Adapter(puppetry_render::AdapterChoice),
    plain_text
);
text_newtype!(
    /// An IK solver name (`two-bone`, `ccd`, `fabrik`, `jt`, `pinv`, `dls`, `sdls`).
    SolverName(puppetry_ik::Solver),
    plain_text
);

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use puppetry_render::CameraPreset as P;
        f.write_str(match self.0 {
            P::Front => "front",
            P::Back => "back",
            P::Left => "left",
            P::Right => "right",
            P::Top => "top",
            P::ThreeQuarter => "three-quarter",
        })
    }
}
impl fmt::Display for Overlays {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = &self.0;
        let names: Vec<&str> = [
            (l.skeleton, "skeleton"),
            (l.joints, "joints"),
            (l.axes, "axes"),
            (l.names, "names"),
            (l.targets, "targets"),
            (l.bounds, "bounds"),
            (l.wireframe, "wireframe"),
            (l.normals, "normals"),
        ]
        .into_iter()
        .filter_map(|(on, n)| on.then_some(n))
        .collect();
        if names.is_empty() {
            f.write_str("none")
        } else {
            f.write_str(&names.join(","))
        }
    }
}
impl fmt::Display for Adapter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use puppetry_render::AdapterChoice as A;
        match &self.0 {
            A::Auto => f.write_str("auto"),
            A::Backend(b) => write!(f, "{}", b.to_str()),
            A::Name(n) => f.write_str(n),
        }
    }
}
impl fmt::Display for SolverName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// The background: `transparent`, `R,G,B[,A]` (0–1, sRGB), `#rrggbb[aa]`, or a TOML list of
/// 3–4 numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BackgroundArg(pub puppetry_render::Background);

impl FromStr for BackgroundArg {
    type Err = String;
    /// [`puppetry_render::Background`]'s parser (the one owner of the syntax).
    fn from_str(v: &str) -> Result<Self, String> {
        v.parse()
            .map(Self)
            .map_err(|e: puppetry_render::BackgroundParseError| e.to_string())
    }
}

impl fmt::Display for BackgroundArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            puppetry_render::Background::Transparent => f.write_str("transparent"),
            puppetry_render::Background::Environment => f.write_str("environment"),
            puppetry_render::Background::Color(c) => {
                write!(f, "{},{},{},{}", c[0], c[1], c[2], c[3])
            }
        }
    }
}

impl<'de> Deserialize<'de> for BackgroundArg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = numbers_or_text(d)?;
        s.parse().map_err(de::Error::custom)
    }
}

/// Largest `--exposure`: 2^10, ten stops above neutral.
pub const MAX_EXPOSURE: f32 = 1024.0;

/// An exposure: the linear multiplier of lit colour before the tone curve (three.js's
/// `toneMappingExposure`), finite and in (0, [`MAX_EXPOSURE`]]; a number or text in TOML.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exposure(pub f32);

impl Default for Exposure {
    fn default() -> Self {
        Self(1.0)
    }
}

impl Exposure {
    /// An exposure; the message names the rule when `v` breaks it.
    ///
    /// # Errors
    /// `v` is not finite or outside (0, [`MAX_EXPOSURE`]].
    pub fn new(v: f32) -> Result<Self, String> {
        if v.is_finite() && v > 0.0 && v <= MAX_EXPOSURE {
            Ok(Self(v))
        } else {
            Err(format!(
                "bad exposure {v}: expected a linear multiplier > 0 and <= {MAX_EXPOSURE}"
            ))
        }
    }
}

impl FromStr for Exposure {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let v: f32 = s
            .trim()
            .parse()
            .map_err(|_| format!("bad exposure {s:?}: not a number"))?;
        Self::new(v)
    }
}

impl fmt::Display for Exposure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl<'de> Deserialize<'de> for Exposure {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Exposure;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number > 0 (or the same as text)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Exposure, E> {
                Exposure::new(v as f32).map_err(E::custom)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Exposure, E> {
                Exposure::new(v as f32).map_err(E::custom)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Exposure, E> {
                Exposure::new(v as f32).map_err(E::custom)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Exposure, E> {
                v.parse().map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

/// A tone curve by name: `narkowicz` (the default), `aces`, `neutral`, `agx` or `none`
/// (see [`puppetry_render::ToneMapping`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ToneMappingArg(pub puppetry_render::ToneMapping);

impl FromStr for ToneMappingArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        use puppetry_render::ToneMapping as T;
        let name = s.trim();
        T::ALL
            .into_iter()
            .find(|t| t.name().eq_ignore_ascii_case(name))
            .map(Self)
            .ok_or_else(|| {
                let names: Vec<&str> = T::ALL.iter().map(|t| t.name()).collect();
                format!("bad tone mapping {s:?}: expected {}", names.join(", "))
            })
    }
}

impl fmt::Display for ToneMappingArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0.name())
    }
}

impl<'de> Deserialize<'de> for ToneMappingArg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_text(d)
    }
}

/// The direct lights: `studio` (the key light with its shadow map, and the fill; the
/// default), `scene` (the file's `KHR_lights_punctual` lights) or `none` (the ambient
/// term alone). See [`puppetry_render::LightRig`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LightsArg(pub puppetry_render::LightRig);

impl FromStr for LightsArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        use puppetry_render::LightRig as L;
        let name = s.trim();
        L::ALL
            .into_iter()
            .find(|l| l.name().eq_ignore_ascii_case(name))
            .map(Self)
            .ok_or_else(|| {
                let names: Vec<&str> = L::ALL.iter().map(|l| l.name()).collect();
                format!("bad lights {s:?}: expected {}", names.join(", "))
            })
    }
}

impl fmt::Display for LightsArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0.name())
    }
}

impl<'de> Deserialize<'de> for LightsArg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_text(d)
    }
}

/// What the PBR pass shows: `lit` (the default) or a debug view by name (see
/// [`puppetry_render::ShadingView`]), written `VIEW` or `VIEW=ARGUMENT`. Only `weights`
/// takes an argument, and needs one: `weights=JOINT`, a node name or index, resolved once
/// the model is known ([`crate::Model::shading_joint`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ShadingArg {
    /// The view.
    pub view: puppetry_render::ShadingView,
    /// The joint of `weights=JOINT`, as written (a node name, or a node index); `None` for
    /// the other views.
    pub joint: Option<String>,
}

/// Longest joint name `--shading weights=JOINT` takes, in bytes.
pub const MAX_SHADING_JOINT_LEN: usize = 1024;

impl ShadingArg {
    /// A view without a joint.
    #[must_use]
    pub fn view(view: puppetry_render::ShadingView) -> Self {
        Self { view, joint: None }
    }
}

impl FromStr for ShadingArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        use puppetry_render::ShadingView as V;
        let text = s.trim();
        let (name, argument) = match text.split_once('=') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (text, None),
        };
        let view = V::ALL
            .into_iter()
            .find(|v| v.name().eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                let names: Vec<String> = V::ALL
                    .iter()
                    .map(|v| {
                        if v.takes_joint() {
                            format!("{}=JOINT", v.name())
                        } else {
                            v.name().to_owned()
                        }
                    })
                    .collect();
                format!("bad shading {s:?}: expected {}", names.join(", "))
            })?;
        match argument {
            Some(a) if !view.takes_joint() => Err(format!(
                "bad shading {s:?}: the view {} takes no argument (got {a:?})",
                view.name()
            )),
            Some("") | None if view.takes_joint() => Err(format!(
                "bad shading {s:?}: the view {} needs a joint: {}=JOINT (a node name or index)",
                view.name(),
                view.name()
            )),
            Some(a) if a.len() > MAX_SHADING_JOINT_LEN => Err(format!(
                "bad shading: the joint name is {} bytes long; at most {MAX_SHADING_JOINT_LEN}",
                a.len()
            )),
            joint => Ok(Self {
                view,
                joint: joint.map(str::to_owned),
            }),
        }
    }
}

impl fmt::Display for ShadingArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.view.name())?;
        if let Some(j) = &self.joint {
            write!(f, "={j}")?;
        }
        Ok(())
    }
}

impl<'de> Deserialize<'de> for ShadingArg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_text(d)
    }
}

/// How a vertex's joint transforms are blended: `linear` (linear blend skinning, the
/// default) or `dual-quaternion` (see `puppetry_rig::skinning::dual_quaternion`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Skinning(pub puppetry_rig::skinning::SkinningMethod);

impl FromStr for Skinning {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        use puppetry_rig::skinning::SkinningMethod as M;
        M::ALL
            .into_iter()
            .find(|m| m.name() == s.trim())
            .map(Self)
            .ok_or_else(|| format!("bad skinning {s:?}: expected linear or dual-quaternion"))
    }
}

impl fmt::Display for Skinning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0.name())
    }
}

impl<'de> Deserialize<'de> for Skinning {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        from_text(d)
    }
}

/// `--environment`: `studio` (the built-in room), `none` (the hemisphere ambient) or an
/// equirectangular Radiance `.hdr` or OpenEXR `.exr` file.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum EnvironmentArg {
    /// No image-based lighting.
    #[default]
    None,
    /// The built-in procedural studio ([`puppetry_render::EquirectImage::studio`]).
    Studio,
    /// A `.hdr` or `.exr` file.
    File(std::path::PathBuf),
}

impl EnvironmentArg {
    /// The image to light with: built, or read from the file (`None` for `none`).
    ///
    /// # Errors
    /// An unreadable or unusable file, naming it.
    pub fn image(
        &self,
    ) -> Result<Option<puppetry_render::EquirectImage>, puppetry_render::EnvironmentError> {
        Ok(match self {
            Self::None => None,
            Self::Studio => Some(puppetry_render::EquirectImage::studio()),
            Self::File(p) => Some(puppetry_render::EquirectImage::load(p)?),
        })
    }
}

impl FromStr for EnvironmentArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "" => Err("bad environment \"\": give studio, none or a .hdr/.exr file".into()),
            "none" => Ok(Self::None),
            "studio" => Ok(Self::Studio),
            path => Ok(Self::File(path.into())),
        }
    }
}

impl fmt::Display for EnvironmentArg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::None => f.write_str("none"),
            Self::Studio => f.write_str("studio"),
            Self::File(p) => write!(f, "{}", p.display()),
        }
    }
}

impl<'de> Deserialize<'de> for EnvironmentArg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}
