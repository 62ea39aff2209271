//! The imported model as plain data: what every later stage (FK, IK, skinning, rendering,
//! baking) reads. Nothing here refers back to the glTF JSON.

use crate::warning::ImportWarning;
use glam::{Mat4, Vec2, Vec3, Vec4};
use puppetry_anim::Clip;
use puppetry_rig::{JointIndex, Skeleton, skinning::Influences};
use std::path::PathBuf;

/// A whole imported file, for one scene.
///
/// The [`Skeleton`] holds **every node of the scene** (joints of skins and plain nodes
/// alike), depth-first, so FK over it gives every node's world matrix. Skins pick their
/// joints out of it.
#[derive(Clone, Debug, Default)]
pub struct Asset {
    /// The file it came from.
    pub source: PathBuf,
    /// Index of the scene that was imported.
    pub scene: usize,
    /// All scenes in the file (name and root node count), for `info`.
    pub scenes: Vec<SceneInfo>,
    /// All nodes of the scene, parents first; rest pose = the nodes' TRS.
    pub skeleton: Skeleton,
    /// glTF node index of each skeleton joint.
    pub node_of_joint: Vec<usize>,
    /// Skeleton joint of each glTF node (`None` for nodes outside the scene).
    pub joint_of_node: Vec<Option<JointIndex>>,
    /// glTF node names for all nodes (also those outside the scene).
    pub node_names: Vec<String>,
    /// Skins.
    pub skins: Vec<Skin>,
    /// Meshes.
    pub meshes: Vec<Mesh>,
    /// Nodes of the scene that draw a mesh, in skeleton order.
    pub instances: Vec<MeshInstance>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Textures (image + sampler).
    pub textures: Vec<Texture>,
    /// Decoded images, RGBA8.
    pub images: Vec<Image>,
    /// Animation clips.
    pub clips: Vec<Clip>,
    /// `KHR_animation_pointer`: the animated material properties, their tracks per clip
    /// and every pointer channel with what import made of it (empty for other files).
    pub property_animation: crate::PropertyAnimation,
    /// `KHR_lights_punctual` light definitions, in file order (at most
    /// [`crate::MAX_LIGHTS`]).
    pub lights: Vec<Light>,
    /// Nodes of the scene that place a light, in skeleton order (at most
    /// [`crate::MAX_SCENE_LIGHTS`]; the importer drops the rest with a warning).
    pub light_instances: Vec<LightInstance>,
    /// `KHR_materials_variants` variant names, in file order (index = variant index).
    pub variants: Vec<String>,
    /// Primitives whose material depends on the variant (see [`Asset::apply_variant`]).
    pub variant_mappings: Vec<PrimitiveVariants>,
    /// `extensionsUsed` of the file.
    pub extensions_used: Vec<String>,
    /// `extensionsRequired` of the file (all supported, or import fails).
    pub extensions_required: Vec<String>,
    /// The file's `EXT_meshopt_compression` / `KHR_meshopt_compression` buffer views (all
    /// decoded at import), with their stored and decoded sizes; empty for other files.
    pub compressed_views: Vec<crate::meshopt::CompressedView>,
    /// The file's `KHR_draco_mesh_compression` primitives, in file order.
    pub draco_primitives: Vec<crate::import::DracoPrimitive>,
    /// What the importer tolerated or changed, in the order found (see
    /// [`crate::WarningCode`]); empty for a clean file and for hand-built assets.
    pub warnings: Vec<ImportWarning>,
    /// The file's own values where import changes or drops them, and the accessors the
    /// data came from: only with [`crate::ImportOptions::keep_raw`] (for a linter).
    pub raw: Option<RawData>,
}

/// What import changes or drops, as the file has it, and where data came from, kept by
/// [`crate::ImportOptions::keep_raw`] so that a linter (`puppetry check`) sees the file's
/// own values. Indices are glTF indices (meshes, primitives, accessors, nodes, animations).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawData {
    /// Per mesh, per primitive: where its skin influences came from.
    pub primitives: Vec<Vec<RawPrimitive>>,
    /// Per skin: its `inverseBindMatrices` accessor, if any.
    pub inverse_bind_accessors: Vec<Option<usize>>,
    /// Every channel with a node and a `translation`, `rotation`, `scale` or `weights`
    /// path, in file order (also those import drops).
    pub channels: Vec<RawChannel>,
}

