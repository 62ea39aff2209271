//! Rendering a model headless: one [`RenderSession`] per model and settings, any number of
//! frames. Shared by `puppetry render`, `puppetry test` and the viewer's screenshot.
//!
//! ```text
//!  RenderSpec + Model ─▶ RenderSession::new ─▶ (adapter, renderer, GPU model, animated
//!                                              bounds, camera)
//!                 time ─▶ RenderSession::render(t) ─▶ evaluate clip ─▶ IK ─▶ GPU ─▶ RgbaImage
//! ```

use crate::{ClipRef, Frame, IkSpec, Model, ModelError, ik, rig};
use glam::Vec3;
use puppetry_render::{
    AdapterChoice, AdapterInfo, Background, Camera, CameraPreset, FrameSettings, Gpu, GpuModel,
    IkChainOverlay, OffscreenTarget, Overlay, OverlayLayers, Pose, Projection, Renderer,
    RendererOptions, RgbaImage,
};
use rig::JointKind;
use thiserror::Error;

pub use puppetry_render::Aabb;

/// How to frame the model.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraSpec {
    /// Auto-framed on the animated bounds from a preset direction.
    Preset(CameraPreset),
    /// An explicit camera, world space; `look_at` defaults to the bounds' centre.
    LookAt {
        /// Eye position, metres.
        eye: Vec3,
        /// Point looked at, metres (`None`: the centre of the animated bounds).
        look_at: Option<Vec3>,
        /// Up direction.
        up: Vec3,
    },
}

/// Everything that decides a rendered image besides the model and the time.
#[derive(Clone, Debug)]
pub struct RenderSpec {
    /// Clip to play (`None`: rest pose).
    pub clip: Option<ClipRef>,
    /// Image width and height in pixels.
    pub size: (u32, u32),
    /// Camera.
    pub camera: CameraSpec,
    /// Projection: perspective fov or orthographic height.
    pub projection: Projection,
    /// Overlay layers.
    pub overlay: OverlayLayers,
    /// Background.
    pub background: Background,
    /// MSAA samples, 1 or 4.
    pub msaa: u32,
    /// Draw the floor.
    pub floor: bool,
    /// IK requests solved on every frame after sampling.
    pub ik: Vec<IkSpec>,
    /// IK solver.
    pub solver: ik::Solver,
    /// IK blend weight.
    pub ik_weight: f32,
    /// Adapter choice.
    pub adapter: AdapterChoice,
    /// Times (seconds) the animated bounds must cover besides the clip's own samples.
    pub extra_bound_times: Vec<f32>,
    /// A script moving IK targets and clip layers (replaces `clip` and `ik`).
    pub script: Option<std::path::PathBuf>,
}

impl Default for RenderSpec {
    fn default() -> Self {
        Self {
            clip: None,
            size: (512, 512),
            camera: CameraSpec::Preset(CameraPreset::ThreeQuarter),
            projection: Projection::default(),
            overlay: OverlayLayers::NONE,
            background: Background::default(),
            msaa: 1,
            floor: true,
            ik: Vec::new(),
            solver: ik::Solver::DampedLeastSquares,
            ik_weight: 1.0,
            adapter: AdapterChoice::Auto,
            extra_bound_times: Vec::new(),
            script: None,
        }
    }
}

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
}

/// A model on the GPU with fixed settings, ready to render frames.
pub struct RenderSession {
    gpu: Gpu,
    renderer: Renderer,
    gpu_model: GpuModel,
    target: OffscreenTarget,
    /// The model being rendered.
    pub model: Model,
    clip: Option<usize>,
    problems: Vec<ik::IkProblem>,
    spec: RenderSpec,
    bounds: Aabb,
    camera: Camera,
    dof_axes: Vec<(rig::JointIndex, Vec3)>,
    script: Option<puppetry_script::ScriptedCharacter>,
    last_chains: Vec<IkChainOverlay>,
}

/// World-space bounds of a posed frame: every mesh vertex after morphing and skinning, or
/// the joints when the model has no mesh.
#[must_use]
pub fn frame_bounds(model: &Model, frame: &Frame) -> Aabb {
    let mut b = Aabb::EMPTY;
    for (i, inst) in model.asset.instances.iter().enumerate() {
        for p in 0..model.asset.meshes[inst.mesh].primitives.len() {
            for v in model.posed_positions(frame, i, p) {
                b.add_point(v);
            }
        }
    }
    if b.is_empty() {
        for m in &frame.world {
            b.add_point(m.w_axis.truncate());
        }
    }
    b
}

