//! glTF 2.0 import: bytes → [`Asset`].
//!
//! ```text
//!  file ─puppetry_io (regular files only, size checked)─▶ bytes
//!  bytes ─▶ GLB split / JSON ─▶ schema (serde) ─▶ buffers (URIs checked, sizes checked)
//!        ─▶ hierarchy (forest check) ─▶ Skeleton ─▶ meshes, skins (rest pose finite),
//!           images (downscaled past max_texture_dimension), materials, clips
//!                                          └── tolerated spec violations ─▶ Asset::warnings
//! ```
//!
//! Every size from the file is compared with the bytes really present before anything is
//! allocated, and all decoded data counts against [`ImportOptions::max_decoded_bytes`].
//! Transforms, inverse bind matrices and translation/scale keys stay within
//! [`MAX_TRANSFORM_MAGNITUDE`]. Nothing here panics on file data. What the spec forbids but
//! can be read anyway (see [`crate::WarningCode`]) is kept and reported, never dropped
//! silently.
//!
//! One module per part of the document, in the order [`build`] visits them: `buffers`
//! (buffers, views, external files), `accessors` (typed decoding), `scene` (hierarchy,
//! skeleton, instances, node warnings), `meshes`, `skins`, `images` (with `downscale`),
//! `materials` (with textures and samplers), `animations`.

mod accessors;
mod animations;
mod buffers;
mod downscale;
mod draco;
mod images;
mod lights;
mod materials;
mod meshes;
mod pointers;
mod scene;
mod skins;

use crate::asset::{Asset, RawData, RawPrimitive, SceneInfo};
use crate::error::{ImportError, ImportErrorKind as K};
use crate::warning::{WarningCode, Warnings};
use crate::{glb, json};
use materials::{material, texture};
use meshes::check_skinned_influences;
use scene::{SceneGraph, instances, scene_graph};
use skins::check_rest_pose;

pub use draco::DracoPrimitive;
pub use lights::{MAX_LIGHTS, MAX_SCENE_LIGHTS, MAX_VARIANTS};
use std::path::{Path, PathBuf};

/// Extensions whose presence in `extensionsRequired` is accepted.
pub const SUPPORTED_EXTENSIONS: [&str; 19] = [
    "KHR_mesh_quantization",
    "KHR_animation_pointer",
    "KHR_lights_punctual",
    "KHR_materials_variants",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
    "KHR_draco_mesh_compression",
    "KHR_texture_basisu",
];

/// How to import.
#[derive(Clone, Debug)]
pub struct ImportOptions {
    /// Scene to import; `None`: the file's default `scene`, else scene 0, else (a file
    /// without scenes) every node that has no parent.
    pub scene: Option<usize>,
    /// Upper bound on all bytes read from external files and decoded (buffers, vertex
    /// data, images, keys), in bytes. Default 1 GiB. The model file itself must be no
    /// larger. Images count at the size they are kept at (after downscaling).
    pub max_decoded_bytes: u64,
    /// Largest width or height of an image, in pixels; a larger one is downscaled at
    /// import (aspect ratio kept, area-averaged) so that neither side exceeds it, with an
    /// [`crate::WarningCode::ImageDownscaled`] warning. Default
    /// [`DEFAULT_MAX_TEXTURE_DIMENSION`] (4096: 64 MiB of RGBA8, 85 MiB with mipmaps, where
    /// a 16384² texture needs 1 GiB before the GPU copy). Images over 16384 pixels on a
    /// side are refused whatever this says. `u32::MAX` keeps every image as it is; 0 counts
    /// as 1.
    pub max_texture_dimension: u32,
    /// Keep the file's own values where import changes or refuses them, for a linter:
    /// [`Asset::raw`] gets the influence and inverse bind accessors, and every channel's
    /// key times and raw rotation keys; influences on joints outside the skin, key times
    /// that do not increase and zero rotation keys are then kept (the channel only in
    /// [`Asset::raw`]) instead of refused. Such an asset is for inspection, not for
    /// skinning: its joint indices may be out of range. Default `false`.
    pub keep_raw: bool,
}

/// Default of [`ImportOptions::max_texture_dimension`]: 4096 pixels.
pub const DEFAULT_MAX_TEXTURE_DIMENSION: u32 = 4096;

