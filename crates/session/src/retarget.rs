//! Playing one model's clip on another, for every front end: the humanoid bones of both
//! skeletons (recognised from names, corrected by map files), the joint pairs, and the
//! retargeted clip on the target's skeleton.
//!
//! ```text
//!  source Model + ClipRef ─┐  HumanoidMap::auto + RetargetSpec::source_map
//!  target Model ───────────┴─ HumanoidMap::auto + RetargetSpec::map ─▶ JointMap
//!                              ─▶ Retargeter ─▶ retarget_clip(RetargetSpec::options) ─▶ Clip
//! ```

use crate::spec::{ClipRef, ModelSpec, OnOff, RetargetSpec};
use crate::{Model, ModelError};
pub use puppetry_retarget::{
    Bone, HumanoidMap, JointMap, MapError, Pair, RetargetError, Retargeted, Retargeter, RootMotion,
};
use puppetry_rig::Skeleton;
use puppetry_script::{ClipRetargeter, RetargetClip, RetargetRequest};
use std::path::Path;
use std::path::PathBuf;
use thiserror::Error;

/// Why a clip could not be retargeted (all of them input problems: a missing clip, a bad
/// map file, a skeleton without recognisable hips, bad options).
#[derive(Debug, Error)]
pub enum RetargetFailure {
    /// The source has no such clip.
    #[error(transparent)]
    Model(Box<ModelError>),
    /// A map file is bad.
    #[error(transparent)]
    Map(Box<MapError>),
    /// The skeletons or options do not allow retargeting.
    #[error("retargeting clip {clip} of {} onto {}: {error}", source_file.display(), target_file.display())]
    Retarget {
        /// The source model.
        source_file: PathBuf,
        /// The clip as asked for.
        clip: String,
        /// The target model.
        target_file: PathBuf,
        /// What is wrong.
        error: Box<RetargetError>,
    },
}

/// A clip retargeted onto a model, with how the joints were paired.
pub struct RetargetResult {
    /// The clip on the target skeleton and what was done (frames, contacts, root node).
    pub retargeted: Retargeted,
    /// The joint pairs and both skeletons' humanoid bones.
    pub map: JointMap,
    /// Target leg length over source leg length (the factor on the root translation).
    pub scale: f32,
    /// Joints below the target's hips that nothing drives (they keep their rest pose), by
    /// name.
    pub target_at_rest: Vec<String>,
}

impl RetargetResult {
    /// One line listing the humanoid bones that are not paired, and which side lacks
    /// them; empty when every bone is paired.
    #[must_use]
    pub fn unpaired_note(&self) -> String {
        let missing = |side: fn(&(Bone, bool, bool)) -> bool| -> Vec<&'static str> {
            self.map
                .unpaired_bones()
                .iter()
                .filter(|b| side(b))
                .map(|b| b.0.name())
                .collect()
        };
        let (no_source, no_target) = (missing(|b| !b.1), missing(|b| !b.2));
        let mut parts = Vec::new();
        if !no_source.is_empty() {
            parts.push(format!("not in the source: {}", no_source.join(", ")));
        }
        if !no_target.is_empty() {
            parts.push(format!("not in the target: {}", no_target.join(", ")));
        }
        parts.join("; ")
    }
}

/// Retargets `clip` of `source` onto `target` as `spec` says; the clip is named `name`
/// (default: the source clip's name).
///
/// # Errors
/// No such clip, a bad map file, a skeleton without hips or leg length, bad options.
pub fn retarget(
    source: &Model,
    clip: &ClipRef,
    target: &Model,
    spec: &RetargetSpec,
    name: Option<String>,
) -> Result<RetargetResult, RetargetFailure> {
    retarget_onto(
        source,
        clip,
        &target.asset.skeleton,
        &target.asset.source,
        spec,
        name,
    )
}

/// The name a clip retargeted on the fly is added under: `CLIP (retargeted from FILE)`.
///
/// # Errors
/// The source has no such clip.
pub fn retargeted_clip_name(source: &Model, clip: &ClipRef) -> Result<String, ModelError> {
    let from = &source.asset.source;
    let file = from.file_name().map_or_else(
        || from.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    );
    let clip_name = &source.asset.clips[source.clip_index(clip)?].name;
    Ok(format!("{clip_name} (retargeted from {file})"))
}

