//! The wgpu renderer of puppetry: device choice, GPU skinning, PBR shading, overlays, and
//! offscreen and surface targets.
//!
//! ```text
//!  Gpu::new(&AdapterChoice)                       device on a GPU, else lavapipe, else GL
//!  Renderer::new(&gpu, &RendererOptions)          pipelines for one format + MSAA count
//!  renderer.upload(&asset) -> GpuModel            buffers, textures (mipmapped), bind groups
//!  per frame:
//!    Pose { joint_world, morph_weights }          world matrix per skeleton joint (FK output)
//!    FrameSettings { camera, bounds, background, floor, shadows, exposure, tone_mapping,
//!                    shading, weight_joint, overlay }
//!    renderer.render(&mut model, &pose, &settings, &OffscreenTarget) -> RgbaImage
//!      or renderer.encode(&mut encoder, .., &surface_view, w, h)   (window surfaces)
//!  write_png(path, &image, &gpu.info, &[("puppetry:time", "0.5")])  adapter in tEXt chunks
//! ```
//!
//! Frame order: skinning (compute: morphs, then linear blend skinning into world-space
//! vertex buffers) → key-light shadow map → opaque and masked draws → floor → blended draws
//! back to front → overlay where hidden (faded) → overlay where visible → MSAA resolve.
//!
//! Auto-framing: [`pose_bounds`] gives the world bounds of a posed model (CPU reference
//! skinning); union them over a clip's frames and pass them to [`Camera::framing`] and
//! [`FrameSettings::bounds`].
#![warn(missing_docs)]

mod bounds;
pub mod camera;
pub mod device;
pub mod environment;
pub mod gpu_types;
mod legend;
mod lights;
mod mesh_lines;
mod model;
pub mod overlay;
mod pass;
pub mod png_io;
mod renderer;
pub mod shaders;
mod shading;
mod skinning;
pub mod target;
mod texture;

pub use bounds::pose_bounds;
pub use camera::{Aabb, Camera, CameraPreset, Projection};
pub use device::{AdapterChoice, AdapterInfo, DeviceError, Gpu};
pub use environment::{EnvironmentError, EquirectImage};
pub use legend::stamp_label;
pub use lights::{LightRig, MAX_LIGHTS};
pub use model::{GpuModel, Pose, PoseError, UploadError, generate_tangents};
pub use overlay::{IkChainOverlay, Overlay, OverlayLayers};
pub use png_io::{PngError, PngImage, decode_png, encode_png, read_png, write_png};
pub use renderer::{
    Background, BackgroundParseError, FrameSettings, RenderError, Renderer, RendererOptions,
    auto_shadow_map_size, default_pipeline_cache_dir,
};
pub use shading::{
    INFLUENCE_COLORS, ShadingView, ToneMapping, WEIGHT_ERROR_COLOR, WEIGHT_OK_COLOR, WEIGHT_STOPS,
    WEIGHT_SUM_TOLERANCE, influence_color, weight_color,
};
pub use target::{Attachments, OFFSCREEN_FORMAT, OffscreenTarget, RgbaImage, TargetError};
pub use texture::mip_level_count;
pub use wgpu;
