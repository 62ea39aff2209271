//! From a [`RenderSpec`] and an evaluated [`Frame`] to the renderer's inputs: the renderer
//! options, the per-instance morph weights, the frame settings and the times the animated
//! bounds are taken at. One mapping for every front end that draws a frame with a renderer
//! of its own (the viewer draws into its window's texture on its own device) and for
//! [`crate::RenderSession`].
//!
//! ```text
//!  RenderSpec ─▶ renderer_options ─▶ Renderer::new
//!  Frame ─▶ morph_weights ─┐   Frame ─▶ set_frame_properties (animated materials, lights)
//!  RenderSpec + camera + bounds + chains + DOF axes ─▶ frame_settings ─▶ Renderer::encode / render
//!  extra times + clip duration | script ─▶ bound_times ─▶ frame_bounds at each ─▶ union
//! ```

use crate::model::{Frame, Model};
use crate::spec::RenderSpec;
use glam::Vec3;
use puppetry_render::{
    Aabb, Camera, FrameSettings, GpuModel, IkChainOverlay, Overlay, PoseError, RendererOptions,
};
use puppetry_rig::JointIndex;

/// Renderer options for `render`: its multisampling, the defaults otherwise (offscreen
/// format, no pipeline cache).
#[must_use]
pub fn renderer_options(render: &RenderSpec) -> RendererOptions {
    RendererOptions {
        sample_count: render.msaa.samples(),
        ..RendererOptions::default()
    }
}

/// Morph weights per mesh instance (index into `Asset::instances`), as
/// [`puppetry_render::Pose::morph_weights`] wants them, from a frame's weights per joint.
#[must_use]
pub fn morph_weights(model: &Model, frame: &Frame) -> Vec<Vec<f32>> {
    model
        .asset
        .instances
        .iter()
        .map(|i| {
            frame
                .weights
                .get(i.joint.get())
                .cloned()
                .unwrap_or_default()
        })
        .collect()
}

/// The frame settings of `render` with a placed camera over `bounds` (the animated bounds:
/// they place the floor and fit the shadow), drawing `chains` (IK chains and their
/// targets) and `dof_axes` (see [`crate::dof_axes`]) when the overlay asks for them.
#[must_use]
pub fn frame_settings<'a>(
    render: &RenderSpec,
    camera: Camera,
    bounds: Aabb,
    chains: &'a [IkChainOverlay],
    dof_axes: &'a [(JointIndex, Vec3)],
) -> FrameSettings<'a> {
    let mut settings = FrameSettings::new(camera, bounds);
    settings.background = render.background();
    settings.floor = render.floor.0;
    settings.exposure = render.exposure.0;
    settings.lights = render.lights.0;
    settings.environment_intensity = render.environment_intensity;
    settings.environment_rotation = render.environment_rotation.to_radians();
    settings.tone_mapping = render.tone_mapping.0;
    settings.shading = render.shading.view;
    settings.overlay = Overlay {
        layers: render.overlay.0,
        chains,
        dof_axes,
        ..Overlay::default()
    };
    settings
}

/// What `--lights scene` (suite `lights = "scene"`) on a model without
/// `KHR_lights_punctual` lights in its scene means, for the front ends to show: it renders
/// with the ambient term only, as `none` would. `None` for every other case.
#[must_use]
pub fn lights_note(render: &RenderSpec, model: &Model) -> Option<String> {
    (render.lights.0 == puppetry_render::LightRig::Scene && model.asset.light_instances.is_empty())
        .then(|| {
            format!(
                "{}: lights scene: the file places no KHR_lights_punctual lights; \
                 only the ambient light remains (as with lights none)",
                model.asset.source.display()
            )
        })
}

/// The times the animated bounds are taken at: `extra` (the times that will be shown),
/// then 16 samples over the clip (`duration · i / 15`) or, for a script, over its first
/// second or up to the last of `extra`, whichever is longer; a still pose (no clip, no
/// script) adds time 0.
#[must_use]
pub fn bound_times(extra: &[f32], scripted: bool, clip_duration: Option<f32>) -> Vec<f32> {
    let mut times = extra.to_vec();
    if scripted {
        let end = extra.iter().copied().fold(0.0f32, f32::max).max(1.0);
        times.extend((0..16).map(|i| end * i as f32 / 15.0));
    } else if let Some(d) = clip_duration {
        times.extend((0..16).map(|i| d * i as f32 / 15.0));
    } else {
        times.push(0.0);
    }
    times
}

/// Hands a frame's `KHR_animation_pointer` values to the uploaded model: its materials
/// ([`Model::frame_materials`]) and punctual lights ([`Model::frame_lights`]); the file's
/// own where the frame animates none.
///
/// # Errors
/// A material list that does not fit the upload ([`PoseError`]).
pub fn set_frame_properties(
    gpu_model: &mut GpuModel,
    model: &Model,
    frame: &Frame,
) -> Result<(), PoseError> {
    gpu_model.set_materials(&model.frame_materials(frame))?;
    gpu_model.set_lights(&model.frame_lights(frame));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bound_times_sample_the_clip_the_script_or_the_still_pose() {
        let clip = bound_times(&[0.5], false, Some(1.5));
        assert_eq!(clip.len(), 17);
        assert_eq!((clip[0], clip[1], clip[16]), (0.5, 0.0, 1.5));
        let script = bound_times(&[2.0], true, Some(1.5));
        assert_eq!((script.len(), script[16]), (17, 2.0));
        assert_eq!(bound_times(&[0.25], true, None)[16], 1.0);
        assert_eq!(bound_times(&[0.25], false, None), [0.25, 0.0]);
    }
}