/// Largest magnitude import accepts in node transforms (translation, scale, matrix
/// entries), inverse bind matrices and translation/scale keys: 1e12 (a trillion metres,
/// or a trillion-fold scale). A joint matrix multiplies a world matrix by an inverse bind
/// matrix, and skinning multiplies that by positions and sums four influences; with both
/// factors within 1e12 that stays about 1e14 below `f32::MAX` (3.4e38), where a file with
/// 3e38 in an inverse bind matrix gave infinite joint matrices and NaN vertices. Rest
/// poses whose composed world or joint matrices still overflow are refused too.
pub const MAX_TRANSFORM_MAGNITUDE: f32 = 1e12;

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            scene: None,
            max_decoded_bytes: 1 << 30,
            max_texture_dimension: DEFAULT_MAX_TEXTURE_DIMENSION,
            keep_raw: false,
        }
    }
}

/// Imports a `.gltf` or `.glb` file (told apart by the GLB magic, not the extension).
/// External URIs resolve inside the file's folder only. The file, its buffers and images
/// must be regular files (a named pipe or device is an error, never a wait).
///
/// # Errors
/// Any I/O failure or invalid content, as an [`ImportError`] naming the file, the JSON
/// pointer and the problem.
pub fn import(path: &Path, options: &ImportOptions) -> Result<Asset, ImportError> {
    // A FIFO or device is refused before it is opened, the size before it is read.
    let bytes =
        puppetry_io::read_limited(path, options.max_decoded_bytes).map_err(|e| ImportError {
            file: path.to_path_buf(),
            pointer: String::new(),
            kind: buffers::read_error(e, 0),
        })?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if glb::is_glb(&bytes) {
        // Buffer 0 borrows the BIN chunk, so the bytes stay.
        return import_slice(&bytes, Some(&base), path, options);
    }
    // A .gltf's bytes are dead once parsed (its buffers are data: URIs or files): free
    // them before the document is built (99 MB of a 1M-node file).
    let attach = |f: Fail| ImportError {
        file: path.to_path_buf(),
        pointer: f.pointer,
        kind: f.kind,
    };
    let (doc, _) = parse(&bytes).map_err(attach)?;
    drop(bytes);
    let mut budget = Budget {
        used: 0,
        limit: options.max_decoded_bytes,
    };
    build(doc, None, Some(&base), path, options, &mut budget).map_err(attach)
}

/// Imports glTF JSON or GLB bytes. `base_dir` is the folder external URIs resolve in
/// (`None`: only embedded and `data:` buffers are allowed); `source_name` names the file
/// in errors and in [`Asset::source`].
///
/// # Errors
/// Invalid content, as an [`ImportError`] naming `source_name`, the JSON pointer and the
/// problem.
pub fn import_slice(
    bytes: &[u8],
    base_dir: Option<&Path>,
    source_name: &Path,
    options: &ImportOptions,
) -> Result<Asset, ImportError> {
    let mut budget = Budget {
        used: 0,
        limit: options.max_decoded_bytes,
    };
    run(bytes, base_dir, source_name, options, &mut budget).map_err(|f| ImportError {
        file: source_name.to_path_buf(),
        pointer: f.pointer,
        kind: f.kind,
    })
}

/// An error before the file name is attached.
struct Fail {
    pointer: String,
    kind: K,
}

type R<T> = Result<T, Fail>;

fn fail(pointer: impl Into<String>, kind: K) -> Fail {
    Fail {
        pointer: pointer.into(),
        kind,
    }
}

fn invalid(pointer: impl Into<String>, msg: impl Into<String>) -> Fail {
    fail(pointer, K::Invalid(msg.into()))
}

fn bounds(pointer: impl Into<String>, msg: impl Into<String>) -> Fail {
    fail(pointer, K::Bounds(msg.into()))
}

fn check_index(
    pointer: impl Into<String>,
    what: &'static str,
    index: usize,
    count: usize,
) -> R<usize> {
    if index < count {
        Ok(index)
    } else {
        Err(fail(pointer, K::Index { what, index, count }))
    }
}

fn finite(pointer: &str, what: &str, values: &[f32]) -> R<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(fail(
            pointer,
            K::NotFinite(format!(
                "{what}: value {i} ({})",
                values.get(i).copied().unwrap_or(0.0)
            )),
        )),
    }
}

