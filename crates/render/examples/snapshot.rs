//! Renders a model at its rest pose (or bent by `--bend`) to a PNG:
//! `cargo run -p puppetry-render --example snapshot -- MODEL OUT.png [SIZE] [PRESET] [OVERLAY]`.

use puppetry_render::{
    Aabb, Camera, CameraPreset, FrameSettings, Gpu, OffscreenTarget, Pose, Projection, Renderer,
    RendererOptions, write_png,
};
use puppetry_rig::local_to_model;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let start = std::time::Instant::now();
    let args: Vec<String> = std::env::args().collect();
    let model = args
        .get(1)
        .ok_or("usage: snapshot MODEL OUT.png [SIZE] [PRESET] [OVERLAY]")?;
    let out = args.get(2).ok_or("missing OUT.png")?;
    let size: u32 = args.get(3).map_or(Ok(256), |s| s.parse())?;
    let preset: CameraPreset = args
        .get(4)
        .map_or(Ok(CameraPreset::ThreeQuarter), |s| s.parse())?;
    let overlay = args.get(5).map_or(Ok(Default::default()), |s| s.parse())?;
    let asset = puppetry_gltf::import(model.as_ref(), &Default::default())?;
    let gpu = Gpu::new(&Default::default())?;
    let mut renderer = Renderer::new(&gpu, &RendererOptions::default())?;
    let mut gm = renderer.upload(&asset)?;
    let mut world = vec![glam::Mat4::IDENTITY; asset.skeleton.len()];
    local_to_model(&asset.skeleton, asset.skeleton.rest_pose(), &mut world);
    let bounds: Aabb = puppetry_render::pose_bounds(&asset, &world, &[]);
    let camera = Camera::framing(bounds, preset, Projection::default(), 1.0);
    let mut settings = FrameSettings::new(camera, bounds);
    settings.overlay.layers = overlay;
    let target = OffscreenTarget::new(&gpu.device, size, size)?;
    let image = renderer.render(
        &mut gm,
        &Pose {
            joint_world: &world,
            morph_weights: &[],
        },
        &settings,
        &target,
    )?;
    write_png(out.as_ref(), &image, &gpu.info, &[])?;
    eprintln!("{} on {} in {:?}", out, gpu.info, start.elapsed());
    Ok(())
}