/// Accessors of a primitive's influence sets (`JOINTS_n`, `WEIGHTS_n`, by set `n`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RawPrimitive {
    /// Accessor of `JOINTS_n`, per set.
    pub joints: Vec<usize>,
    /// Accessor of `WEIGHTS_n`, per set.
    pub weights: Vec<usize>,
}

/// One animation channel as the file has it.
#[derive(Clone, Debug, PartialEq)]
pub struct RawChannel {
    /// Animation index.
    pub animation: usize,
    /// Channel index in the animation.
    pub channel: usize,
    /// Target node (glTF index).
    pub node: usize,
    /// Target path: `translation`, `rotation`, `scale` or `weights`.
    pub path: String,
    /// Sampler's input (times) accessor.
    pub input: usize,
    /// Sampler's output (values) accessor.
    pub output: usize,
    /// Key times as in the file (empty for a node outside the scene: not decoded).
    pub times: Vec<f32>,
    /// Rotation values as in the file, before normalisation (rotation channels only;
    /// CUBICSPLINE: in-tangent, value, out-tangent per key).
    pub rotations: Vec<glam::Quat>,
    /// Whether the channel became a clip track: `false` for a node outside the scene, key
    /// times that do not increase, or a zero rotation key, which import without
    /// `keep_raw` refuses.
    pub imported: bool,
}

/// What kind of `KHR_lights_punctual` light, with the spot's cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Parallel rays along the node's -Z; intensity in lux (lm/m²).
    Directional,
    /// From the node's origin in all directions; intensity in candela (lm/sr).
    Point,
    /// From the node's origin in a cone around its -Z; intensity in candela.
    Spot {
        /// Angle from the axis where the falloff starts, radians; `0 <= inner < outer`.
        inner_cone_angle: f32,
        /// Angle from the axis where the light reaches zero, radians; `outer <= π/2`.
        outer_cone_angle: f32,
    },
}

impl LightKind {
    /// The glTF `type`: `directional`, `point` or `spot`.
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            Self::Directional => "directional",
            Self::Point => "point",
            Self::Spot { .. } => "spot",
        }
    }
}

/// A `KHR_lights_punctual` light definition (placed in the scene by
/// [`LightInstance`]s).
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Name (may be empty).
    pub name: String,
    /// Kind and cone.
    pub kind: LightKind,
    /// Linear RGB colour, each component finite and `>= 0` (the spec says 0..=1; larger
    /// values are kept with a warning). Default white.
    pub color: Vec3,
    /// Brightness, finite and `>= 0`: candela for point and spot lights, lux for
    /// directional ones. Default 1.
    pub intensity: f32,
    /// Distance in metres at which a point or spot light's contribution reaches zero
    /// (finite, `> 0`); `None`: infinite (inverse-square falloff only). Directional lights
    /// have none.
    pub range: Option<f32>,
}

/// A node of the scene that carries a light. The light sits at the node's world origin
/// and shines along the node's world -Z, so it follows the node's animation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightInstance {
    /// The node, as a skeleton joint.
    pub joint: JointIndex,
    /// Index into [`Asset::lights`].
    pub light: usize,
}

/// The `KHR_materials_variants` mappings of one primitive.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PrimitiveVariants {
    /// Index into [`Asset::meshes`].
    pub mesh: usize,
    /// Index into that mesh's primitives.
    pub primitive: usize,
    /// The primitive's own `material` (used when no variant is chosen, or the chosen one
    /// has no mapping here).
    pub default_material: Option<usize>,
    /// `(variant, material)` pairs: under variant `variant` (index into
    /// [`Asset::variants`]) the primitive draws with `material` (index into
    /// [`Asset::materials`]). Each variant appears at most once.
    pub materials: Vec<(usize, usize)>,
}

impl Asset {
    /// Index of the variant called `name` (exact match), if the file has one.
    #[must_use]
    pub fn variant_index(&self, name: &str) -> Option<usize> {
        self.variants.iter().position(|v| v == name)
    }

