//! Warnings of import: what the glTF spec forbids (a MUST) but the importer tolerates, and
//! what the importer changed on the way in (a downscaled image, a skipped channel). Each is
//! an [`ImportWarning`] with a stable code, the JSON pointer of the property and a one-line
//! message; import collects them in [`crate::Asset::warnings`] and also logs each with
//! `log::warn!`, prefixed with the file.
//!
//! The same code at the same pointer is recorded once (a sampler shared by many channels
//! warns once).

use std::collections::HashSet;
use std::fmt;
use std::path::{Path, PathBuf};

/// What an [`ImportWarning`] is about. [`WarningCode::as_str`] gives the stable kebab-case
/// code (`morph-normal-without-base`) for tools and scripts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum WarningCode {
    /// A morph target has NORMAL deltas but the primitive has no NORMAL. The deltas are kept.
    MorphNormalWithoutBase,
    /// A morph target has TANGENT deltas but the primitive has no TANGENT. The deltas are kept.
    MorphTangentWithoutBase,
    /// A skin's `skeleton` node is not an ancestor (or itself) of every joint. It is kept as
    /// [`crate::Skin::skeleton_root`].
    SkinSkeletonNotCommonRoot,
    /// An inverse bind matrix's last row is not `0, 0, 0, 1`. The matrix is used as given.
    InverseBindNotAffine,
    /// A node is listed twice in a skin's joints. Both slots are kept.
    SkinDuplicateJoint,
    /// A skin weight is negative. It is used as given.
    NegativeWeight,
    /// A node has `skin` but no `mesh`. The skin is not applied to anything there.
    NodeSkinWithoutMesh,
    /// A node has `weights` but no `mesh`. They are ignored.
    NodeWeightsWithoutMesh,
    /// A node has `matrix` and also `translation`, `rotation` or `scale`. The matrix wins.
    NodeMatrixAndTrs,
    /// A node's `matrix` has shear (its axes are not orthogonal), so it has no TRS form. It
    /// is decomposed into the nearest TRS, which drops the shear.
    NodeMatrixShear,
    /// An animation key time is negative. The key is kept.
    NegativeKeyTime,
    /// A CUBICSPLINE sampler has a single key (two at least are required). It holds that
    /// key's value.
    CubicSplineOneKey,
    /// An animation channel animates translation, rotation or scale of a node that has a
    /// `matrix`. The matrix is decomposed into TRS and the channel overrides its part.
    AnimatedNodeHasMatrix,
    /// An animation has no channels. It becomes an empty clip.
    AnimationWithoutChannels,
    /// An animation channel's target path is not `translation`, `rotation`, `scale` or
    /// `weights` (an extension may define others). The channel is skipped.
    UnknownChannelPath,
    /// An image has both `uri` and `bufferView`. The `uri` is used.
    ImageUriAndBufferView,
    /// An image in a `bufferView` has no `mimeType`. The format is guessed from the bytes.
    ImageBufferViewWithoutMimeType,
    /// A material factor is outside its range (colours, metallic, roughness and occlusion
    /// strength in 0..=1; an alpha cutoff above 1 discards everything). Used as given.
    FactorOutOfRange,
    /// Triangles whose index (or vertex, without indices) count is not a multiple of 3.
    /// The last one or two are not drawn.
    TriangleCountNotMultipleOf3,
    /// A skin whose joints lie outside the imported scene, used by no node of it, is left
    /// empty.
    SkinOutsideScene,
    /// An external buffer file is longer than its `byteLength`. Only `byteLength` bytes
    /// are used.
    BufferLongerThanByteLength,
    /// An image is larger than [`crate::ImportOptions::max_texture_dimension`] and was
    /// downscaled to fit.
    ImageDownscaled,
    /// An `EXT_meshopt_compression` view holds a version-1 attribute stream (header
    /// `0xa1`), which only `KHR_meshopt_compression` defines. It is decoded anyway, as
    /// meshoptimizer's decoder (and so three.js) does.
    MeshoptVersion1InExt,
    /// `extensionsUsed` lists an extension the importer does not read (and the file does not
    /// require it): what it adds — a material property, a light — is ignored.
    ExtensionNotSupported,
    /// A `KHR_lights_punctual` light's colour is above 1 (the spec's range is 0..=1; used
    /// as given), or a directional light has a `range` (only point and spot lights have
    /// one; ignored).
    LightValueOutOfRange,
    /// The scene places more lights than [`crate::MAX_SCENE_LIGHTS`]; the first ones in
    /// node order (parents first) are kept, the rest dropped.
    LightsOverLimit,
    /// A `KHR_animation_pointer` channel targets a property puppetry does not animate (a
    /// camera, a light, an extension's material property, a texture the material lacks), or
    /// one an earlier channel of the same animation animates. The channel is skipped and
    /// listed in `PropertyAnimation::channels` (`puppetry info`).
    AnimationPointerNotSupported,
}

