//! Animation rules: the file's own keys (unit rotations, increasing times), channels on
//! nodes outside every skin, morph targets no weight reaches, and rig-file limits.

use super::{Ctx, list};
use crate::finding::{Code, Span, Subject};
use crate::{LIMIT_TOLERANCE, UNIT_QUATERNION_TOLERANCE};
use puppetry_anim::Interpolation;
use puppetry_ik::constraints::{bone_axis, limit_violation};
use puppetry_rig::{JointIndex, JointKind, Transform};
use std::collections::{BTreeMap, HashSet};

pub(crate) fn run(ctx: &mut Ctx, constraints: Option<&[JointKind]>) {
    raw_keys(ctx);
    non_joints(ctx);
    morph_targets(ctx);
    if let Some(kinds) = constraints {
        rig_limits(ctx, kinds);
    }
}

/// Key times and rotation values as the file has them; one finding per accessor (samplers
/// and accessors may be shared by many channels).
fn raw_keys(ctx: &mut Ctx) {
    let mut seen_inputs = HashSet::new();
    let mut seen_outputs = HashSet::new();
    for ch in ctx.raw_channels() {
        if seen_inputs.insert(ch.input) {
            let mut span = Span::default();
            let mut first = (0usize, 0.0f32, 0.0f32);
            for (k, pair) in ch.times.windows(2).enumerate() {
                if pair[1] <= pair[0] {
                    if span.count == 0 {
                        first = (k + 1, pair[0], pair[1]);
                    }
                    span.add(k + 1);
                }
            }
            if span.count > 0 {
                let subject = Subject {
                    node: Some(ch.node),
                    animation: Some(ch.animation),
                    accessor: Some(ch.input),
                    items: span.range(),
                    ..Subject::default()
                };
                ctx.push(
                    Code::KeyTimesNotIncreasing,
                    format!("/accessors/{}", ch.input),
                    subject,
                    span.count,
                    format!(
                        "{} keys of {} channel {} ({} of {}) are not after the key before (first: key {} at {} s follows {} s)",
                        span.count,
                        ctx.animation_label(ch.animation),
                        ch.channel,
                        ch.path,
                        ctx.node_label(ch.node),
                        first.0,
                        first.2,
                        first.1
                    ),
                );
            }
        }
        if ch.path == "rotation" && seen_outputs.insert(ch.output) {
            let per_key = if ch.rotations.len() == 3 * ch.times.len() && !ch.times.is_empty() {
                3
            } else {
                1
            };
            let mut span = Span::default();
            let mut worst = (0usize, 1.0f32);
            for (k, q) in ch.rotations.iter().enumerate() {
                if per_key == 3 && k % 3 != 1 {
                    continue;
                }
                let len = q.length();
                if len.is_nan() || (len - 1.0).abs() > UNIT_QUATERNION_TOLERANCE {
                    if span.count == 0 || (len - 1.0).abs() > (worst.1 - 1.0).abs() {
                        worst = (k / per_key, len);
                    }
                    span.add(k / per_key);
                }
            }
            if span.count > 0 {
                let subject = Subject {
                    node: Some(ch.node),
                    animation: Some(ch.animation),
                    accessor: Some(ch.output),
                    items: span.range(),
                    ..Subject::default()
                };
                ctx.push(
                    Code::RotationKeyNotUnit,
                    format!("/accessors/{}", ch.output),
                    subject,
                    span.count,
                    format!(
                        "{} rotation keys of {} channel {} ({}) are not unit quaternions (worst: key {} has length {})",
                        span.count,
                        ctx.animation_label(ch.animation),
                        ch.channel,
                        ctx.node_label(ch.node),
                        worst.0,
                        worst.1
                    ),
                );
            }
        }
    }
}