    /// Sets every mapped primitive's material for `variant` (an index into
    /// [`Asset::variants`]), or back to the file's own materials with `None`. A primitive
    /// without a mapping for the variant keeps its own material, as the extension says.
    /// Idempotent; an out-of-range variant acts as `None`.
    pub fn apply_variant(&mut self, variant: Option<usize>) {
        for m in &self.variant_mappings {
            let chosen = variant
                .and_then(|v| m.materials.iter().find(|(mv, _)| *mv == v))
                .map(|&(_, material)| material)
                .or(m.default_material);
            if let Some(p) = self
                .meshes
                .get_mut(m.mesh)
                .and_then(|mesh| mesh.primitives.get_mut(m.primitive))
            {
                p.material = chosen;
            }
        }
    }
}

/// A scene of the file.
#[derive(Clone, Debug, Default)]
pub struct SceneInfo {
    /// Name (may be empty).
    pub name: String,
    /// glTF node indices of the scene's roots.
    pub roots: Vec<usize>,
}

/// A skin: the joints and their inverse bind matrices.
#[derive(Clone, Debug, Default)]
pub struct Skin {
    /// Name (may be empty).
    pub name: String,
    /// Skeleton joint of each skin joint (the order `JOINTS_n` indexes).
    pub joints: Vec<JointIndex>,
    /// Inverse bind matrix per skin joint (model space → joint space at bind time);
    /// identity when the file gives none.
    pub inverse_bind: Vec<Mat4>,
    /// The `skeleton` property (a common root), if given.
    pub skeleton_root: Option<JointIndex>,
}

/// A node that draws a mesh.
#[derive(Clone, Debug)]
pub struct MeshInstance {
    /// The node, as a skeleton joint.
    pub joint: JointIndex,
    /// Index into [`Asset::meshes`].
    pub mesh: usize,
    /// Index into [`Asset::skins`] for a skinned node. Then the node's own transform is
    /// ignored (glTF spec): vertices go through the joint matrices only.
    pub skin: Option<usize>,
    /// The node's own morph weights (`node.weights`), overriding the mesh's defaults.
    pub weights: Option<Vec<f32>>,
}

/// A mesh: primitives and default morph weights.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Name (may be empty).
    pub name: String,
    /// Primitives.
    pub primitives: Vec<Primitive>,
    /// Default morph target weights (`mesh.weights`, zeros when absent).
    pub weights: Vec<f32>,
    /// Morph target names (`extras.targetNames`), when given.
    pub target_names: Vec<String>,
}

/// Topology of a primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topology {
    /// Points.
    Points,
    /// Line list.
    Lines,
    /// Line loop.
    LineLoop,
    /// Line strip.
    LineStrip,
    /// Triangle list.
    Triangles,
    /// Triangle strip.
    TriangleStrip,
    /// Triangle fan.
    TriangleFan,
}

/// One draw of a mesh: vertex attributes decoded to `f32` (normalized and quantized
/// integers already converted), mesh-local space.
#[derive(Clone, Debug)]
pub struct Primitive {
    /// Topology.
    pub topology: Topology,
    /// POSITION, mesh-local, metres.
    pub positions: Vec<Vec3>,
    /// NORMAL, mesh-local, unit.
    pub normals: Option<Vec<Vec3>>,
    /// TANGENT (xyz unit, w = ±1 handedness).
    pub tangents: Option<Vec<Vec4>>,
    /// TEXCOORD_0 and TEXCOORD_1.
    pub uvs: [Option<Vec<Vec2>>; 2],
    /// COLOR_0 as linear RGBA.
    pub colors: Option<Vec<Vec4>>,
    /// JOINTS_n / WEIGHTS_n, all sets merged (4 slots per set).
    pub influences: Option<Influences>,
    /// Indices, or `None` for non-indexed drawing.
    pub indices: Option<Vec<u32>>,
    /// Index into [`Asset::materials`].
    pub material: Option<usize>,
    /// Morph targets (deltas).
    pub targets: Vec<MorphTarget>,
}