/// [`retarget`] onto a skeleton (`target`, of the model file `target_file`).
///
/// # Errors
/// As [`retarget`].
pub fn retarget_onto(
    source: &Model,
    clip: &ClipRef,
    target: &Skeleton,
    target_file: &Path,
    spec: &RetargetSpec,
    name: Option<String>,
) -> Result<RetargetResult, RetargetFailure> {
    let index = source
        .clip_index(clip)
        .map_err(|e| RetargetFailure::Model(Box::new(e)))?;
    let (ss, ts) = (&source.asset.skeleton, target);
    let map = |skeleton, file: &Option<PathBuf>| -> Result<HumanoidMap, RetargetFailure> {
        let mut bones = HumanoidMap::auto(skeleton);
        if let Some(f) = file {
            bones
                .apply_file(skeleton, f)
                .map_err(|e| RetargetFailure::Map(Box::new(e)))?;
        }
        Ok(bones)
    };
    let joint_map = JointMap::new(
        ss,
        &map(ss, &spec.source_map)?,
        ts,
        &map(ts, &spec.map)?,
        true,
    );
    let failed = |error| RetargetFailure::Retarget {
        source_file: source.asset.source.clone(),
        clip: clip.to_string(),
        target_file: target_file.to_path_buf(),
        error: Box::new(error),
    };
    let retargeter = Retargeter::new(ss, ts, &joint_map).map_err(failed)?;
    let retargeted = retargeter
        .retarget_clip(&source.asset.clips[index], &spec.options(name))
        .map_err(failed)?;
    let mut driven = vec![false; ts.len()];
    for p in joint_map.pairs() {
        driven[p.target.get()] = true;
    }
    let target_at_rest = joint_map
        .target_bones()
        .get(Bone::Hips)
        .map(|h| {
            ts.subtree(h)
                .filter(|&j| !driven[j])
                .map(|j| ts.names()[j].clone())
                .collect()
        })
        .unwrap_or_default();
    Ok(RetargetResult {
        scale: retargeter.scale(),
        retargeted,
        map: joint_map,
        target_at_rest,
    })
}

/// Carries out a script's `retarget(source, clip, options)` calls onto one model's
/// skeleton: the source loaded as `--retarget-from` loads it, the request's options over
/// [`RetargetSpec`]'s defaults, the clip named by [`retargeted_clip_name`].
#[derive(Debug)]
pub struct ScriptRetargeter {
    skeleton: Skeleton,
    file: PathBuf,
}

impl ScriptRetargeter {
    /// Retargets onto `model`'s skeleton.
    #[must_use]
    pub fn new(model: &Model) -> Self {
        Self {
            skeleton: model.asset.skeleton.clone(),
            file: model.asset.source.clone(),
        }
    }
}

impl ClipRetargeter for ScriptRetargeter {
    fn retarget(&self, request: &RetargetRequest) -> Result<puppetry_anim::Clip, String> {
        let mut spec = RetargetSpec {
            retarget_from: Some(request.source.clone()),
            map: request.map.clone(),
            source_map: request.source_map.clone(),
            ..RetargetSpec::default()
        };
        if let Some(m) = &request.root_motion {
            spec.root_motion = m.parse().map_err(|e| format!("option root_motion: {e}"))?;
        }
        if let Some(f) = request.foot_ik {
            spec.foot_ik = OnOff(f);
        }
        if let Some(f) = request.fps {
            spec.retarget_fps = f;
        }
        let clip = match &request.clip {
            RetargetClip::Index(i) => ClipRef::Index(*i),
            RetargetClip::Name(n) => ClipRef::Name(n.clone()),
        };
        let source =
            Model::load(&request.source, &ModelSpec::default()).map_err(|e| e.to_string())?;
        let name = retargeted_clip_name(&source, &clip).map_err(|e| e.to_string())?;
        retarget_onto(
            &source,
            &clip,
            &self.skeleton,
            &self.file,
            &spec,
            Some(name),
        )
        .map(|r| r.retargeted.clip)
        .map_err(|e| e.to_string())
    }
}