impl WarningCode {
    /// The stable kebab-case code, e.g. `"morph-normal-without-base"`.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::MorphNormalWithoutBase => "morph-normal-without-base",
            Self::MorphTangentWithoutBase => "morph-tangent-without-base",
            Self::SkinSkeletonNotCommonRoot => "skin-skeleton-not-common-root",
            Self::InverseBindNotAffine => "inverse-bind-not-affine",
            Self::SkinDuplicateJoint => "skin-duplicate-joint",
            Self::NegativeWeight => "negative-weight",
            Self::NodeSkinWithoutMesh => "node-skin-without-mesh",
            Self::NodeWeightsWithoutMesh => "node-weights-without-mesh",
            Self::NodeMatrixAndTrs => "node-matrix-and-trs",
            Self::NodeMatrixShear => "node-matrix-shear",
            Self::NegativeKeyTime => "negative-key-time",
            Self::CubicSplineOneKey => "cubic-spline-one-key",
            Self::AnimatedNodeHasMatrix => "animated-node-has-matrix",
            Self::AnimationWithoutChannels => "animation-without-channels",
            Self::UnknownChannelPath => "unknown-channel-path",
            Self::ImageUriAndBufferView => "image-uri-and-buffer-view",
            Self::ImageBufferViewWithoutMimeType => "image-buffer-view-without-mime-type",
            Self::FactorOutOfRange => "factor-out-of-range",
            Self::TriangleCountNotMultipleOf3 => "triangle-count-not-multiple-of-3",
            Self::SkinOutsideScene => "skin-outside-scene",
            Self::BufferLongerThanByteLength => "buffer-longer-than-byte-length",
            Self::ImageDownscaled => "image-downscaled",
            Self::MeshoptVersion1InExt => "meshopt-version-1-in-ext",
            Self::ExtensionNotSupported => "extension-not-supported",
            Self::LightValueOutOfRange => "light-value-out-of-range",
            Self::LightsOverLimit => "lights-over-limit",
            Self::AnimationPointerNotSupported => "animation-pointer-not-supported",
        }
    }
}

impl fmt::Display for WarningCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One tolerated problem of an imported file.
///
/// Displays as `POINTER: MESSAGE [CODE]`, e.g.
/// `/meshes/0/primitives/0/targets/1/NORMAL: morph target 1 has NORMAL deltas but the primitive has no NORMAL [morph-normal-without-base]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImportWarning {
    /// What kind of problem.
    pub code: WarningCode,
    /// JSON pointer of the property (`/skins/0/joints/3`).
    pub pointer: String,
    /// One line with the values found and what the importer did.
    pub message: String,
}

impl fmt::Display for ImportWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {} [{}]", self.pointer, self.message, self.code)
    }
}

/// Collects the warnings of one import, once per (code, pointer), logging each.
pub(crate) struct Warnings {
    file: PathBuf,
    list: Vec<ImportWarning>,
    seen: HashSet<(WarningCode, String)>,
}

impl Warnings {
    pub(crate) fn new(file: &Path) -> Self {
        Self {
            file: file.to_path_buf(),
            list: Vec::new(),
            seen: HashSet::new(),
        }
    }

    pub(crate) fn push(
        &mut self,
        code: WarningCode,
        pointer: impl Into<String>,
        message: impl Into<String>,
    ) {
        let pointer = pointer.into();
        if !self.seen.insert((code, pointer.clone())) {
            return;
        }
        let w = ImportWarning {
            code,
            pointer,
            message: message.into(),
        };
        log::warn!("{}: {w}", self.file.display());
        self.list.push(w);
    }

    pub(crate) fn into_vec(self) -> Vec<ImportWarning> {
        self.list
    }
}
