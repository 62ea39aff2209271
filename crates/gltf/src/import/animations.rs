//! Animations: channels and samplers to [`Clip`] tracks (translation, rotation, scale,
//! morph weights).

use super::accessors::{ANY_NORM_COMPS, Allowed, FLOAT, POSITION_COMPS, vec3s};
use super::scene::unit_quat;
use super::{Ctx, R, check_index, invalid};
use crate::asset::Mesh;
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
        let mut duration = 0.0f32;
        for (c, ch) in anim.channels.iter().enumerate() {
            let cptr = format!("/animations/{a}/channels/{c}");
            let s = check_index(
                format!("{cptr}/sampler"),
                "sampler",
                ch.sampler,
                anim.samplers.len(),
            )?;
            let Some(node) = ch.target.node else { continue };
            check_index(format!("{cptr}/target/node"), "node", node, doc.nodes.len())?;
            let Some(joint) = joint_of_node.get(node).copied().flatten() else {
                log::debug!(
                    "animation {a} channel {c} targets node {node}, outside the scene: dropped"
                );
                continue;
            };
            let path = ch.target.path.as_str();
            if !matches!(path, "translation" | "rotation" | "scale" | "weights") {
                log::debug!("animation {a} channel {c}: path {path:?} is not supported: dropped");
                continue;
            }
            let sampler = anim
                .samplers
                .get(s)
                .ok_or_else(|| invalid(&cptr, "sampler vanished"))?;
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
            for k in 1..times.len() {
                let (t0, t1) = (
                    times.get(k - 1).copied().unwrap_or(0.0),
                    times.get(k).copied().unwrap_or(0.0),
                );
                if t1 <= t0 {
                    return Err(invalid(
                        format!("/accessors/{}", sampler.input),
                        format!(
                            "key {k} time {t1} is not after key {} time {t0} (times must increase)",
                            k - 1
                        ),
                    ));
                }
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
                "rotation" => {
                    let mut quats = Vec::with_capacity(values.len() / 4);
                    for (k, q) in values.chunks_exact(4).enumerate() {
                        let q = Quat::from_xyzw(q[0], q[1], q[2], q[3]);
                        let is_value = per_key == 1 || k % 3 == 1;
                        if is_value {
                            let unit = unit_quat(q).ok_or_else(|| {
                                invalid(
                                    format!("/accessors/{}", sampler.output),
                                    format!("rotation key {} is a zero quaternion", k / per_key),
                                )
                            })?;
                            quats.push(unit);
                        } else {
                            quats.push(q);
                        }
                    }
                    clip.rotations.push(Track {
                        joint,
                        interpolation,
                        times,
                        values: quats,
                    });
                }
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