/// Translation, rotation and scale channels on nodes that no skin has as a joint, in a
/// file with skins (a file without skins animates nodes, and that is the point of it).
fn non_joints(ctx: &mut Ctx) {
    let asset = ctx.asset;
    if asset.skins.iter().all(|s| s.joints.is_empty()) {
        return;
    }
    let joint_nodes: HashSet<usize> = asset
        .skins
        .iter()
        .flat_map(|s| s.joints.iter().map(|&j| ctx.node(j)))
        .collect();
    // (animation, node) → channel count; from the raw channels when there are any (they
    // also hold channels on nodes outside the scene), else from the clips.
    let mut hits: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    if asset.raw.is_some() {
        for ch in ctx.raw_channels() {
            if ch.path != "weights" && !joint_nodes.contains(&ch.node) {
                *hits.entry((ch.animation, ch.node)).or_default() += 1;
            }
        }
    } else {
        for (a, clip) in asset.clips.iter().enumerate() {
            let tracks = clip.translations.iter().map(|t| t.joint);
            let tracks = tracks
                .chain(clip.rotations.iter().map(|t| t.joint))
                .chain(clip.scales.iter().map(|t| t.joint));
            for j in tracks {
                let node = ctx.node(j);
                if !joint_nodes.contains(&node) {
                    *hits.entry((a, node)).or_default() += 1;
                }
            }
        }
    }
    for ((a, node), channels) in hits {
        let why = match asset.joint_of_node.get(node).copied().flatten() {
            None => "which is not in the imported scene".to_owned(),
            Some(j) if is_above_a_skin(ctx, j) => {
                "which is above a skin's joints (it moves the whole skin)".to_owned()
            }
            Some(_) => "which no skin uses".to_owned(),
        };
        ctx.push(
            Code::ClipAnimatesNonJoint,
            format!("/nodes/{node}"),
            Subject {
                node: Some(node),
                animation: Some(a),
                ..Subject::default()
            },
            channels,
            format!(
                "{} has {channels} channels on {}, {why}",
                ctx.animation_label(a),
                ctx.node_label(node)
            ),
        );
    }
}

fn is_above_a_skin(ctx: &Ctx, joint: JointIndex) -> bool {
    ctx.asset.skins.iter().any(|s| {
        s.joints
            .iter()
            .any(|&j| ctx.asset.skeleton.is_ancestor_or_self(joint, j))
    })
}

/// Targets of drawn meshes whose weight is zero in the mesh's defaults, on every node that
/// draws it and in every key of every clip on those nodes.
fn morph_targets(ctx: &mut Ctx) {
    let asset = ctx.asset;
    for (m, mesh) in asset.meshes.iter().enumerate() {
        let targets = mesh.weights.len();
        let nodes: Vec<JointIndex> = asset
            .instances
            .iter()
            .filter(|i| i.mesh == m)
            .map(|i| i.joint)
            .collect();
        if targets == 0 || nodes.is_empty() {
            continue;
        }
        let mut weighted: Vec<bool> = mesh.weights.iter().map(|&w| w != 0.0).collect();
        for inst in asset.instances.iter().filter(|i| i.mesh == m) {
            for (t, &w) in inst.weights.iter().flatten().enumerate() {
                if let Some(b) = weighted.get_mut(t) {
                    *b |= w != 0.0;
                }
            }
        }
        for clip in &asset.clips {
            for track in clip.weights.iter().filter(|t| nodes.contains(&t.joint)) {
                let width = track.width.max(1);
                let cubic = track.interpolation == Interpolation::CubicSpline;
                for (block, values) in track.values.chunks(width).enumerate() {
                    // Cubic spline: in-tangents, values, out-tangents per key.
                    if cubic && block % 3 != 1 {
                        continue;
                    }
                    for (t, &w) in values.iter().enumerate() {
                        if let Some(b) = weighted.get_mut(t) {
                            *b |= w != 0.0;
                        }
                    }
                }
            }
        }
        let mut span = Span::default();
        let mut names = Vec::new();
        for (t, &w) in weighted.iter().enumerate() {
            if !w {
                span.add(t);
                names.push(
                    mesh.target_names
                        .get(t)
                        .cloned()
                        .unwrap_or_else(|| format!("target {t}")),
                );
            }
        }
        if span.count == 0 {
            continue;
        }
        let label = if mesh.name.is_empty() {
            format!("mesh {m}")
        } else {
            format!("mesh {m} ({:?})", mesh.name)
        };
        ctx.push(
            Code::MorphTargetNeverWeighted,
            format!("/meshes/{m}"),
            Subject {
                mesh: Some(m),
                items: span.range(),
                ..Subject::default()
            },
            span.count,
            format!(
                "{} of the {targets} morph targets of {label} have weight 0 in the defaults, on every node and in every clip: {}",
                span.count,
                list(&names)
            ),
        );
    }
}

