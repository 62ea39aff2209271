//! glTF 2.0 import (and export) between files and puppetry's plain data.
//!
//! ```text
//!  .gltf / .glb ──import──▶ Asset { Skeleton (every node of the scene), skins, meshes,
//!                                   materials, textures, images, clips, lights,
//!                                   material variants }
//!  Asset + clips ──export_glb──▶ .glb bytes
//! ```
//!
//! Import treats every file as hostile: URIs resolve only inside the model's folder, every
//! count and offset is checked against the bytes really present before allocating, and
//! every failure is an [`ImportError`] naming the file, the JSON pointer and the problem.
//! What the spec forbids but the importer tolerates becomes an [`ImportWarning`] in
//! [`Asset::warnings`].
#![warn(missing_docs)]

mod accessor;
mod asset;
mod error;
mod export;
mod glb;
pub use glb::join as glb_join;
mod import;
mod json;
pub mod meshopt;
mod property;
mod uri;
mod warning;

pub use asset::*;
pub use error::{ExportError, ImportError, ImportErrorKind};
pub use export::export_glb;
pub use import::{
    DEFAULT_MAX_TEXTURE_DIMENSION, ImportOptions, MAX_LIGHTS, MAX_SCENE_LIGHTS,
    MAX_TRANSFORM_MAGNITUDE, MAX_VARIANTS, SUPPORTED_EXTENSIONS, import, import_slice,
};
pub use property::{
    AnimatedProperty, LayerField, LightField, MAX_POINTER_LEN, MaterialField, PointerChannel,
    PointerUse, PropertyAnimation, PropertyTarget, TextureSlot,
};
pub use warning::{ImportWarning, WarningCode};