/// [`finite`], and no value larger in magnitude than [`MAX_TRANSFORM_MAGNITUDE`] (for
/// transforms, inverse bind matrices and translation/scale keys).
fn bounded(pointer: &str, what: &str, values: &[f32]) -> R<()> {
    finite(pointer, what, values)?;
    match values
        .iter()
        .position(|v| v.abs() > MAX_TRANSFORM_MAGNITUDE)
    {
        None => Ok(()),
        Some(index) => Err(fail(
            pointer,
            K::Magnitude {
                what: what.to_owned(),
                index,
                value: values.get(index).copied().unwrap_or(0.0),
                limit: MAX_TRANSFORM_MAGNITUDE,
            },
        )),
    }
}

struct Budget {
    used: u64,
    limit: u64,
}

impl Budget {
    fn take(&mut self, bytes: u64, pointer: &str) -> R<()> {
        let requested = self.used.saturating_add(bytes);
        if requested > self.limit {
            return Err(fail(
                pointer,
                K::TooLarge {
                    requested,
                    limit: self.limit,
                },
            ));
        }
        self.used = requested;
        Ok(())
    }

    fn remaining(&self) -> u64 {
        self.limit.saturating_sub(self.used)
    }
}

struct Ctx<'a> {
    doc: &'a json::Root,
    buffers: buffers::BufferData<'a>,
    budget: &'a mut Budget,
    base_dir: Option<&'a Path>,
    options: &'a ImportOptions,
    warnings: Warnings,
    /// Filled with [`ImportOptions::keep_raw`].
    raw: Option<RawData>,
    /// The current primitive's Draco-decoded accessors (index → bytes in the accessor's
    /// component type, tightly packed), read by accessors without a bufferView.
    decoded: std::collections::HashMap<usize, Vec<u8>>,
    /// Every Draco-compressed primitive read, for [`Asset::draco_primitives`].
    draco: Vec<draco::DracoPrimitive>,
}

fn run(
    bytes: &[u8],
    base_dir: Option<&Path>,
    source_name: &Path,
    options: &ImportOptions,
    budget: &mut Budget,
) -> R<Asset> {
    let (doc, bin) = parse(bytes)?;
    build(doc, bin, base_dir, source_name, options, budget)
}

/// Splits a GLB (or checks JSON), parses the document and checks its version and
/// required extensions. Returns the GLB BIN chunk, if any.
fn parse(bytes: &[u8]) -> R<(json::Root, Option<&[u8]>)> {
    let (json_bytes, bin) = if glb::is_glb(bytes) {
        glb::split(bytes).map_err(|(p, m)| fail(p, K::Glb(m)))?
    } else {
        let first = bytes
            .strip_prefix(b"\xEF\xBB\xBF")
            .unwrap_or(bytes)
            .iter()
            .find(|b| !b.is_ascii_whitespace());
        if first != Some(&b'{') {
            return Err(fail(
                "",
                K::NotGltf {
                    start: bytes.iter().take(4).copied().collect(),
                },
            ));
        }
        (bytes, None)
    };
    let doc = json::parse(json_bytes).map_err(|(p, m)| fail(p, K::Json(m)))?;
    if !doc.asset.version.starts_with("2.") {
        return Err(fail(
            "/asset/version",
            K::Version {
                version: doc.asset.version.clone(),
            },
        ));
    }
    for (i, ext) in doc.extensions_required.iter().enumerate() {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(fail(
                format!("/extensionsRequired/{i}"),
                K::UnsupportedExtension { name: ext.clone() },
            ));
        }
    }
    Ok((doc, bin))
}

