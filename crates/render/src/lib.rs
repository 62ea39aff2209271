//! The wgpu renderer of puppetry: device choice, GPU skinning, PBR shading, overlays, and
//! offscreen and surface targets.
#![warn(missing_docs)]

pub mod device;
pub mod gpu_types;
mod model;
pub mod shaders;
mod skinning;
pub mod target;
mod texture;

pub use device::{AdapterChoice, AdapterInfo, DeviceError, Gpu};
pub use model::{GpuModel, Pose, PoseError, UploadError, generate_tangents};
pub use target::{Attachments, OffscreenTarget, RgbaImage, TargetError};
pub use texture::mip_level_count;
pub use wgpu;
