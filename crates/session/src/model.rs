//! A loaded model with its joint kinds, and the evaluation of one frame on the CPU.

use crate::spec::{ClipRef, IkSpec, ModelSpec, PoseSpec};
use glam::{Mat4, Vec3};
use puppetry_anim as anim;
use puppetry_gltf as gltf;
use puppetry_ik as ik;
use puppetry_rig as rig;
use rig::skinning::SkinningMethod;
use rig::{JointIndex, JointKind};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};
use thiserror::Error;

/// Why a model or its rig could not be loaded, or a frame not evaluated.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The glTF file is bad.
    #[error(transparent)]
    Import(Box<gltf::ImportError>),
    /// The BVH file is bad.
    #[error(transparent)]
    Bvh(Box<puppetry_bvh::BvhError>),
    /// Skinning made a non-finite position from finite input (e.g. inverse bind matrices so
    /// large that the joint matrices overflow).
    #[error(
        "{file}: skin {skin}: {what} is not finite (inverse bind matrices or joint transforms overflow f32)"
    )]
    NonFinite {
        /// The model file.
        file: PathBuf,
        /// The skin index.
        skin: usize,
        /// What overflowed.
        what: String,
    },
    /// A request that breaks a rule across options (see [`PoseSpec::validate`]).
    #[error("{0}")]
    Spec(String),
    /// The rig file is bad or does not fit the model.
    #[error(transparent)]
    Rig(Box<rig::RigFileError>),
    /// A clip name or index that the model does not have.
    #[error("{file}: no clip {wanted}; the model has {available}")]
    NoSuchClip {
        /// The model file.
        file: PathBuf,
        /// What was asked for.
        wanted: String,
        /// The clips there are.
        available: String,
    },
    /// A material variant (`--variant NAME`) that the model does not have.
    #[error("{file}: no material variant {wanted:?}; {available}")]
    NoSuchVariant {
        /// The model file.
        file: PathBuf,
        /// What was asked for.
        wanted: String,
        /// The variants there are (quoted, comma-separated), or why there are none.
        available: String,
    },
    /// A joint (`--shading weights=JOINT`) that the model does not have.
    #[error("{file}: no joint {wanted:?} for shading {view}{hint}; {available}")]
    NoSuchJoint {
        /// The model file.
        file: PathBuf,
        /// What was asked for.
        wanted: String,
        /// The view that asked (`weights`).
        view: &'static str,
        /// `; did you mean "X"?`, or empty.
        hint: String,
        /// The skins' joints (the first few), or why there are none.
        available: String,
    },
    /// A non-finite time.
    #[error("time {0} is not a finite number of seconds")]
    BadTime(f32),
    /// A clip that cannot be prepared for sampling.
    #[error("{file}: clip {clip}: {source}")]
    Animation {
        /// The model file.
        file: PathBuf,
        /// Clip index.
        clip: usize,
        /// What is wrong.
        source: anim::AnimationError,
    },
    /// An IK chain that does not fit the skeleton.
    #[error("{file}: IK chain {spec}: {source}")]
    Chain {
        /// The model file.
        file: PathBuf,
        /// The chain as written.
        spec: String,
        /// What is wrong.
        source: ik::ChainError,
    },
    /// The IK solve refused its input (e.g. a NaN target).
    #[error("{file}: {source}")]
    Ik {
        /// The model file.
        file: PathBuf,
        /// What is wrong.
        source: ik::IkError,
    },
    /// The script could not be loaded, or failed.
    #[error(transparent)]
    Script(Box<puppetry_script::ScriptError>),
    /// `--retarget-from`: the source, its clip, a map file or the skeletons do not allow
    /// retargeting.
    #[error(transparent)]
    Retarget(Box<crate::retarget::RetargetFailure>),
    /// Sampling or blending the clip layers failed (a clip index out of range, a bad
    /// weight, a result that overflowed).
    #[error("{file}: {source}")]
    Layers {
        /// The model file.
        file: PathBuf,
        /// What is wrong.
        source: anim::LayerError,
    },
}

