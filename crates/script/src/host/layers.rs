//! The clip-layer controls: `play` and `play_additive` (with their options), a playing
//! layer by clip, and `crossfade` between two clips.

use super::Host;
use super::args::Options;
use crate::controls::{Fade, Layer};
use crate::types::{NativeResult, finite_f32, runtime_error};
use puppetry_anim::CrossFade;
use rhai::{Dynamic, Map};

impl Host {
    pub(super) fn layers_changed(&mut self) {
        self.charge(self.controls.layers.len() / 8);
        self.fk_valid = false;
    }

    pub(super) fn play(
        &mut self,
        clip: &Dynamic,
        weight: &Dynamic,
        options: Option<&Map>,
        additive: bool,
    ) -> NativeResult<()> {
        let function = if additive { "play_additive" } else { "play" };
        let clip = self.clip(clip, function)?;
        let weight = finite_f32(weight, &format!("{function}: the weight"))?;
        if additive && !(-1.0..=1.0).contains(&weight) {
            return Err(runtime_error(format!(
                "play_additive: the weight must be in [-1, 1], got {weight}"
            )));
        }
        if !additive && weight < 0.0 {
            return Err(runtime_error(format!(
                "play: the weight must be ≥ 0, got {weight}"
            )));
        }
        let time = self.time;
        let mut layer = match self.controls.layer_mut(clip) {
            Some(l) => l.clone(),
            None => Layer::new(clip, weight, time),
        };
        layer.weight = weight;
        layer.fade = None;
        layer.additive = additive;
        if let Some(map) = options {
            let o = Options::new(
                map,
                function,
                &["start", "speed", "looping", "mask", "time"],
            )?;
            if let Some(start) = o.f32("start")? {
                layer.start = start;
            }
            if let Some(speed) = o.f32("speed")? {
                layer.speed = speed;
            }
            if let Some(looping) = o.bool("looping")? {
                layer.looping = looping;
            }
            if let Some(mask) = o.string("mask")? {
                layer.mask = Some(self.joint(&Dynamic::from(mask), function)?);
            }
            if let Some(t) = o.f32("time")? {
                layer.fixed_time = Some(t);
            }
        }
        match self.controls.layer_mut(clip) {
            Some(l) => *l = layer,
            None => self.controls.layers.push(layer),
        }
        self.layers_changed();
        Ok(())
    }

    pub(super) fn layer(&mut self, clip: &Dynamic, function: &str) -> NativeResult<&mut Layer> {
        let index = self.clip(clip, function)?;
        let name = self.clip_names[index].clone();
        self.controls.layer_mut(index).ok_or_else(|| {
            runtime_error(format!(
                "{function}: clip {name:?} is not playing; call play({name:?}, weight) first"
            ))
        })
    }

    pub(super) fn crossfade(
        &mut self,
        from: &Dynamic,
        to: &Dynamic,
        seconds: &Dynamic,
        start: Option<&Dynamic>,
    ) -> NativeResult<()> {
        let from = self.clip(from, "crossfade")?;
        let to = self.clip(to, "crossfade")?;
        let duration = finite_f32(seconds, "crossfade: the duration")?;
        if duration < 0.0 {
            return Err(runtime_error(format!(
                "crossfade: the duration must be ≥ 0 seconds, got {duration}"
            )));
        }
        if from == to {
            return Err(runtime_error("crossfade: from and to are the same clip"));
        }
        let start = match start {
            Some(s) => finite_f32(s, "crossfade: the start time")?,
            None => self.time,
        };
        let explicit_start = start != self.time;
        let Some(from_layer) = self.controls.layer_mut(from) else {
            let name = self.clip_names[from].clone();
            return Err(runtime_error(format!(
                "crossfade: clip {name:?} is not playing; call play({name:?}, weight) first"
            )));
        };
        // The same cross-fade again (e.g. from every frame after a time) changes nothing.
        if let Some(f) = &from_layer.fade
            && f.partner == to
            && f.to == 0.0
            && f.fade.duration == duration
            && (!explicit_start || f.fade.start == start)
        {
            return Ok(());
        }
        let full = from_layer.weight_at(start);
        from_layer.fade = Some(Fade {
            fade: CrossFade::new(start, duration),
            from: full,
            to: 0.0,
            partner: to,
        });
        let to_layer = match self.controls.layer_mut(to) {
            Some(l) => l,
            None => {
                self.controls.layers.push(Layer::new(to, 0.0, start));
                self.controls.layers.last_mut().expect("just pushed")
            }
        };
        let begin = to_layer.weight_at(start);
        to_layer.fade = Some(Fade {
            fade: CrossFade::new(start, duration),
            from: begin,
            to: full,
            partner: from,
        });
        self.layers_changed();
        Ok(())
    }
}
