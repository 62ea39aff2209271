//! Rendering a model headless: one [`RenderSession`] per model and settings, any number of
//! frames. Shared by `puppetry render`, `puppetry test` and the viewer's screenshot.
//!
//! ```text
//!  Model + PoseSpec + RenderSpec ─▶ RenderSession::new ─▶ (adapter, renderer, GPU model,
//!                                                          animated bounds, camera)
//!                           time ─▶ RenderSession::render(t) ─▶ evaluate (clip or script)
//!                                                          ─▶ IK ─▶ GPU ─▶ RgbaImage
//! ```

use crate::model::{Frame, Model, ModelError};
use crate::spec::{PoseSpec, RenderSpec};
use glam::Vec3;
use puppetry_ik as ik;
use puppetry_render::{
    AdapterInfo, Camera, Gpu, GpuModel, IkChainOverlay, OffscreenTarget, Pose, Renderer, RgbaImage,
};
use puppetry_rig::{self as rig, JointKind, skinning::SkinningMethod};
use thiserror::Error;

pub use puppetry_render::Aabb;

/// Why a render could not be set up or made.
#[derive(Debug, Error)]
pub enum RenderSessionError {
    /// The model, its clip or its IK requests are bad.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// No adapter, or the device could not be created.
    #[error(transparent)]
    Device(#[from] puppetry_render::DeviceError),
    /// The renderer could not be created or the target made.
    #[error(transparent)]
    Target(#[from] puppetry_render::TargetError),
    /// The model could not be put on the GPU.
    #[error("{file}: {source}")]
    Upload {
        /// The model file.
        file: String,
        /// What went wrong.
        source: puppetry_render::UploadError,
    },
    /// The frame could not be drawn.
    #[error(transparent)]
    Render(#[from] puppetry_render::RenderError),
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
    /// The environment (`--environment FILE.hdr`) could not be read.
    #[error(transparent)]
    Environment(#[from] puppetry_render::EnvironmentError),
}

impl RenderSessionError {
    /// True for errors caused by the input (model, spec), false for GPU failures.
    #[must_use]
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::Model(_) | Self::Settings(_) | Self::Upload { .. } | Self::Environment(_)
        )
    }
}

/// The pose of a model over time from a [`PoseSpec`]: a clip (clamped) plus IK, or a script.
/// The CPU half of a [`RenderSession`], usable without a GPU (`pose`, bounds).
pub struct Animator {
    /// The model.
    pub model: Model,
    clip: Option<usize>,
    problems: Vec<ik::IkProblem>,
    script: Option<puppetry_script::ScriptedCharacter>,
    /// The chains of the last frame, with their targets (request or script).
    chains: Vec<IkChainOverlay>,
    /// How the bounds skin the mesh (`--skinning`).
    skinning: SkinningMethod,
}

impl Animator {
    /// Resolves the clip, IK chains and script of `pose` on `model`.
    ///
    /// # Errors
    /// A clip the model lacks, chains that do not fit it, a bad script, a spec that breaks
    /// [`PoseSpec::validate`].
    pub fn new(mut model: Model, pose: &PoseSpec) -> Result<Self, ModelError> {
        pose.validate().map_err(ModelError::Spec)?;
        let clip = model.pose_clip(pose)?;
        let problems = model.ik_problems(pose)?;
        let mut script = pose
            .script
            .as_deref()
            .map(|p| model.script_character(p))
            .transpose()?;
        if let Some(character) = script.as_mut() {
            // --ik-tolerance / --ik-iterations reach the script's chains too (a chain's own
            // settings in the script win).
            character.set_ik_defaults(pose.ik_tolerance, pose.ik_iterations)?;
        }
        let skeleton = &model.asset.skeleton;
        let chains = problems
            .iter()
            .filter_map(|p| {
                Some(IkChainOverlay {
                    joints: skeleton.path(p.chain.root, p.chain.effector)?,
                    target: p.target.position?,
                })
            })
            .collect();
        Ok(Self {
            model,
            clip,
            problems,
            script,
            chains,
            skinning: pose.skinning.0,
        })
    }

    /// The clip being played, as an index.
    #[must_use]
    pub fn clip(&self) -> Option<usize> {
        self.clip
    }

    /// True when a script drives the pose.
    #[must_use]
    pub fn is_scripted(&self) -> bool {
        self.script.is_some()
    }

    /// The IK chains of the last evaluated frame and their targets (the requests', or the
    /// script's chains as the script set them).
    #[must_use]
    pub fn chains(&self) -> &[IkChainOverlay] {
        &self.chains
    }

    /// The pose at `time`: the clip sampled (clamped), then IK; or the script's frame.
    ///
    /// # Errors
    /// A non-finite time, a script error or an IK failure.
    pub fn frame_at(&mut self, time: f32) -> Result<(Frame, Vec<ik::SolveReport>), ModelError> {
        if let Some(character) = self.script.as_mut() {
            let (frame, chains) = self.model.evaluate_script(character, time)?;
            let skeleton = &self.model.asset.skeleton;
            self.chains = chains
                .iter()
                .filter_map(|c| {
                    Some(IkChainOverlay {
                        joints: skeleton.path(c.root, c.effector)?,
                        target: c.target?,
                    })
                })
                .collect();
            let reports = chains.into_iter().filter_map(|c| c.report).collect();
            return Ok((frame, reports));
        }
        let mut frame = self.model.evaluate(self.clip, time)?;
        let reports = if self.problems.is_empty() {
            Vec::new()
        } else {
            self.model.solve_ik(&mut frame, &self.problems)?
        };
        Ok((frame, reports))
    }

    /// World-space bounds over `times` (besides 16 samples of the clip or, for a script, of
    /// its first second or up to the last given time), never empty.
    ///
    /// # Errors
    /// As [`Animator::frame_at`].
    pub fn animated_bounds(&mut self, extra_times: &[f32]) -> Result<Aabb, ModelError> {
        let times = crate::picture::bound_times(
            extra_times,
            self.script.is_some(),
            self.clip.map(|c| self.model.asset.clips[c].duration),
        );
        let mut b = Aabb::EMPTY;
        for t in times {
            let (frame, _) = self.frame_at(t)?;
            b = b.union(frame_bounds(&self.model, &frame, self.skinning)?);
        }
        Ok(b.or_unit())
    }
}

/// A model on the GPU with fixed settings, ready to render frames.
pub struct RenderSession {
    gpu: Gpu,
    renderer: Renderer,
    gpu_model: GpuModel,
    target: OffscreenTarget,
    /// The model and its pose over time.
    pub animator: Animator,
    render: RenderSpec,
    bounds: Aabb,
    camera: Camera,
    dof_axes: Vec<(rig::JointIndex, Vec3)>,
    /// The joint of `--shading weights=JOINT`, resolved.
    weight_joint: Option<rig::JointIndex>,
}

/// World-space bounds of a posed frame: every mesh vertex after morphing and skinning with
/// `skinning` (the method the picture uses, so dual-quaternion frames are bounded by their
/// own vertices), or the joints when the model has no mesh.
///
/// # Errors
/// Skinning that overflows ([`ModelError::NonFinite`]).
pub fn frame_bounds(
    model: &Model,
    frame: &Frame,
    skinning: SkinningMethod,
) -> Result<Aabb, ModelError> {
    let mut b = Aabb::EMPTY;
    for (i, inst) in model.asset.instances.iter().enumerate() {
        for p in 0..model.asset.meshes[inst.mesh].primitives.len() {
            for v in model.posed_positions_with(frame, i, p, skinning)? {
                b.add_point(v);
            }
        }
    }
    if b.is_empty() {
        for m in &frame.world {
            b.add_point(m.w_axis.truncate());
        }
    }
    Ok(b)
}

impl RenderSession {
    /// Chooses the adapter, uploads the model, computes the animated bounds (see
    /// [`Animator::animated_bounds`]; `bound_times` are the times that will be rendered)
    /// and places the camera.
    ///
    /// # Errors
    /// A bad clip, IK request or spec, no adapter, a model the GPU cannot take.
    pub fn new(
        model: Model,
        pose: &PoseSpec,
        render: &RenderSpec,
        bound_times: &[f32],
    ) -> Result<Self, RenderSessionError> {
        render.validate().map_err(RenderSessionError::Settings)?;
        if let Some(note) = crate::picture::lights_note(render, &model) {
            log::warn!("{note}");
        }
        let mut model = model;
        model.apply_variant(render.variant.as_deref())?;
        let weight_joint = model.shading_joint(&render.shading)?;
        let mut animator = Animator::new(model, pose)?;
        // Read before the device starts: a bad file is an input error, reported first.
        let environment = render.environment.image()?;
        let gpu = Gpu::new(&render.adapter.0)?;
        // No on-disk pipeline cache: lavapipe gains nothing measurable from it (first PNG
        // in ~0.4 s without), and concurrent test processes sharing one cache file are a
        // risk not worth taking.
        let mut renderer = Renderer::new(&gpu, &crate::picture::renderer_options(render))?;
        if environment.is_some() {
            renderer.set_environment(environment.as_ref());
        }
        let mut gpu_model = renderer.upload(&animator.model.asset).map_err(|source| {
            RenderSessionError::Upload {
                file: animator.model.asset.source.display().to_string(),
                source,
            }
        })?;
        gpu_model.set_skinning(pose.skinning.0);
        let target =
            OffscreenTarget::new(renderer.device(), render.size.width, render.size.height)?;
        let bounds = animator.animated_bounds(bound_times)?;
        let camera = render.camera_for(bounds);
        let dof_axes = dof_axes(&animator.model.constraints);
        Ok(Self {
            gpu,
            renderer,
            gpu_model,
            target,
            animator,
            render: render.clone(),
            bounds,
            camera,
            dof_axes,
            weight_joint,
        })
    }

    /// The model being rendered.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.animator.model
    }

    /// Renders the frame at `time`.
    ///
    /// # Errors
    /// A bad time, an IK failure, a GPU failure.
    pub fn render(
        &mut self,
        time: f32,
    ) -> Result<(RgbaImage, Vec<ik::SolveReport>), RenderSessionError> {
        let (frame, reports) = self.animator.frame_at(time)?;
        let image = self.render_frame(&frame)?;
        Ok((image, reports))
    }

    /// Renders an evaluated frame, with the chains of the animator's last frame.
    ///
    /// # Errors
    /// A GPU failure or a frame that does not fit the model.
    pub fn render_frame(&mut self, frame: &Frame) -> Result<RgbaImage, RenderSessionError> {
        let morph = crate::picture::morph_weights(&self.animator.model, frame);
        let mut settings = crate::picture::frame_settings(
            &self.render,
            self.camera,
            self.bounds,
            self.animator.chains(),
            &self.dof_axes,
        );
        settings.weight_joint = self.weight_joint;
        let pose = Pose {
            joint_world: &frame.world,
            morph_weights: &morph,
        };
        crate::picture::set_frame_properties(&mut self.gpu_model, &self.animator.model, frame)
            .map_err(puppetry_render::RenderError::from)?;
        let image = self
            .renderer
            .render(&mut self.gpu_model, &pose, &settings, &self.target)?;
        Ok(image)
    }

    /// The adapter rendering.
    #[must_use]
    pub fn adapter_info(&self) -> &AdapterInfo {
        &self.gpu.info
    }

    /// The animated bounds the camera and floor use.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Frames the camera, floor and shadow on `bounds` instead of the model's own animated
    /// bounds (the camera as [`RenderSpec::camera_for`] places it): for pictures that must
    /// share one framing, such as `render --compare`'s panels.
    pub fn set_bounds(&mut self, bounds: Aabb) {
        self.bounds = bounds;
        self.camera = self.render.camera_for(bounds);
    }

    /// The camera in use.
    #[must_use]
    pub fn camera(&self) -> Camera {
        self.camera
    }

    /// The clip being played, as an index.
    #[must_use]
    pub fn clip(&self) -> Option<usize> {
        self.animator.clip()
    }

    /// Saves the renderer's pipeline cache (so the next process starts faster).
    ///
    /// # Errors
    /// The cache file could not be written.
    pub fn save_pipeline_cache(&self) -> std::io::Result<bool> {
        self.renderer.save_pipeline_cache()
    }
}

/// DOF axes to draw for the rig's joint kinds (joint-local): a hinge's or slider's axis, a
/// universal joint's two axes.
#[must_use]
pub fn dof_axes(constraints: &[JointKind]) -> Vec<(rig::JointIndex, Vec3)> {
    let mut out = Vec::new();
    for (j, kind) in constraints.iter().enumerate() {
        let joint = rig::JointIndex(j as u32);
        match *kind {
            JointKind::Hinge { axis, .. } | JointKind::Prismatic { axis, .. } => {
                out.push((joint, axis));
            }
            JointKind::Universal { axes, .. } => {
                out.push((joint, axes[0]));
                out.push((joint, axes[1]));
            }
            _ => {}
        }
    }
    out
}