/// The document to an [`Asset`]: buffers, scene, meshes, skins, images, materials, clips.
fn build(
    doc: json::Root,
    bin: Option<&[u8]>,
    base_dir: Option<&Path>,
    source_name: &Path,
    options: &ImportOptions,
    budget: &mut Budget,
) -> R<Asset> {
    let mut ctx = Ctx {
        doc: &doc,
        buffers: buffers::BufferData::default(),
        budget,
        base_dir,
        options,
        warnings: Warnings::new(source_name),
        raw: options.keep_raw.then(RawData::default),
        decoded: std::collections::HashMap::new(),
        draco: Vec::new(),
    };
    for (i, ext) in doc.extensions_used.iter().enumerate() {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            ctx.warnings.push(
                WarningCode::ExtensionNotSupported,
                format!("/extensionsUsed/{i}"),
                format!("optional extension {ext} is not supported; what it adds is ignored"),
            );
        }
    }
    ctx.load_buffers(bin)?;
    ctx.check_views()?;

    let graph = scene_graph(&doc, options, &mut ctx.warnings)?;
    let mut meshes = Vec::with_capacity(doc.meshes.len());
    for i in 0..doc.meshes.len() {
        meshes.push(ctx.mesh(i)?);
    }
    let (instances, skin_used) = instances(&doc, &graph.node_of_joint, &meshes)?;
    let mut skins = Vec::with_capacity(doc.skins.len());
    for s in 0..doc.skins.len() {
        let used = skin_used.get(s).copied().unwrap_or(false);
        skins.push(ctx.skin(s, used, &graph)?);
    }
    check_skinned_influences(&instances, &meshes, &skins, options.keep_raw)?;
    check_rest_pose(&graph.skeleton, &graph.node_of_joint, &skins)?;
    let images = (0..doc.images.len())
        .map(|i| ctx.image(i))
        .collect::<R<Vec<_>>>()?;
    let textures = doc
        .textures
        .iter()
        .enumerate()
        .map(|(i, t)| texture(&doc, i, t, images.len()))
        .collect::<R<Vec<_>>>()?;
    let materials = doc
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| material(i, m, textures.len(), &mut ctx.warnings))
        .collect::<R<Vec<_>>>()?;
    let lights = lights::lights(&doc, &mut ctx.warnings)?;
    let light_instances =
        lights::light_instances(&doc, &graph.node_of_joint, lights.len(), &mut ctx.warnings)?;
    let (variants, variant_mappings) = lights::variants(&doc, materials.len())?;
    let mut clips = Vec::with_capacity(doc.animations.len());
    let mut pointer_cx = animations::PointerContext {
        materials: &materials,
        lights: &lights,
        animation: crate::PropertyAnimation::default(),
    };
    for a in 0..doc.animations.len() {
        clips.push(ctx.animation(a, &graph.joint_of_node, &meshes, &mut pointer_cx)?);
    }
    let property_animation = animations::finish(pointer_cx.animation, &doc);
    let SceneGraph {
        index: scene_index,
        skeleton,
        node_of_joint,
        joint_of_node,
    } = graph;
    let Ctx {
        warnings,
        raw,
        buffers,
        draco,
        ..
    } = ctx;
    let compressed = buffers.compressed;
    let raw = raw.map(|mut raw| {
        raw.primitives = doc
            .meshes
            .iter()
            .map(|m| m.primitives.iter().map(raw_primitive).collect())
            .collect();
        raw.inverse_bind_accessors = doc.skins.iter().map(|s| s.inverse_bind_matrices).collect();
        raw
    });
    // Moved, not cloned: the document is not needed any more.
    let json::Root {
        scenes,
        nodes,
        extensions_used,
        extensions_required,
        ..
    } = doc;
    Ok(Asset {
        source: source_name.to_path_buf(),
        scene: scene_index.unwrap_or(0),
        scenes: scenes
            .into_iter()
            .map(|s| SceneInfo {
                name: s.name,
                roots: s.nodes,
            })
            .collect(),
        skeleton,
        node_of_joint,
        joint_of_node,
        node_names: nodes.into_iter().map(|n| n.name).collect(),
        skins,
        meshes,
        instances,
        materials,
        textures,
        images,
        clips,
        property_animation,
        lights,
        light_instances,
        variants,
        variant_mappings,
        extensions_used,
        extensions_required,
        compressed_views: compressed,
        draco_primitives: draco,
        warnings: warnings.into_vec(),
        raw,
    })
}

/// The accessors of a primitive's `JOINTS_n` / `WEIGHTS_n` sets, by set (the sets were
/// checked to pair up and run 0, 1, 2, ... when the primitive was read).
fn raw_primitive(p: &json::Primitive) -> RawPrimitive {
    let set = |prefix: &str| -> Vec<usize> {
        (0..)
            .map_while(|n| p.attributes.get(&format!("{prefix}{n}")).copied())
            .collect()
    };
    RawPrimitive {
        joints: set("JOINTS_"),
        weights: set("WEIGHTS_"),
    }
}