// The file errors are boxed: each is over 100 bytes, and every result of the session and the
// front ends carries this type (clippy's result_large_err).
macro_rules! boxed_from {
    ($($source:ty => $variant:ident),* $(,)?) => {
        $(impl From<$source> for ModelError {
            fn from(e: $source) -> Self {
                Self::$variant(Box::new(e))
            }
        })*
    };
}

boxed_from! {
    gltf::ImportError => Import,
    puppetry_bvh::BvhError => Bvh,
    rig::RigFileError => Rig,
    puppetry_script::ScriptError => Script,
}

/// An imported model, its joint kinds (from a rig file, `Free` elsewhere) and its clips
/// prepared for sampling in the one clip-layer stack ([`anim::LayerStack`], the same one
/// scripts and the viewer blend with).
pub struct Model {
    /// The imported data.
    pub asset: gltf::Asset,
    /// The rig file, when one was given.
    pub rig: Option<rig::RigFile>,
    /// Joint kind per skeleton joint.
    pub constraints: Vec<JointKind>,
    /// Every clip, prepared for sampling and blending. Behind a mutex because sampling
    /// keeps per-clip cursors while a model is otherwise read-only.
    layers: Mutex<anim::LayerStack>,
}

/// One evaluated frame: joint-local pose, world matrices of every node, morph weights of
/// every node that animates them — the anim crate's one frame type.
pub use anim::Frame;

impl Model {
    /// Loads a model and, optionally, a rig file for it.
    ///
    /// # Errors
    /// A bad model, a bad rig file, or a rig file naming joints the model lacks.
    pub fn load(path: &Path, spec: &ModelSpec) -> Result<Self, ModelError> {
        let asset = if is_bvh(path) {
            if spec.scene.is_some_and(|s| s != 0) {
                return Err(ModelError::Spec(format!(
                    "{}: a BVH file has one scene (0)",
                    path.display()
                )));
            }
            let scale = spec.bvh_scale.unwrap_or(puppetry_bvh::DEFAULT_SCALE);
            puppetry_bvh::import(path, &puppetry_bvh::BvhOptions { scale })?
        } else if spec.bvh_scale.is_some() {
            return Err(ModelError::Spec(format!(
                "{}: --bvh-scale applies to .bvh models only",
                path.display()
            )));
        } else {
            let options = gltf::ImportOptions {
                scene: spec.scene,
                ..gltf::ImportOptions::default()
            };
            gltf::import(path, &options)?
        };
        let rig = spec.rig.as_deref().map(read_rig).transpose()?;
        Self::from_asset(asset, rig)
    }

    /// A model file, or the built-in demo when `path` is `None`.
    ///
    /// # Errors
    /// As [`Model::load`] and [`Model::demo`].
    pub fn open(path: Option<&Path>, spec: &ModelSpec) -> Result<Self, ModelError> {
        match path {
            Some(p) => Self::load(p, spec),
            None => Self::demo(spec),
        }
    }

    /// The built-in demo character (embedded in the binary), with its own rig file unless
    /// `rig_path` gives another.
    ///
    /// # Errors
    /// A bad rig file.
    pub fn demo(spec: &ModelSpec) -> Result<Self, ModelError> {
        let source = Path::new(DEMO_SOURCE);
        let asset = gltf::import_slice(
            puppetry_assets::DEMO_GLB,
            None,
            source,
            &gltf::ImportOptions {
                scene: spec.scene,
                ..gltf::ImportOptions::default()
            },
        )?;
        let rig = match spec.rig.as_deref() {
            Some(p) => read_rig(p)?,
            None => rig::RigFile::parse(
                puppetry_assets::DEMO_RIG,
                Path::new("<built-in demo>/demo.rig.toml"),
            )?,
        };
        Self::from_asset(asset, Some(rig))
    }

