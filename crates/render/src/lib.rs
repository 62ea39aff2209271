//! The wgpu renderer of puppetry: device choice, GPU skinning, PBR shading, overlays, and
//! offscreen and surface targets.
#![warn(missing_docs)]

mod bounds;
pub mod camera;
pub mod device;
pub mod gpu_types;
mod model;
pub mod overlay;
pub mod png_io;
mod renderer;
pub mod shaders;
mod skinning;
pub mod target;
mod texture;

pub use bounds::pose_bounds;
pub use camera::{Aabb, Camera, CameraPreset, Projection};
pub use device::{AdapterChoice, AdapterInfo, DeviceError, Gpu};
pub use model::{GpuModel, Pose, PoseError, UploadError, generate_tangents};
pub use overlay::{IkChainOverlay, Overlay, OverlayLayers};
pub use png_io::{PngError, PngImage, decode_png, encode_png, read_png, write_png};
pub use renderer::{
    Background, FrameSettings, RenderError, Renderer, RendererOptions, default_pipeline_cache_dir,
};
pub use target::{Attachments, OffscreenTarget, RgbaImage, TargetError};
pub use texture::mip_level_count;
pub use wgpu;
