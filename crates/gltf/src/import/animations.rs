//! Animations: channels and samplers to [`Clip`] tracks (translation, rotation, scale,
//! morph weights).

use super::accessors::{ANY_NORM_COMPS, Allowed, FLOAT, POSITION_COMPS, vec3s};
use super::scene::unit_quat;
use super::{Ctx, R, bounded, check_index, invalid};
use crate::asset::{Mesh, RawChannel};
use crate::warning::WarningCode as W;
use glam::Quat;
use puppetry_anim::{Clip, Interpolation, Track, WeightsTrack};
use puppetry_rig::JointIndex;

impl<'a> Ctx<'a> {
    pub(super) fn animation(
        &mut self,
        a: usize,
        joint_of_node: &[Option<JointIndex>],
        meshes: &[Mesh],
    ) -> R<Clip> {
        let doc = self.doc;
        let anim = doc
            .animations
            .get(a)
            .ok_or_else(|| invalid("/animations", "animation vanished"))?;
        let mut clip = Clip {
            name: anim.name.clone(),
            ..Clip::default()
        };
        let label = if anim.name.is_empty() {
            format!("animation {a}")
        } else {
            format!("animation {a} ({:?})", anim.name)
        };
        if anim.channels.is_empty() {
            self.warnings.push(
                W::AnimationWithoutChannels,
                format!("/animations/{a}/channels"),
                format!(
                    "{label} has no channels (at least one is required); it becomes an empty clip"
                ),
            );
        }
        let mut duration = 0.0f32;
        for (c, ch) in anim.channels.iter().enumerate() {
            let cptr = format!("/animations/{a}/channels/{c}");
            let s = check_index(
                format!("{cptr}/sampler"),
                "sampler",
                ch.sampler,
                anim.samplers.len(),
            )?;
            if let Some(node) = ch.target.node {
                check_index(format!("{cptr}/target/node"), "node", node, doc.nodes.len())?;
            }
            let path = ch.target.path.as_str();
            if !matches!(path, "translation" | "rotation" | "scale" | "weights") {
                self.warnings.push(
                    W::UnknownChannelPath,
                    format!("{cptr}/target/path"),
                    format!(
                        "{label} channel {c}: target path {path:?} is not translation, rotation, scale or weights (an extension's?); the channel is skipped"
                    ),
                );
                continue;
            }
            // No node: an extension targets something else; the spec says to ignore it.
            let Some(node) = ch.target.node else { continue };
            if path != "weights" && doc.nodes.get(node).is_some_and(|n| n.matrix.is_some()) {
                self.warnings.push(
                    W::AnimatedNodeHasMatrix,
                    format!("/nodes/{node}/matrix"),
                    format!(
                        "node {node} has a matrix but {label} channel {c} animates its {path} (animated nodes must use TRS); the matrix is decomposed to TRS"
                    ),
                );
            }
            let sampler = anim
                .samplers
                .get(s)
                .ok_or_else(|| invalid(&cptr, "sampler vanished"))?;
            let mut raw = self.raw.is_some().then(|| RawChannel {
                animation: a,
                channel: c,
                node,
                path: path.to_owned(),
                input: sampler.input,
                output: sampler.output,
                times: Vec::new(),
                rotations: Vec::new(),
                imported: false,
            });
            let Some(joint) = joint_of_node.get(node).copied().flatten() else {
                if let (Some(all), Some(raw)) = (&mut self.raw, raw) {
                    all.channels.push(raw);
                }
                log::debug!(
                    "animation {a} channel {c} targets node {node}, outside the scene: dropped"
                );
                continue;
            };
            let sptr = format!("/animations/{a}/samplers/{s}");
            let interpolation = match sampler.interpolation.as_deref().unwrap_or("LINEAR") {
                "LINEAR" => Interpolation::Linear,
                "STEP" => Interpolation::Step,
                "CUBICSPLINE" => Interpolation::CubicSpline,
                other => {
                    return Err(invalid(
                        format!("{sptr}/interpolation"),
                        format!("interpolation {other:?} is not LINEAR, STEP or CUBICSPLINE"),
                    ));
                }
            };
            let (_, times) = self.floats(
                sampler.input,
                &format!("{sptr}/input"),
                "animation input",
                &["SCALAR"],
                FLOAT,
            )?;
            // With keep_raw, a channel import cannot use is kept in `raw` only.
            let mut usable = true;
            for k in 1..times.len() {
                let (t0, t1) = (
                    times.get(k - 1).copied().unwrap_or(0.0),
                    times.get(k).copied().unwrap_or(0.0),
                );
                if t1 <= t0 && raw.is_some() {
                    usable = false;
                } else if t1 <= t0 {
                    return Err(invalid(
                        format!("/accessors/{}", sampler.input),
                        format!(
                            "key {k} time {t1} is not after key {} time {t0} (times must increase)",
                            k - 1
                        ),
                    ));
                }
            }
            if let Some(&t) = times.first().filter(|t| **t < 0.0) {
                self.warnings.push(
                    W::NegativeKeyTime,
                    format!("/accessors/{}", sampler.input),
                    format!(
                        "{label} sampler {s}: key 0 time {t} is negative (times must be ≥ 0); kept"
                    ),
                );
            }
            if interpolation == Interpolation::CubicSpline && times.len() < 2 {
                self.warnings.push(
                    W::CubicSplineOneKey,
                    sptr.clone(),
                    format!(
                        "{label} sampler {s} is CUBICSPLINE with {} key (at least 2 are required); it holds that key",
                        times.len()
                    ),
                );
            }
            let per_key = if interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
            let width = if path == "weights" {
                let w = doc
                    .nodes
                    .get(node)
                    .and_then(|n| n.mesh)
                    .and_then(|m| meshes.get(m))
                    .map_or(0, |m| m.weights.len());
                if w == 0 {
                    return Err(invalid(
                        format!("{cptr}/target"),
                        format!(
                            "weights channel targets node {node}, which has no mesh with morph targets"
                        ),
                    ));
                }
                w
            } else {
                1
            };
            let optr = format!("{sptr}/output");
            let (kinds, allowed): (&[&str], Allowed) = match path {
                "rotation" => (&["VEC4"], ANY_NORM_COMPS),
                "weights" => (&["SCALAR"], ANY_NORM_COMPS),
                _ => (&["VEC3"], POSITION_COMPS),
            };
            let (om, values) = self.floats(sampler.output, &optr, path, kinds, allowed)?;
            if matches!(path, "translation" | "scale") {
                bounded(&format!("/accessors/{}", sampler.output), path, &values)?;
            }
            let expected = times.len() * per_key * width;
            if om.count != expected {
                return Err(invalid(
                    optr,
                    format!(
                        "output accessor {} has {} elements but {} keys × {per_key} × width {width} need {expected}",
                        sampler.output,
                        om.count,
                        times.len()
                    ),
                ));
            }
            if let Some(raw) = &mut raw {
                raw.times.clone_from(&times);
                if path == "rotation" {
                    raw.rotations = values
                        .chunks_exact(4)
                        .map(|q| Quat::from_xyzw(q[0], q[1], q[2], q[3]))
                        .collect();
                }
            }
            let mut quats = Vec::new();
            if path == "rotation" {
                quats.reserve(values.len() / 4);
                for (k, q) in values.chunks_exact(4).enumerate() {
                    let q = Quat::from_xyzw(q[0], q[1], q[2], q[3]);
                    let is_value = per_key == 1 || k % 3 == 1;
                    if !is_value {
                        quats.push(q);
                        continue;
                    }
                    match unit_quat(q) {
                        Some(unit) => quats.push(unit),
                        None if raw.is_some() => usable = false,
                        None => {
                            return Err(invalid(
                                format!("/accessors/{}", sampler.output),
                                format!("rotation key {} is a zero quaternion", k / per_key),
                            ));
                        }
                    }
                }
            }
            if let (Some(all), Some(mut raw)) = (&mut self.raw, raw) {
                raw.imported = usable;
                all.channels.push(raw);
            }
            if !usable {
                continue;
            }
            duration = duration.max(times.last().copied().unwrap_or(0.0));
            match path {
                "translation" | "scale" => {
                    let track = Track {
                        joint,
                        interpolation,
                        times,
                        values: vec3s(&values),
                    };
                    if path == "translation" {
                        clip.translations.push(track);
                    } else {
                        clip.scales.push(track);
                    }
                }
                "rotation" => clip.rotations.push(Track {
                    joint,
                    interpolation,
                    times,
                    values: quats,
                }),
                _ => clip.weights.push(WeightsTrack {
                    joint,
                    interpolation,
                    times,
                    width,
                    values,
                }),
            }
        }
        clip.duration = duration;
        Ok(clip)
    }
}
