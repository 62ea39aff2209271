//! Animations: channels and samplers to [`Clip`] tracks (translation, rotation, scale,
//! morph weights), and `KHR_animation_pointer` channels: node pointers to the same tracks,
//! material pointers to [`PropertyTrack`]s in [`PropertyAnimation`], the rest listed and
//! warned about (see `pointers`).

use super::accessors::{ANY_NORM_COMPS, Allowed, FLOAT, POSITION_COMPS, vec3s};
use super::pointers::{self, Target};
use super::scene::unit_quat;
use super::{Ctx, R, bounded, check_index, invalid};
use crate::asset::{Material, Mesh, RawChannel};
use crate::json;
use crate::property::{
    AnimatedProperty, PointerChannel, PointerUse, PropertyAnimation, PropertyTarget,
};
use crate::warning::WarningCode as W;
use glam::Quat;
use puppetry_anim::{Clip, Interpolation, PropertyTrack, Track, WeightsTrack};
use puppetry_rig::JointIndex;

/// The imported materials and the pointer animation being built, for pointer channels.
pub(super) struct PointerContext<'m> {
    pub materials: &'m [Material],
    pub lights: &'m [crate::asset::Light],
    pub animation: PropertyAnimation,
}

impl<'a> Ctx<'a> {
    pub(super) fn animation(
        &mut self,
        a: usize,
        joint_of_node: &[Option<JointIndex>],
        meshes: &[Mesh],
        pointer_cx: &mut PointerContext<'_>,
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
        let mut property_tracks: Vec<PropertyTrack> = Vec::new();
        for (c, ch) in anim.channels.iter().enumerate() {
            let cptr = format!("/animations/{a}/channels/{c}");
            let s = check_index(
                format!("{cptr}/sampler"),
                "sampler",
                ch.sampler,
                anim.samplers.len(),
            )?;
            let (target_node, path) = if ch.target.path == "pointer" {
                let at = format!("{cptr}/target/extensions/KHR_animation_pointer/pointer");
                let Some(pointer) = ch
                    .target
                    .extensions
                    .as_ref()
                    .and_then(|e| e.animation_pointer.as_ref())
                    .map(|p| p.pointer.as_str())
                else {
                    // Tolerated like any other path this importer cannot follow.
                    self.warnings.push(
                        W::UnknownChannelPath,
                        format!("{cptr}/target/path"),
                        format!(
                            "{label} channel {c}: target path \"pointer\" without a KHR_animation_pointer extension naming the pointer; the channel is skipped"
                        ),
                    );
                    continue;
                };
                let target =
                    pointers::parse(doc, pointer_cx.materials, pointer_cx.lights, pointer, &at)?;
                let record = |used: PointerUse| PointerChannel {
                    animation: a,
                    channel: c,
                    pointer: pointer.to_owned(),
                    used,
                };
                match target {
                    Target::Node { node, path } => {
                        pointer_cx
                            .animation
                            .channels
                            .push(record(PointerUse::Node { node, path }));
                        (Some(node), path)
                    }
                    Target::Skipped(why) => {
                        self.warnings.push(
                            W::AnimationPointerNotSupported,
                            at,
                            format!("{label} channel {c}: pointer {pointer:?} is skipped: {why}"),
                        );
                        pointer_cx
                            .animation
                            .channels
                            .push(record(PointerUse::Skipped(why)));
                        continue;
                    }
                    Target::Property(target) => {
                        let sampler = anim
                            .samplers
                            .get(s)
                            .ok_or_else(|| invalid(&cptr, "sampler vanished"))?;
                        let sptr = format!("/animations/{a}/samplers/{s}");
                        let Some(track) = self.property_track(
                            sampler,
                            &sptr,
                            &label,
                            s,
                            pointer,
                            target,
                            &mut pointer_cx.animation,
                        )?
                        else {
                            continue;
                        };
                        if property_tracks.iter().any(|t| t.property == track.property) {
                            self.warnings.push(
                                W::AnimationPointerNotSupported,
                                at,
                                format!(
                                    "{label} channel {c}: pointer {pointer:?} is animated by an earlier channel of the animation too (each target at most once); this channel is skipped"
                                ),
                            );
                            pointer_cx
                                .animation
                                .channels
                                .push(record(PointerUse::Skipped(
                                    "an earlier channel of the animation animates it".into(),
                                )));
                            continue;
                        }
                        pointer_cx
                            .animation
                            .channels
                            .push(record(PointerUse::Property(track.property)));
                        duration = duration.max(track.end());
                        property_tracks.push(track);
                        continue;
                    }
                }
            } else {
                if let Some(node) = ch.target.node {
                    check_index(format!("{cptr}/target/node"), "node", node, doc.nodes.len())?;
                }
                (ch.target.node, ch.target.path.as_str())
            };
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
            let Some(node) = target_node else { continue };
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
            let Keys {
                interpolation,
                times,
                increasing,
            } = self.keys(sampler, &sptr, &label, s, raw.is_some())?;
            // With keep_raw, a channel import cannot use is kept in `raw` only.
            let mut usable = increasing;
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
        pointer_cx.animation.tracks.push(property_tracks);
        Ok(clip)
    }

    /// A sampler's interpolation and key times, with the warnings about them. Times that do
    /// not increase are an error, or, with `keep_raw` (`raw`), `increasing: false`.
    fn keys(
        &mut self,
        sampler: &json::AnimationSampler,
        sptr: &str,
        label: &str,
        s: usize,
        raw: bool,
    ) -> R<Keys> {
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
        let mut increasing = true;
        for k in 1..times.len() {
            let (t0, t1) = (
                times.get(k - 1).copied().unwrap_or(0.0),
                times.get(k).copied().unwrap_or(0.0),
            );
            if t1 <= t0 && raw {
                increasing = false;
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
                sptr.to_owned(),
                format!(
                    "{label} sampler {s} is CUBICSPLINE with {} key (at least 2 are required); it holds that key",
                    times.len()
                ),
            );
        }
        Ok(Keys {
            interpolation,
            times,
            increasing,
        })
    }

    /// The track of a pointer channel that animates `target`: its accessor must be a float
    /// `SCALAR`/`VEC2`/`VEC3`/`VEC4` as wide as the property, one value per key (three for
    /// CUBICSPLINE), each within [`crate::MAX_TRANSFORM_MAGNITUDE`]. The property joins
    /// `animation.properties` (once per pointer target). `None`: keys `keep_raw` keeps but
    /// import cannot use.
    #[allow(clippy::too_many_arguments)]
    fn property_track(
        &mut self,
        sampler: &json::AnimationSampler,
        sptr: &str,
        label: &str,
        s: usize,
        pointer: &str,
        target: PropertyTarget,
        animation: &mut PropertyAnimation,
    ) -> R<Option<PropertyTrack>> {
        let Keys {
            interpolation,
            times,
            increasing,
        } = self.keys(sampler, sptr, label, s, self.raw.is_some())?;
        if !increasing {
            return Ok(None);
        }
        let width = target.width();
        let kind = ["SCALAR", "VEC2", "VEC3", "VEC4"][width - 1];
        let optr = format!("{sptr}/output");
        let (om, values) = self.floats(sampler.output, &optr, pointer, &[kind], FLOAT)?;
        bounded(&format!("/accessors/{}", sampler.output), pointer, &values)?;
        let per_key = if interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let expected = times.len() * per_key;
        if om.count != expected {
            return Err(invalid(
                optr,
                format!(
                    "output accessor {} has {} elements but {} keys × {per_key} need {expected} (pointer {pointer:?})",
                    sampler.output,
                    om.count,
                    times.len()
                ),
            ));
        }
        let property = match animation.properties.iter().position(|p| p.target == target) {
            Some(p) => p,
            None => {
                animation.properties.push(AnimatedProperty {
                    pointer: pointer.to_owned(),
                    target,
                });
                animation.properties.len() - 1
            }
        };
        Ok(Some(PropertyTrack {
            property,
            interpolation,
            times,
            width,
            values,
        }))
    }
}

/// What [`Ctx::keys`] reads.
struct Keys {
    interpolation: Interpolation,
    times: Vec<f32>,
    increasing: bool,
}

/// Completes the pointer animation of a file: no tracks at all when nothing is animated,
/// and the file's emissive factor and strength of each material whose emissive pointers
/// are animated (the imported material holds only their product).
pub(super) fn finish(mut animation: PropertyAnimation, doc: &json::Root) -> PropertyAnimation {
    use crate::property::MaterialField as F;
    if animation.properties.is_empty() {
        animation.tracks.clear();
        return animation;
    }
    for p in &animation.properties {
        let PropertyTarget::Material { material, field } = p.target else {
            continue;
        };
        if !matches!(field, F::EmissiveFactor | F::EmissiveStrength)
            || animation.emissive_parts.iter().any(|e| e.0 == material)
        {
            continue;
        }
        let m = doc.materials.get(material);
        let factor = m.and_then(|m| m.emissive_factor).unwrap_or([0.0; 3]);
        let strength = m
            .and_then(|m| m.extensions.as_ref())
            .and_then(|e| e.emissive_strength.as_ref())
            .and_then(|e| e.emissive_strength)
            .unwrap_or(1.0);
        animation
            .emissive_parts
            .push((material, glam::Vec3::from_array(factor), strength));
    }
    animation
}