    /// Builds a model from imported data and an optional parsed rig file.
    ///
    /// # Errors
    /// The rig file names joints the model lacks.
    pub fn from_asset(asset: gltf::Asset, rig: Option<rig::RigFile>) -> Result<Self, ModelError> {
        let constraints = match &rig {
            Some(r) => r.resolve(&asset.skeleton)?,
            None => vec![JointKind::Free; asset.skeleton.len()],
        };
        let layers = anim::LayerStack::new(&asset.skeleton, &asset.clips).map_err(
            |anim::LayerStackError::Animation { clip, source }| ModelError::Animation {
                file: asset.source.clone(),
                clip,
                source,
            },
        )?;
        Ok(Self {
            asset,
            rig,
            constraints,
            layers: Mutex::new(layers),
        })
    }

    /// The index of material variant `name` (`--variant`, exact name); `None` for no
    /// variant (the file's own materials).
    ///
    /// # Errors
    /// [`ModelError::NoSuchVariant`] naming the variants the file has, or saying it has
    /// none.
    pub fn variant_index(&self, name: Option<&str>) -> Result<Option<usize>, ModelError> {
        let Some(wanted) = name else {
            return Ok(None);
        };
        if let Some(v) = self.asset.variant_index(wanted) {
            return Ok(Some(v));
        }
        let names = &self.asset.variants;
        Err(ModelError::NoSuchVariant {
            file: self.asset.source.clone(),
            wanted: wanted.to_owned(),
            available: if names.is_empty() {
                "the file has no KHR_materials_variants variants".into()
            } else {
                let list: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
                format!("the file has {}", list.join(", "))
            },
        })
    }

    /// Draws the model's materials for `render.variant` from now on (see
    /// [`Model::variant_index`]; `None`: the file's own materials).
    ///
    /// # Errors
    /// [`ModelError::NoSuchVariant`].
    pub fn apply_variant(&mut self, name: Option<&str>) -> Result<(), ModelError> {
        let v = self.variant_index(name)?;
        self.asset.apply_variant(v);
        Ok(())
    }

    /// Adds `clip` to the model's clips (prepared for sampling like the file's own) and
    /// returns its index.
    ///
    /// # Errors
    /// [`ModelError::Animation`] for a clip that cannot be prepared (the model is unchanged).
    pub fn add_clip(&mut self, clip: anim::Clip) -> Result<usize, ModelError> {
        let layers = self
            .layers
            .get_mut()
            .unwrap_or_else(PoisonError::into_inner);
        let index = layers.push_clip(&clip).map_err(
            |anim::LayerStackError::Animation { clip, source }| ModelError::Animation {
                file: self.asset.source.clone(),
                clip,
                source,
            },
        )?;
        self.asset.clips.push(clip);
        Ok(index)
    }

    /// The clip `pose` plays, as an index: `pose.clip` of this model; or, with
    /// `pose.retarget.retarget_from`, that clip of the source model retargeted onto this
    /// one and added to its clips as `CLIP (retargeted from FILE)`. `None` without a clip.
    ///
    /// # Errors
    /// No such clip; a bad source, map file or skeleton ([`ModelError::Retarget`]).
    pub fn pose_clip(&mut self, pose: &PoseSpec) -> Result<Option<usize>, ModelError> {
        let Some(clip) = &pose.clip else {
            return Ok(None);
        };
        let Some(from) = pose.retarget.retarget_from.as_deref() else {
            return self.clip_index(clip).map(Some);
        };
        let source = Self::load(from, &ModelSpec::default())?;
        let name = crate::retarget::retargeted_clip_name(&source, clip)?;
        let result = crate::retarget::retarget(&source, clip, self, &pose.retarget, Some(name))
            .map_err(|e| ModelError::Retarget(Box::new(e)))?;
        log::info!(
            "{}: clip {clip} of {} retargeted ({} frames, root scale {:.3}); {}",
            self.asset.source.display(),
            from.display(),
            result.retargeted.frames,
            result.scale,
            result.unpaired_note()
        );
        self.add_clip(result.retargeted.clip).map(Some)
    }