/// Morph target deltas of a primitive (each as long as the positions, when present).
#[derive(Clone, Debug, Default)]
pub struct MorphTarget {
    /// POSITION deltas.
    pub positions: Option<Vec<Vec3>>,
    /// NORMAL deltas.
    pub normals: Option<Vec<Vec3>>,
    /// TANGENT deltas (xyz).
    pub tangents: Option<Vec<Vec3>>,
}

/// Alpha mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    /// Alpha ignored.
    Opaque,
    /// Alpha tested against a cutoff.
    Mask(f32),
    /// Alpha blended.
    Blend,
}

/// `KHR_texture_transform`: `uv' = T · R · S · uv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureTransform {
    /// Offset.
    pub offset: Vec2,
    /// Rotation, radians (counter-clockwise in UV space).
    pub rotation: f32,
    /// Scale.
    pub scale: Vec2,
    /// Overriding texture coordinate set, if given.
    pub tex_coord: Option<u32>,
}

impl Default for TextureTransform {
    fn default() -> Self {
        Self {
            offset: Vec2::ZERO,
            rotation: 0.0,
            scale: Vec2::ONE,
            tex_coord: None,
        }
    }
}

impl TextureTransform {
    /// The 3×3 UV matrix (column-major), translation × rotation × scale, as in the
    /// extension's spec.
    #[must_use]
    pub fn matrix(&self) -> glam::Mat3 {
        let (s, c) = self.rotation.sin_cos();
        let t = glam::Mat3::from_cols(Vec3::X, Vec3::Y, self.offset.extend(1.0));
        let r = glam::Mat3::from_cols(Vec3::new(c, -s, 0.0), Vec3::new(s, c, 0.0), Vec3::Z);
        let sc = glam::Mat3::from_diagonal(self.scale.extend(1.0));
        t * r * sc
    }
}

/// A material's reference to a texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`Asset::textures`].
    pub texture: usize,
    /// Texture coordinate set (0 or 1), after any transform override.
    pub tex_coord: u32,
    /// The texture transform (identity when the extension is absent).
    pub transform: TextureTransform,
    /// `scale` (normal textures) or `strength` (occlusion); 1 otherwise.
    pub scale: f32,
}

/// glTF metallic-roughness material.
#[derive(Clone, Debug)]
pub struct Material {
    /// Name (may be empty).
    pub name: String,
    /// Linear RGBA factor.
    pub base_color: Vec4,
    /// Base colour texture (sRGB).
    pub base_color_texture: Option<TextureRef>,
    /// Metallic factor.
    pub metallic: f32,
    /// Roughness factor.
    pub roughness: f32,
    /// Metallic (B) / roughness (G) texture (linear).
    pub metallic_roughness_texture: Option<TextureRef>,
    /// Tangent-space normal map (linear).
    pub normal_texture: Option<TextureRef>,
    /// Occlusion (R, linear).
    pub occlusion_texture: Option<TextureRef>,
    /// Emissive factor (linear RGB), already multiplied by
    /// `KHR_materials_emissive_strength`.
    pub emissive: Vec3,
    /// Emissive texture (sRGB).
    pub emissive_texture: Option<TextureRef>,
    /// Alpha mode.
    pub alpha_mode: AlphaMode,
    /// Double-sided.
    pub double_sided: bool,
    /// `KHR_materials_unlit`: drawn as its base colour, without lighting.
    pub unlit: bool,
    /// `KHR_materials_ior`: index of refraction of the dielectric (1.5 without it).
    pub ior: f32,
    /// `KHR_materials_specular`.
    pub specular: Specular,
    /// `KHR_materials_clearcoat` (factor 0 without it).
    pub clearcoat: Clearcoat,
    /// `KHR_materials_sheen` (black without it).
    pub sheen: Sheen,
    /// `KHR_materials_transmission` (factor 0 without it).
    pub transmission: Transmission,
    /// `KHR_materials_volume` (thickness 0, thin-walled, without it).
    pub volume: Volume,
    /// `KHR_materials_iridescence` (factor 0 without it).
    pub iridescence: Iridescence,
    /// `KHR_materials_anisotropy` (strength 0 without it).
    pub anisotropy: Anisotropy,
}