/// Every rotation and translation key of every clip against the joint's kind in the rig
/// file, measured as the IK constraints measure it ([`limit_violation`]).
fn rig_limits(ctx: &mut Ctx, kinds: &[JointKind]) {
    let per_key = |i: Interpolation| {
        if i == Interpolation::CubicSpline {
            3
        } else {
            1
        }
    };
    for (a, clip) in ctx.asset.clips.iter().enumerate() {
        for t in &clip.rotations {
            let keys = Keys {
                animation: a,
                joint: t.joint,
                path: "rotation",
                per_key: per_key(t.interpolation),
                len: t.values.len(),
            };
            limit_track(ctx, kinds, &keys, |k, local| {
                if let Some(q) = t.values.get(k) {
                    local.rotation = *q;
                }
            });
        }
        for t in &clip.translations {
            let keys = Keys {
                animation: a,
                joint: t.joint,
                path: "translation",
                per_key: per_key(t.interpolation),
                len: t.values.len(),
            };
            limit_track(ctx, kinds, &keys, |k, local| {
                if let Some(v) = t.values.get(k) {
                    local.translation = *v;
                }
            });
        }
    }
}

/// One track, for [`limit_track`].
struct Keys {
    animation: usize,
    joint: JointIndex,
    path: &'static str,
    /// 3 for CUBICSPLINE (in-tangent, value, out-tangent), else 1.
    per_key: usize,
    /// Number of values.
    len: usize,
}

/// Checks each key value of a track, written into the rest transform by `apply`.
fn limit_track(
    ctx: &mut Ctx,
    kinds: &[JointKind],
    keys: &Keys,
    apply: impl Fn(usize, &mut Transform),
) {
    let asset = ctx.asset;
    let j = keys.joint.get();
    let kind = kinds.get(j).copied().unwrap_or(JointKind::Free);
    let Some(&rest) = asset.skeleton.rest_pose().get(j) else {
        return;
    };
    if kind == JointKind::Free {
        return;
    }
    let axis = bone_axis(&asset.skeleton, keys.joint);
    let mut span = Span::default();
    let mut worst = (0usize, 0.0f32);
    for k in (0..keys.len).filter(|k| keys.per_key == 1 || k % 3 == 1) {
        let mut local = rest;
        apply(k, &mut local);
        let v = limit_violation(&kind, &rest, axis, &local);
        if v > LIMIT_TOLERANCE {
            if v > worst.1 {
                worst = (k / keys.per_key, v);
            }
            span.add(k / keys.per_key);
        }
    }
    if span.count == 0 {
        return;
    }
    let (a, path) = (keys.animation, keys.path);
    let node = ctx.node(keys.joint);
    let channel = ctx.channel(a, node, path);
    let excess = if path == "rotation" {
        format!("{:.2}°", worst.1.to_degrees())
    } else {
        format!("{:.4} m", worst.1)
    };
    ctx.push(
        Code::RigLimitViolated,
        channel.map_or_else(
            || format!("/animations/{a}"),
            |c| format!("/animations/{a}/channels/{}", c.channel),
        ),
        Subject {
            node: Some(node),
            animation: Some(a),
            accessor: channel.map(|c| c.output),
            items: span.range(),
            ..Subject::default()
        },
        span.count,
        format!(
            "{} {path} keys of {} take {} ({} in the rig file) outside its limits (worst: key {} by {excess})",
            span.count,
            ctx.animation_label(a),
            ctx.node_label(node),
            kind.name(),
            worst.0
        ),
    );
}