    /// Finds a clip.
    ///
    /// # Errors
    /// No such clip.
    pub fn clip_index(&self, clip: &ClipRef) -> Result<usize, ModelError> {
        let clips = &self.asset.clips;
        let found = match clip {
            ClipRef::Index(i) if *i < clips.len() => Some(*i),
            ClipRef::Index(_) => None,
            ClipRef::Name(n) => clips.iter().position(|c| &c.name == n),
        };
        found.ok_or_else(|| ModelError::NoSuchClip {
            file: self.asset.source.clone(),
            wanted: clip.to_string(),
            available: if clips.is_empty() {
                "no clips".into()
            } else {
                clips
                    .iter()
                    .enumerate()
                    .map(|(i, c)| format!("{i} {:?}", c.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        })
    }

    /// The joint a shading view shows (`weights=JOINT`): a node of the skeleton by name,
    /// else by glTF node index, that some skin uses; `None` for views without a joint.
    ///
    /// # Errors
    /// [`ModelError::NoSuchJoint`] for a name or index the model lacks, or a node no skin
    /// uses (its weights are zero everywhere), with the closest name and the skins' joints.
    pub fn shading_joint(
        &self,
        shading: &crate::spec::ShadingArg,
    ) -> Result<Option<JointIndex>, ModelError> {
        let Some(wanted) = shading.joint.as_deref() else {
            return Ok(None);
        };
        let skeleton = &self.asset.skeleton;
        let found = skeleton.find(wanted).or_else(|| {
            wanted
                .parse::<usize>()
                .ok()
                .and_then(|n| self.asset.joint_of_node.get(n).copied().flatten())
        });
        let in_skin = |j: JointIndex| self.asset.skins.iter().any(|s| s.joints.contains(&j));
        // A node drawing a rigid (unskinned) mesh moves it alone: weight 1 there.
        let rigid = |j: JointIndex| {
            self.asset
                .instances
                .iter()
                .any(|i| i.joint == j && i.skin.is_none())
        };
        if let Some(j) = found
            && (in_skin(j) || rigid(j))
        {
            return Ok(Some(j));
        }
        // The skins' joints, each once, in skeleton order.
        let mut joints: Vec<JointIndex> = self
            .asset
            .skins
            .iter()
            .flat_map(|s| s.joints.iter().copied())
            .collect();
        joints.sort_unstable();
        joints.dedup();
        let names: Vec<String> = joints
            .iter()
            .map(|&j| skeleton.name(j).to_owned())
            .collect();
        let hint = if found.is_some() {
            String::new()
        } else {
            rig::rigfile::did_you_mean(wanted, &names)
                .map_or(String::new(), |n| format!("; did you mean {n:?}?"))
        };
        const SHOWN: usize = 24;
        let available = if names.is_empty() {
            "the model has no skin".to_owned()
        } else {
            let mut list = names
                .iter()
                .take(SHOWN)
                .map(|n| format!("{n:?}"))
                .collect::<Vec<_>>()
                .join(", ");
            if names.len() > SHOWN {
                list.push_str(&format!(" … and {} more", names.len() - SHOWN));
            }
            let what = if found.is_some() {
                "that node is in no skin and draws no rigid mesh (its weights are 0 everywhere); "
            } else {
                ""
            };
            format!("{what}the skins' joints are {list}")
        };
        Err(ModelError::NoSuchJoint {
            file: self.asset.source.clone(),
            wanted: wanted.to_owned(),
            view: shading.view.name(),
            hint,
            available,
        })
    }

    /// Skins that use a joint.
    #[must_use]
    pub fn skins_of_joint(&self, joint: JointIndex) -> Vec<usize> {
        self.asset
            .skins
            .iter()
            .enumerate()
            .filter(|(_, s)| s.joints.contains(&joint))
            .map(|(i, _)| i)
            .collect()
    }

    /// The rest pose as a frame.
    #[must_use]
    pub fn rest_frame(&self) -> Frame {
        let skel = &self.asset.skeleton;
        let local = skel.rest_pose().to_vec();
        let mut world = vec![Mat4::IDENTITY; skel.len()];
        rig::local_to_model(skel, &local, &mut world);
        let mut weights = vec![Vec::new(); skel.len()];
        for inst in &self.asset.instances {
            weights[inst.joint.get()] = inst
                .weights
                .clone()
                .unwrap_or_else(|| self.asset.meshes[inst.mesh].weights.clone());
        }
        Frame {
            local,
            world,
            weights,
            properties: Vec::new(),
        }
    }

    /// Samples `clip` at `time` seconds (no looping: before the first key the first value
    /// holds, after the last the last) into a frame, with world matrices: one layer of
    /// [`Self::evaluate_layers`] at weight 1, which the stack samples straight.
    ///
    /// # Errors
    /// A non-finite time.
    pub fn evaluate(&self, clip: Option<usize>, time: f32) -> Result<Frame, ModelError> {
        if !time.is_finite() {
            return Err(ModelError::BadTime(time));
        }
        match clip {
            Some(c) => self.evaluate_layers(&[anim::Layer::new(c, 1.0, time)]),
            None => Ok(self.rest_frame()),
        }
    }

    /// Samples and blends clip layers ([`anim::LayerStack::evaluate`]) over the rest frame
    /// (so morph weights no layer animates keep the meshes' defaults), with world matrices.
    /// No layers: the rest frame.
    ///
    /// # Errors
    /// A layer the stack refuses (clip out of range, non-finite time, weight out of range)
    /// or a result that is not finite.
    pub fn evaluate_layers(&self, layers: &[anim::Layer<'_>]) -> Result<Frame, ModelError> {
        let mut frame = self.rest_frame();
        if layers.is_empty() {
            return Ok(frame);
        }
        let mut stack = self.layers.lock().unwrap_or_else(PoisonError::into_inner);
        stack
            .evaluate(layers, &mut frame.local, &mut frame.weights)
            .map_err(|source| ModelError::Layers {
                file: self.asset.source.clone(),
                source,
            })?;
        rig::local_to_model(&self.asset.skeleton, &frame.local, &mut frame.world);
        // KHR_animation_pointer: the layers' material values, blended as morph weights.
        let animated = &self.asset.property_animation;
        if !animated.is_empty() {
            let durations: Vec<f32> = (0..stack.clip_count())
                .map(|c| stack.animation(c).map_or(0.0, anim::Animation::duration))
                .collect();
            frame.properties = vec![Vec::new(); animated.properties.len()];
            anim::blend_properties(layers, &animated.tracks, &durations, &mut frame.properties);
        }
        Ok(frame)
    }

    /// The materials a frame is drawn with: the file's, with the frame's animated values
    /// (`KHR_animation_pointer`) written in; empty when the frame animates none (draw the
    /// file's own).
    #[must_use]
    pub fn frame_materials(&self, frame: &Frame) -> Vec<gltf::Material> {
        let animated = &self.asset.property_animation;
        if animated.is_empty() || frame.properties.iter().all(Vec::is_empty) {
            return Vec::new();
        }
        let mut materials = self.asset.materials.clone();
        animated.apply(&frame.properties, &mut materials);
        materials
    }

    /// The punctual lights a frame is drawn with: the file's, with the frame's animated
    /// values (`KHR_animation_pointer` on `KHR_lights_punctual`) written in; empty when the
    /// frame animates none (draw the file's own).
    #[must_use]
    pub fn frame_lights(&self, frame: &Frame) -> Vec<gltf::Light> {
        let animated = &self.asset.property_animation;
        if !animated.animates_lights() || frame.properties.iter().all(Vec::is_empty) {
            return Vec::new();
        }
        let mut lights = self.asset.lights.clone();
        animated.apply_lights(&frame.properties, &mut lights);
        lights
    }

    /// Morph weights that apply to a mesh instance in a frame.
    #[must_use]
    pub fn instance_weights<'a>(&self, frame: &'a Frame, instance: usize) -> &'a [f32] {
        &frame.weights[self.asset.instances[instance].joint.get()]
    }

    /// True when this model is the built-in demo.
    #[must_use]
    pub fn is_demo(&self) -> bool {
        self.asset.source == Path::new(DEMO_SOURCE)
    }

    /// World-space positions of one primitive of one mesh instance after morphing and
    /// skinning (skinned nodes ignore their own transform, as glTF says), in the order of
    /// the primitive's POSITION accessor.
    ///
    /// # Errors
    /// A position that is not finite (joint matrices that overflow), naming the skin.
    pub fn posed_positions(
        &self,
        frame: &Frame,
        instance: usize,
        primitive: usize,
    ) -> Result<Vec<Vec3>, ModelError> {
        self.posed_positions_with(frame, instance, primitive, SkinningMethod::Linear)
    }

    /// [`Self::posed_positions`] skinned with `skinning` (`pose --skinning`): linear blend
    /// skinning, or dual quaternions (`rig::skinning::dual_quaternion`).
    ///
    /// # Errors
    /// A position that is not finite (joint matrices that overflow), naming the skin.
    pub fn posed_positions_with(
        &self,
        frame: &Frame,
        instance: usize,
        primitive: usize,
        skinning: SkinningMethod,
    ) -> Result<Vec<Vec3>, ModelError> {
        let inst = &self.asset.instances[instance];
        let prim = &self.asset.meshes[inst.mesh].primitives[primitive];
        let weights = self.instance_weights(frame, instance);
        let deltas: Vec<&[Vec3]> = prim
            .targets
            .iter()
            .map(|t| t.positions.as_deref().unwrap_or(&[]))
            .collect();
        let mut morphed = vec![Vec3::ZERO; prim.positions.len()];
        rig::skinning::apply_morph(&prim.positions, &deltas, weights, &mut morphed);
        match (inst.skin, &prim.influences) {
            (Some(s), Some(influences)) if influences.vertex_count() >= morphed.len() => {
                let skin = &self.asset.skins[s];
                let mut matrices = vec![Mat4::IDENTITY; skin.joints.len()];
                rig::skinning::joint_matrices(
                    &frame.world,
                    &skin.joints,
                    &skin.inverse_bind,
                    &mut matrices,
                );
                if let Some(j) = matrices.iter().position(|m| !m.is_finite()) {
                    return Err(ModelError::NonFinite {
                        file: self.asset.source.clone(),
                        skin: s,
                        what: format!("the joint matrix of joint {j}"),
                    });
                }
                let mut out = vec![Vec3::ZERO; morphed.len()];
                match skinning {
                    SkinningMethod::Linear => rig::skinning::skin(
                        &matrices, influences, &morphed, None, None, &mut out, None, None,
                    ),
                    SkinningMethod::DualQuaternion => {
                        let mut dqs = vec![rig::skinning::JointDq::IDENTITY; matrices.len()];
                        rig::skinning::joint_dual_quaternions(&matrices, &mut dqs);
                        rig::skinning::skin_dual_quaternion(
                            &dqs, influences, &morphed, None, None, &mut out, None, None,
                        );
                    }
                }
                if let Some(v) = out.iter().position(|p| !p.is_finite()) {
                    return Err(ModelError::NonFinite {
                        file: self.asset.source.clone(),
                        skin: s,
                        what: format!("skinned vertex {v}"),
                    });
                }
                Ok(out)
            }
            _ => {
                let m = frame.world[inst.joint.get()];
                Ok(morphed.iter().map(|&p| m.transform_point3(p)).collect())
            }
        }
    }

    /// A chain of this model's skeleton, named `ROOT..EFFECTOR`.
    ///
    /// # Errors
    /// Unknown joints, or a root that is not an ancestor of the effector.
    pub fn chain(&self, chain: &crate::spec::ChainRef) -> Result<ik::Chain, ModelError> {
        let mut c = ik::Chain::from_names(&self.asset.skeleton, &chain.root, &chain.effector)
            .map_err(|source| ModelError::Chain {
                file: self.asset.source.clone(),
                spec: chain.to_string(),
                source,
            })?;
        c.name = chain.to_string();
        Ok(c)
    }

    /// Turns the pose spec's IK requests into solver problems on this model's skeleton,
    /// with its solver, weight, tolerance and iteration budget.
    ///
    /// # Errors
    /// Unknown joints, or a root that is not an ancestor of the effector; a spec that breaks
    /// [`PoseSpec::validate`].
    pub fn ik_problems(&self, pose: &PoseSpec) -> Result<Vec<ik::IkProblem>, ModelError> {
        pose.validate().map_err(ModelError::Spec)?;
        pose.ik
            .iter()
            .map(|spec| self.ik_problem(spec, pose))
            .collect()
    }

    /// One IK request as a solver problem, with `pose`'s solver settings.
    ///
    /// # Errors
    /// As [`Model::chain`].
    pub fn ik_problem(&self, spec: &IkSpec, pose: &PoseSpec) -> Result<ik::IkProblem, ModelError> {
        let chain = self.chain(&spec.chain)?;
        let target = match spec.orientation {
            Some(q) => ik::Target::pose(spec.position, q),
            None => ik::Target::position(spec.position),
        };
        let mut problem =
            ik::IkProblem::new(chain, target, pose.solver.0).with_weight(pose.ik_weight);
        problem.tolerance = pose.ik_tolerance;
        problem.max_iterations = pose.ik_iterations;
        Ok(problem)
    }

    /// Solves IK problems on a frame (world = model space here), blending each chain by
    /// its weight and redoing local→model from each chain's root.
    ///
    /// # Errors
    /// The solver refused its input (non-finite target, bad weight); the frame is then
    /// unchanged.
    pub fn solve_ik(
        &self,
        frame: &mut Frame,
        problems: &[ik::IkProblem],
    ) -> Result<Vec<ik::SolveReport>, ModelError> {
        ik::solve(
            &self.asset.skeleton,
            &self.constraints,
            &mut frame.local,
            &mut frame.world,
            problems,
            &ik::SolveSettings::default(),
        )
        .map_err(|source| ModelError::Ik {
            file: self.asset.source.clone(),
            source,
        })
    }

    /// Loads a script and binds it to this model (runs its `setup()`).
    ///
    /// # Errors
    /// The script cannot be read or compiled, or `setup()` fails (with file, line, column).
    pub fn script_character(
        &self,
        path: &Path,
    ) -> Result<puppetry_script::ScriptedCharacter, ModelError> {
        let script = puppetry_script::Script::from_file(path)?;
        if !self.asset.property_animation.is_empty() {
            log::warn!(
                "{}: its KHR_animation_pointer material animation plays with --clip and suites' clip, not under --script (scripted frames keep the file's materials and lights)",
                self.asset.source.display()
            );
        }
        // The script's `retarget(...)` calls load their sources through the session's
        // retargeting, onto this model's skeleton.
        Ok(puppetry_script::ScriptedCharacter::with_retargeter(
            &self.asset.skeleton,
            &self.asset.clips,
            &self.constraints,
            script,
            std::sync::Arc::new(crate::retarget::ScriptRetargeter::new(self)),
        )?)
    }

    /// Evaluates a scripted character at `time` into a frame of this model, with the
    /// script's chains (targets, weights, and the IK report of those solved this frame).
    ///
    /// # Errors
    /// Whatever the script raises in `frame(t)`.
    pub fn evaluate_script(
        &self,
        character: &mut puppetry_script::ScriptedCharacter,
        time: f32,
    ) -> Result<(Frame, Vec<puppetry_script::ChainFrame>), ModelError> {
        let evaluated = character.evaluate(time)?;
        let mut frame = self.rest_frame();
        frame.local = evaluated.pose.local;
        frame.world = evaluated.pose.world;
        for (j, w) in evaluated.pose.weights.into_iter().enumerate() {
            if !w.is_empty() && j < frame.weights.len() {
                frame.weights[j] = w;
            }
        }
        Ok((frame, evaluated.chains))
    }
}

/// Reads and parses a rig file ([`rig::RigFile::load`]: a regular file of at most
/// [`puppetry_io::MAX_RIG_FILE`] bytes).
///
/// # Errors
/// The file cannot be read or is not a valid rig file.
pub fn read_rig(path: &Path) -> Result<rig::RigFile, ModelError> {
    Ok(rig::RigFile::load(path)?)
}

/// The source name of the built-in demo.
pub const DEMO_SOURCE: &str = "<built-in demo>/demo.glb";

/// Whether a model path is a BVH file (by its extension, any case): motion capture goes
/// through `puppetry_bvh`, everything else through the glTF importer.
fn is_bvh(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bvh"))
}