/// `KHR_materials_specular`: the strength and colour of the dielectric's reflection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Specular {
    /// `specularFactor` (× the texture's A).
    pub factor: f32,
    /// `specularTexture` (A, linear).
    pub texture: Option<TextureRef>,
    /// `specularColorFactor`, linear RGB (× the colour texture's RGB).
    pub color: Vec3,
    /// `specularColorTexture` (RGB, sRGB).
    pub color_texture: Option<TextureRef>,
}

impl Default for Specular {
    fn default() -> Self {
        Self {
            factor: 1.0,
            texture: None,
            color: Vec3::ONE,
            color_texture: None,
        }
    }
}

/// `KHR_materials_clearcoat`: a clear dielectric layer (IOR 1.5) over the material.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Clearcoat {
    /// `clearcoatFactor` (× the texture's R).
    pub factor: f32,
    /// `clearcoatTexture` (R, linear).
    pub texture: Option<TextureRef>,
    /// `clearcoatRoughnessFactor` (× the roughness texture's G).
    pub roughness: f32,
    /// `clearcoatRoughnessTexture` (G, linear).
    pub roughness_texture: Option<TextureRef>,
    /// `clearcoatNormalTexture` (its `scale` in [`TextureRef::scale`]); without it the
    /// layer has the geometry's normal, not the base normal map's.
    pub normal_texture: Option<TextureRef>,
}

/// `KHR_materials_sheen`: a cloth-like retro-reflective layer (Charlie distribution).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sheen {
    /// `sheenColorFactor`, linear RGB (× the colour texture's RGB).
    pub color: Vec3,
    /// `sheenColorTexture` (RGB, sRGB).
    pub color_texture: Option<TextureRef>,
    /// `sheenRoughnessFactor` (× the roughness texture's A).
    pub roughness: f32,
    /// `sheenRoughnessTexture` (A, linear).
    pub roughness_texture: Option<TextureRef>,
}

/// `KHR_materials_transmission`: the share of light passing through the surface.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Transmission {
    /// `transmissionFactor` (× the texture's R).
    pub factor: f32,
    /// `transmissionTexture` (R, linear).
    pub texture: Option<TextureRef>,
}

/// `KHR_materials_volume`: the medium behind a transmissive surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Volume {
    /// `thicknessFactor` in the mesh's units (× the texture's G); 0 is thin-walled.
    pub thickness: f32,
    /// `thicknessTexture` (G, linear).
    pub thickness_texture: Option<TextureRef>,
    /// `attenuationDistance`: the distance after which light has the attenuation colour
    /// (`f32::INFINITY`: no attenuation).
    pub attenuation_distance: f32,
    /// `attenuationColor`, linear RGB.
    pub attenuation_color: Vec3,
}

impl Default for Volume {
    fn default() -> Self {
        Self {
            thickness: 0.0,
            thickness_texture: None,
            attenuation_distance: f32::INFINITY,
            attenuation_color: Vec3::ONE,
        }
    }
}

/// `KHR_materials_iridescence`: a thin film over the surface (Belcour–Barla 2017).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iridescence {
    /// `iridescenceFactor` (× the texture's R).
    pub factor: f32,
    /// `iridescenceTexture` (R, linear).
    pub texture: Option<TextureRef>,
    /// `iridescenceIor`: the film's index of refraction.
    pub ior: f32,
    /// `iridescenceThicknessMinimum`, nanometres.
    pub thickness_min: f32,
    /// `iridescenceThicknessMaximum`, nanometres (the thickness without a texture).
    pub thickness_max: f32,
    /// `iridescenceThicknessTexture` (G: min..max, linear).
    pub thickness_texture: Option<TextureRef>,
}

impl Default for Iridescence {
    fn default() -> Self {
        Self {
            factor: 0.0,
            texture: None,
            ior: 1.3,
            thickness_min: 100.0,
            thickness_max: 400.0,
            thickness_texture: None,
        }
    }
}

