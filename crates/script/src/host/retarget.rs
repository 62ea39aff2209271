//! `retarget(source, clip [, options])`: a clip of another model, retargeted onto the
//! character by the program hosting the script (the session layer, through
//! [`ClipRetargeter`]) and added to its clips under the name the call returns.
//!
//! ```text
//!  setup() ─ retarget("walk.bvh", "Take 001", #{ map: "rig.toml" })
//!     │ paths against the script's folder, options checked
//!     ▼
//!  ClipRetargeter::retarget(RetargetRequest) ─▶ Clip "Take 001 (retargeted from walk.bvh)"
//!     ▼
//!  FkEvaluator::push_clip + clip names ─▶ the name, for play() / set_weight() / …
//! ```

use super::Host;
use super::args::{Options, string_arg};
use crate::types::{NativeResult, runtime_error};
use puppetry_anim::Clip;
use rhai::{Dynamic, Map};
use std::fmt;
use std::path::PathBuf;

/// The most clips one script may retarget (each call loads a model file).
pub const MAX_RETARGETED_CLIPS: usize = 8;

/// A clip by index or name, as a script gives it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RetargetClip {
    /// The source's clip at this index.
    Index(usize),
    /// The source's clip of this exact name.
    Name(String),
}

/// One `retarget` call: the source and the options, paths resolved against the script's
/// folder. Options left out are the host's defaults (those of `--retarget-from`).
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetRequest {
    /// The model whose clip is played (.glb, .gltf or .bvh).
    pub source: PathBuf,
    /// Its clip.
    pub clip: RetargetClip,
    /// Joint map file for the character (`map`).
    pub map: Option<PathBuf>,
    /// Joint map file for the source (`source_map`).
    pub source_map: Option<PathBuf>,
    /// `"keep"`, `"in-place"` or `"extract"` (`root_motion`; the host checks it).
    pub root_motion: Option<String>,
    /// Keep the feet on the source's contact points (`foot_ik`).
    pub foot_ik: Option<bool>,
    /// Frames per second the source clip is sampled at (`fps`).
    pub fps: Option<f32>,
}

/// What carries out a script's `retarget` calls: loads the source, retargets its clip
/// onto the character and names it. Hosts that give none make `retarget` an error.
pub trait ClipRetargeter: Send + Sync + fmt::Debug {
    /// The retargeted clip, named as the script will refer to it.
    ///
    /// # Errors
    /// What is wrong, naming the file (a bad source, clip, map or option).
    fn retarget(&self, request: &RetargetRequest) -> Result<Clip, String>;
}

const OPTIONS: [&str; 5] = ["map", "source_map", "root_motion", "foot_ik", "fps"];

impl Host {
    /// `retarget(source, clip [, options])`; returns the new clip's name.
    pub(super) fn retarget(
        &mut self,
        source: &Dynamic,
        clip: &Dynamic,
        options: Option<&Map>,
    ) -> NativeResult<String> {
        if !self.in_setup {
            return Err(runtime_error(
                "retarget: loads a model file, so it runs in setup() only; call it there and \
                 play the clip it returns",
            ));
        }
        let Some(retargeter) = self.retargeter.clone() else {
            return Err(runtime_error(
                "retarget: this program does not retarget clips for scripts",
            ));
        };
        if self.retargeted >= MAX_RETARGETED_CLIPS {
            return Err(runtime_error(format!(
                "retarget: at most {MAX_RETARGETED_CLIPS} clips per script"
            )));
        }
        let source = string_arg(source, "retarget: the source file")?;
        let clip = if let Ok(i) = clip.as_int() {
            RetargetClip::Index(usize::try_from(i).map_err(|_| {
                runtime_error(format!("retarget: bad clip index {i}: must be >= 0"))
            })?)
        } else if clip.is_string() {
            RetargetClip::Name(clip.to_string())
        } else {
            return Err(runtime_error(format!(
                "retarget: a clip is a name or an index, not {}",
                clip.type_name()
            )));
        };
        let empty = Map::new();
        let o = Options::new(options.unwrap_or(&empty), "retarget", &OPTIONS)?;
        let path = |p: String| self.script_dir.join(p);
        let request = RetargetRequest {
            source: path(source),
            clip,
            map: o.string("map")?.map(path),
            source_map: o.string("source_map")?.map(path),
            root_motion: o.string("root_motion")?,
            foot_ik: o.bool("foot_ik")?,
            fps: o.f32("fps")?,
        };
        let new = retargeter
            .retarget(&request)
            .map_err(|m| runtime_error(format!("retarget: {m}")))?;
        let Some(fk) = self.fk.as_mut() else {
            return Err(runtime_error("the script is not bound to a character"));
        };
        fk.push_clip(&new)
            .map_err(|(_, e)| runtime_error(format!("retarget: the retargeted clip: {e}")))?;
        self.clip_names.push(new.name.clone());
        self.clip_durations.push(new.duration);
        self.retargeted += 1;
        Ok(new.name)
    }
}