impl RenderSession {
    /// Chooses the adapter, uploads the model, computes the animated bounds of the clip
    /// (16 samples over its duration, plus `spec.extra_bound_times`) and places the camera.
    ///
    /// # Errors
    /// A bad clip or IK request, no adapter, a model the GPU cannot take.
    pub fn new(model: Model, spec: RenderSpec) -> Result<Self, RenderSessionError> {
        let (w, h) = spec.size;
        if w == 0 || h == 0 || w > 16384 || h > 16384 {
            return Err(RenderSessionError::Settings(format!(
                "bad image size {w}x{h}"
            )));
        }
        if spec.msaa != 1 && spec.msaa != 4 {
            return Err(RenderSessionError::Settings(format!(
                "--msaa must be 1 or 4, not {}",
                spec.msaa
            )));
        }
        let clip = spec
            .clip
            .as_ref()
            .map(|c| model.clip_index(c))
            .transpose()?;
        let problems = model.ik_problems(&spec.ik, spec.solver, spec.ik_weight)?;
        let script = spec
            .script
            .as_deref()
            .map(|p| model.script_character(p))
            .transpose()?;
        let gpu = Gpu::new(&spec.adapter)?;
        // No on-disk pipeline cache: lavapipe gains nothing measurable from it (first PNG
        // in ~0.4 s without), and concurrent test processes sharing one cache file are a
        // risk not worth taking.
        let options = RendererOptions {
            sample_count: spec.msaa,
            ..RendererOptions::default()
        };
        let renderer = Renderer::new(&gpu, &options)?;
        let gpu_model =
            renderer
                .upload(&model.asset)
                .map_err(|source| RenderSessionError::Upload {
                    file: model.asset.source.display().to_string(),
                    source,
                })?;
        let target = OffscreenTarget::new(renderer.device(), w, h)?;
        let mut session = Self {
            gpu,
            renderer,
            gpu_model,
            target,
            model,
            clip,
            problems,
            camera: Camera::framing(Aabb::EMPTY, CameraPreset::Front, spec.projection, 1.0),
            spec,
            bounds: Aabb::EMPTY,
            dof_axes: Vec::new(),
            script,
            last_chains: Vec::new(),
        };
        session.bounds = session.animated_bounds()?;
        session.camera = session.place_camera();
        session.dof_axes = dof_axes(&session.model.constraints);
        Ok(session)
    }

    fn animated_bounds(&mut self) -> Result<Aabb, RenderSessionError> {
        let mut times: Vec<f32> = self.spec.extra_bound_times.clone();
        if self.script.is_some() {
            let end = times.iter().copied().fold(0.0f32, f32::max).max(1.0);
            times.extend((0..16).map(|i| end * i as f32 / 15.0));
        } else if let Some(c) = self.clip {
            let d = self.model.asset.clips[c].duration;
            times.extend((0..16).map(|i| d * i as f32 / 15.0));
        } else {
            times.push(0.0);
        }
        let mut b = Aabb::EMPTY;
        for t in times {
            let (frame, _) = self.frame_at(t)?;
            b = b.union(frame_bounds(&self.model, &frame));
        }
        Ok(b.or_unit())
    }

    fn place_camera(&self) -> Camera {
        let (w, h) = self.spec.size;
        let aspect = w as f32 / h as f32;
        match &self.spec.camera {
            CameraSpec::Preset(p) => Camera::framing(self.bounds, *p, self.spec.projection, aspect),
            CameraSpec::LookAt { eye, look_at, up } => Camera {
                eye: *eye,
                target: look_at.unwrap_or_else(|| self.bounds.center()),
                up: *up,
                projection: self.spec.projection,
            },
        }
    }

    /// The pose at `time`: the clip sampled (clamped), then IK.
    ///
    /// # Errors
    /// A non-finite time or an IK failure.
    pub fn frame_at(
        &mut self,
        time: f32,
    ) -> Result<(Frame, Vec<ik::SolveReport>), RenderSessionError> {
        if let Some(character) = self.script.as_mut() {
            let (frame, chains) = self.model.evaluate_script(character, time)?;
            let skeleton = &self.model.asset.skeleton;
            self.last_chains = chains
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

    /// Renders the frame at `time`.
    ///
    /// # Errors
    /// A bad time, an IK failure, a GPU failure.
    pub fn render(
        &mut self,
        time: f32,
    ) -> Result<(RgbaImage, Vec<ik::SolveReport>), RenderSessionError> {
        let (frame, reports) = self.frame_at(time)?;
        let image = self.render_frame(&frame)?;
        Ok((image, reports))
    }

    /// Renders an evaluated frame (e.g. one a script produced).
    ///
    /// # Errors
    /// A GPU failure or a frame that does not fit the model.
    pub fn render_frame(&mut self, frame: &Frame) -> Result<RgbaImage, RenderSessionError> {
        let morph: Vec<Vec<f32>> = self
            .model
            .asset
            .instances
            .iter()
            .map(|i| frame.weights[i.joint.get()].clone())
            .collect();
        let chains: Vec<IkChainOverlay> = self
            .problems
            .iter()
            .filter_map(|p| {
                let joints = self
                    .model
                    .asset
                    .skeleton
                    .path(p.chain.root, p.chain.effector)?;
                Some(IkChainOverlay {
                    joints,
                    target: p.target.position?,
                })
            })
            .collect();
        let mut settings = FrameSettings::new(self.camera, self.bounds);
        settings.background = self.spec.background;
        settings.floor = self.spec.floor;
        settings.overlay = Overlay {
            layers: self.spec.overlay,
            chains: &chains,
            dof_axes: &self.dof_axes,
            ..Overlay::default()
        };
        let pose = Pose {
            joint_world: &frame.world,
            morph_weights: &morph,
        };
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

    /// The camera in use.
    #[must_use]
    pub fn camera(&self) -> Camera {
        self.camera
    }

    /// The clip being played, as an index.
    #[must_use]
    pub fn clip(&self) -> Option<usize> {
        self.clip
    }

    /// Saves the renderer's pipeline cache (so the next process starts faster).
    ///
    /// # Errors
    /// The cache file could not be written.
    pub fn save_pipeline_cache(&self) -> std::io::Result<bool> {
        self.renderer.save_pipeline_cache()
    }
}

/// DOF axes to draw for the rig's joint kinds (joint-local).
fn dof_axes(constraints: &[JointKind]) -> Vec<(rig::JointIndex, Vec3)> {
    let mut out = Vec::new();
    for (j, kind) in constraints.iter().enumerate() {
        let joint = rig::JointIndex(j as u32);
        match *kind {
            JointKind::Hinge { axis, .. } | JointKind::Prismatic { axis, .. } => {
                out.push((joint, axis))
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