/// `KHR_materials_anisotropy`: the specular highlight stretched along a direction in the
/// tangent plane.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Anisotropy {
    /// `anisotropyStrength` 0..=1 (× the texture's B).
    pub strength: f32,
    /// `anisotropyRotation`, radians counter-clockwise from the tangent.
    pub rotation: f32,
    /// `anisotropyTexture` (RG: direction in the tangent frame, B: strength; linear).
    pub texture: Option<TextureRef>,
}

impl Material {
    /// The `KHR_materials_*` extensions this material uses: unlit, emissive strength (an
    /// emissive factor above 1) and each layer whose values differ from its extension's
    /// defaults, in the order the exporter writes them.
    #[must_use]
    pub fn extensions_in_use(&self) -> Vec<&'static str> {
        let d = Self::default();
        let mut out = Vec::new();
        if self.unlit {
            out.push("KHR_materials_unlit");
        }
        if self.emissive.max_element() > 1.0 {
            out.push("KHR_materials_emissive_strength");
        }
        for (used, name) in [
            (self.ior != d.ior, "KHR_materials_ior"),
            (self.specular != d.specular, "KHR_materials_specular"),
            (self.clearcoat != d.clearcoat, "KHR_materials_clearcoat"),
            (self.sheen != d.sheen, "KHR_materials_sheen"),
            (
                self.transmission != d.transmission,
                "KHR_materials_transmission",
            ),
            (self.volume != d.volume, "KHR_materials_volume"),
            (
                self.iridescence != d.iridescence,
                "KHR_materials_iridescence",
            ),
            (self.anisotropy != d.anisotropy, "KHR_materials_anisotropy"),
        ] {
            if used {
                out.push(name);
            }
        }
        out
    }
}

impl Default for Material {
    fn default() -> Self {
        Self {
            name: String::new(),
            base_color: Vec4::ONE,
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            occlusion_texture: None,
            emissive: Vec3::ZERO,
            emissive_texture: None,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
            unlit: false,
            ior: 1.5,
            specular: Specular::default(),
            clearcoat: Clearcoat::default(),
            sheen: Sheen::default(),
            transmission: Transmission::default(),
            volume: Volume::default(),
            iridescence: Iridescence::default(),
            anisotropy: Anisotropy::default(),
        }
    }
}

/// Texture wrap mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// REPEAT (10497).
    Repeat,
    /// CLAMP_TO_EDGE (33071).
    ClampToEdge,
    /// MIRRORED_REPEAT (33648).
    MirroredRepeat,
}

/// Texture filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    /// Nearest.
    Nearest,
    /// Linear.
    Linear,
}

/// Sampler state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampler {
    /// Magnification filter.
    pub mag: Filter,
    /// Minification filter.
    pub min: Filter,
    /// Mipmap filter, `None` for no mipmapping.
    pub mipmap: Option<Filter>,
    /// Wrap in S (u).
    pub wrap_s: Wrap,
    /// Wrap in T (v).
    pub wrap_t: Wrap,
}

impl Default for Sampler {
    fn default() -> Self {
        Self {
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmap: Some(Filter::Linear),
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
        }
    }
}

/// A texture: an image and how to sample it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texture {
    /// Index into [`Asset::images`].
    pub image: usize,
    /// Sampler state.
    pub sampler: Sampler,
}

/// A decoded image, RGBA8, rows top to bottom.
#[derive(Clone, Debug, Default)]
pub struct Image {
    /// Name or URI, for messages.
    pub name: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba8: Vec<u8>,
    /// How the file stored it (`PNG`, `JPEG`, `KTX2 ETC1S (BasisLZ)`, `KTX2 UASTC
    /// (Zstandard)`), its size there and its stored width and height (before any
    /// downscaling); empty for images made in code.
    pub stored: StoredImage,
}

/// How an imported image was stored in the file.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StoredImage {
    /// Format and, for KTX2, the Basis codec and supercompression.
    pub format: String,
    /// Bytes in the file.
    pub bytes: u64,
    /// Width in the file.
    pub width: u32,
    /// Height in the file.
    pub height: u32,
    /// Mip levels in the file (1 for PNG and JPEG).
    pub levels: u32,
}
