//! Skin rules: influences of every primitive drawn with a skin, inverse bind matrices,
//! joint scale, and the skin's root.

use super::{Ctx, list};
use crate::finding::{Code, Span, Subject};
use crate::{BIND_TOLERANCE, SINGULAR_TOLERANCE, UNIFORM_SCALE_TOLERANCE, WEIGHT_SUM_TOLERANCE};
use glam::{Mat3, Mat4, Vec3};
use puppetry_rig::JointIndex;

pub(crate) fn run(ctx: &mut Ctx) {
    let asset = ctx.asset;
    // Skins each mesh is drawn with (a mesh may be drawn by several skinned nodes).
    let mut skins_of_mesh: Vec<Vec<usize>> = vec![Vec::new(); asset.meshes.len()];
    for inst in &asset.instances {
        if let (Some(s), Some(list)) = (inst.skin, skins_of_mesh.get_mut(inst.mesh))
            && !list.contains(&s)
        {
            list.push(s);
        }
    }
    // Total positive weight per skin joint, over every vertex drawn with the skin.
    let mut used: Vec<Vec<f32>> = asset
        .skins
        .iter()
        .map(|s| vec![0.0; s.joints.len()])
        .collect();
    for (m, skins) in skins_of_mesh.iter().enumerate() {
        if skins.is_empty() {
            continue;
        }
        let prims = asset.meshes.get(m).map_or(0, |mesh| mesh.primitives.len());
        for p in 0..prims {
            weights(ctx, m, p);
            for &s in skins {
                if let Some(used) = used.get_mut(s) {
                    joints(ctx, m, p, s, used);
                }
            }
        }
    }
    for (s, used) in used.iter().enumerate() {
        unused_joints(ctx, s, used);
        inverse_bind(ctx, s, used, &skins_of_mesh);
        roots(ctx, s);
    }
    scales(ctx);
}

/// Accessor of influence set `set` (`joints`: `JOINTS_n`, else `WEIGHTS_n`).
fn accessor(ctx: &Ctx, mesh: usize, primitive: usize, set: usize, joints: bool) -> Option<usize> {
    let raw = ctx
        .asset
        .raw
        .as_ref()?
        .primitives
        .get(mesh)?
        .get(primitive)?;
    if joints {
        raw.joints.get(set)
    } else {
        raw.weights.get(set)
    }
    .copied()
}

/// Sums, negative weights and slots past four, per vertex.
fn weights(ctx: &mut Ctx, m: usize, p: usize) {
    let Some(inf) = ctx.influences(m, p) else {
        return;
    };
    let per = inf.per_vertex.max(1);
    let [mut unnormalised, mut negative, mut empty, mut many] = [Span::default(); 4];
    let mut worst = (0usize, 1.0f32);
    let mut most_negative = (0usize, 0usize, 0.0f32);
    let mut negative_set = 0;
    for (v, w) in inf.weights.chunks(per).enumerate() {
        let sum: f32 = w.iter().sum();
        if w.iter().all(|&x| x == 0.0) {
            empty.add(v);
        } else if (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
            unnormalised.add(v);
            if (sum - 1.0).abs() > (worst.1 - 1.0).abs() || unnormalised.count == 1 {
                worst = (v, sum);
            }
        }
        if let Some((slot, &x)) = w
            .iter()
            .enumerate()
            .filter(|(_, x)| **x < 0.0)
            .min_by(|a, b| a.1.total_cmp(b.1))
        {
            if negative.count == 0 || x < most_negative.2 {
                most_negative = (v, slot, x);
                negative_set = slot / 4;
            }
            negative.add(v);
        }
        if w.iter().skip(4).any(|&x| x != 0.0) {
            many.add(v);
        }
    }
    let label = ctx.primitive_label(m, p);
    let at = |set: usize| format!("/meshes/{m}/primitives/{p}/attributes/WEIGHTS_{set}");
    let subject = |ctx: &Ctx, span: &Span, set: usize| Subject {
        mesh: Some(m),
        primitive: Some(p),
        accessor: accessor(ctx, m, p, set, false),
        vertices: span.range(),
        ..Subject::default()
    };
    if empty.count > 0 {
        let s = subject(ctx, &empty, 0);
        ctx.push(
            Code::VertexWithoutInfluence,
            at(0),
            s,
            empty.count,
            format!(
                "{} vertices of {label} have no non-zero weight (vertices {}..={}): skinning moves them to the origin",
                empty.count, empty.first, empty.last
            ),
        );
    }
    if unnormalised.count > 0 {
        let s = subject(ctx, &unnormalised, 0);
        ctx.push(
            Code::WeightsNotNormalized,
            at(0),
            s,
            unnormalised.count,
            format!(
                "{} vertices of {label} have weights that do not sum to 1 within {WEIGHT_SUM_TOLERANCE} (worst: vertex {} sums to {})",
                unnormalised.count, worst.0, worst.1
            ),
        );
    }
    if negative.count > 0 {
        let s = subject(ctx, &negative, negative_set);
        ctx.push(
            Code::NegativeWeight,
            at(negative_set),
            s,
            negative.count,
            format!(
                "{} vertices of {label} have a negative weight (most negative: vertex {} slot {} is {})",
                negative.count, most_negative.0, most_negative.1, most_negative.2
            ),
        );
    }
    if many.count > 0 {
        let s = subject(ctx, &many, 1);
        ctx.push(
            Code::MoreThanFourInfluences,
            at(1),
            s,
            many.count,
            format!(
                "{} vertices of {label} have non-zero weights past the first four (in JOINTS_1 and later; {} slots per vertex)",
                many.count, inf.per_vertex
            ),
        );
    }
}

/// Joint indices against skin `s`'s joint count; adds up each joint's positive weight.
fn joints(ctx: &mut Ctx, m: usize, p: usize, s: usize, used: &mut [f32]) {
    let Some(inf) = ctx.influences(m, p) else {
        return;
    };
    let count = used.len();
    let per = inf.per_vertex.max(1);
    let mut outside = Span::default();
    let mut first_bad = (0usize, 0u16, 0usize);
    let mut slot_of = 0;
    for (v, (js, ws)) in inf
        .joints
        .chunks(per)
        .zip(inf.weights.chunks(per))
        .enumerate()
    {
        let mut bad = None;
        for (slot, (&j, &w)) in js.iter().zip(ws).enumerate() {
            if w == 0.0 {
                continue;
            }
            match used.get_mut(usize::from(j)) {
                Some(u) => *u += w.max(0.0),
                None => bad = bad.or(Some((slot, j))),
            }
        }
        if let Some((slot, j)) = bad {
            if outside.count == 0 {
                first_bad = (v, j, slot);
                slot_of = slot / 4;
            }
            outside.add(v);
        }
    }
    if outside.count == 0 {
        return;
    }
    let label = ctx.primitive_label(m, p);
    let subject = Subject {
        mesh: Some(m),
        primitive: Some(p),
        skin: Some(s),
        accessor: accessor(ctx, m, p, slot_of, true),
        vertices: outside.range(),
        ..Subject::default()
    };
    ctx.push(
        Code::JointOutsideSkin,
        format!("/meshes/{m}/primitives/{p}/attributes/JOINTS_{slot_of}"),
        subject,
        outside.count,
        format!(
            "{} vertices of {label} weight joints that skin {s} (with {count} joints) does not have (first: vertex {} slot {} names joint {})",
            outside.count, first_bad.0, first_bad.2, first_bad.1
        ),
    );
}

fn unused_joints(ctx: &mut Ctx, s: usize, used: &[f32]) {
    let Some(skin) = ctx.asset.skins.get(s) else {
        return;
    };
    // A skin no mesh is drawn with is not about deformation.
    if used.iter().all(|&u| u <= 0.0) {
        return;
    }
    let mut span = Span::default();
    let mut names = Vec::new();
    for (k, (&u, &j)) in used.iter().zip(&skin.joints).enumerate() {
        if u <= 0.0 {
            span.add(k);
            let node = ctx.node(j);
            names.push(
                ctx.asset
                    .node_names
                    .get(node)
                    .filter(|n| !n.is_empty())
                    .cloned()
                    .unwrap_or_else(|| format!("node {node}")),
            );
        }
    }
    if span.count == 0 {
        return;
    }
    let subject = Subject {
        skin: Some(s),
        items: span.range(),
        ..Subject::default()
    };
    ctx.push(
        Code::JointUnused,
        format!("/skins/{s}/joints"),
        subject,
        span.count,
        format!(
            "{} of the {} joints of skin {s} carry no weight on any vertex: {}",
            span.count,
            used.len(),
            list(&names)
        ),
    );
}

/// The largest extent of the positions of the meshes drawn with skin `s` (at least 1e-6).
fn skinned_size(ctx: &Ctx, s: usize, skins_of_mesh: &[Vec<usize>]) -> f32 {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for (m, skins) in skins_of_mesh.iter().enumerate() {
        if !skins.contains(&s) {
            continue;
        }
        for prim in ctx
            .asset
            .meshes
            .get(m)
            .map_or(&[][..], |mesh| &mesh.primitives)
        {
            for &p in &prim.positions {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
    }
    (hi - lo).max_element().max(1e-6)
}

/// Singular inverse bind matrices; and, among the joints that carry weight, rest joint
/// matrices (world × inverse bind) that differ from the one of the most weighted joint: a
/// common transform only moves the mesh, a different one deforms it before any key.
fn inverse_bind(ctx: &mut Ctx, s: usize, weight: &[f32], skins_of_mesh: &[Vec<usize>]) {
    let Some(skin) = ctx.asset.skins.get(s) else {
        return;
    };
    let accessor = ctx
        .asset
        .raw
        .as_ref()
        .and_then(|r| r.inverse_bind_accessors.get(s).copied().flatten());
    let joint_matrix = |k: usize| {
        let world = skin
            .joints
            .get(k)
            .and_then(|j| ctx.world.get(j.get()))
            .copied()
            .unwrap_or(Mat4::IDENTITY);
        world * skin.inverse_bind.get(k).copied().unwrap_or(Mat4::IDENTITY)
    };
    let mut singular = Span::default();
    let mut flattest = (0usize, f32::MAX);
    for (k, ibm) in skin.inverse_bind.iter().enumerate() {
        let volume = axis_volume(ibm);
        if volume < SINGULAR_TOLERANCE {
            if volume < flattest.1 {
                flattest = (k, volume);
            }
            singular.add(k);
        }
    }
    // The reference: the most weighted joint with an invertible rest joint matrix.
    let reference = weight
        .iter()
        .enumerate()
        .filter(|&(k, &w)| w > 0.0 && axis_volume(&joint_matrix(k)) >= SINGULAR_TOLERANCE)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(k, _)| k);
    let mut mismatch = Span::default();
    let mut worst = (0usize, 0.0f32);
    let size = skinned_size(ctx, s, skins_of_mesh);
    if let Some(r) = reference {
        let to_reference = joint_matrix(r).inverse();
        for (k, &w) in weight.iter().enumerate() {
            // Singular ones are reported as such.
            let singular = skin
                .inverse_bind
                .get(k)
                .is_none_or(|m| axis_volume(m) < SINGULAR_TOLERANCE);
            if w <= 0.0 || k == r || singular {
                continue;
            }
            let off = bind_offset(to_reference * joint_matrix(k), size);
            if off > BIND_TOLERANCE {
                if off > worst.1 {
                    worst = (k, off);
                }
                mismatch.add(k);
            }
        }
    }
    let subject = |span: &Span| Subject {
        skin: Some(s),
        accessor,
        items: span.range(),
        ..Subject::default()
    };
    let joint_label = |ctx: &Ctx, k: usize| {
        skin.joints
            .get(k)
            .map(|&j| ctx.node_label(ctx.node(j)))
            .unwrap_or_default()
    };
    if singular.count > 0 {
        let label = joint_label(ctx, flattest.0);
        ctx.push(
            Code::InverseBindSingular,
            format!("/skins/{s}/inverseBindMatrices"),
            subject(&singular),
            singular.count,
            format!(
                "{} inverse bind matrices of skin {s} are singular (flattest: joint {}, {label}, axis volume {:e})",
                singular.count, flattest.0, flattest.1
            ),
        );
    }
    if mismatch.count > 0 {
        let label = joint_label(ctx, worst.0);
        let reference = joint_label(ctx, reference.unwrap_or_default());
        ctx.push(
            Code::InverseBindMismatch,
            format!("/skins/{s}/inverseBindMatrices"),
            subject(&mismatch),
            mismatch.count,
            format!(
                "{} weighted joints of skin {s} have a rest joint matrix (world × inverse bind) unlike that of the most weighted joint, {reference}: the rest pose is not the bind pose (worst: joint {}, {label}, off by {:.4}; translation relative to the mesh size {size:.4})",
                mismatch.count,
                worst.0,
                worst.1
            ),
        );
    }
}

/// `|det| / (|c0| |c1| |c2|)` of the 3×3 part: 1 for orthogonal axes of any lengths, 0 for
/// flat ones (and for a zero axis).
fn axis_volume(m: &Mat4) -> f32 {
    let m3 = Mat3::from_mat4(*m);
    let lengths = m3.x_axis.length() * m3.y_axis.length() * m3.z_axis.length();
    if lengths.is_nan() || lengths <= 0.0 {
        return 0.0;
    }
    (m3.determinant().abs() / lengths).min(1.0)
}

/// How far a rest joint matrix is from the identity: the 3×3 part's largest difference,
/// or the translation over `size`, whichever is larger.
fn bind_offset(joint: Mat4, size: f32) -> f32 {
    let m3 = Mat3::from_mat4(joint) - Mat3::IDENTITY;
    let linear = m3
        .to_cols_array()
        .iter()
        .fold(0.0f32, |a, v| a.max(v.abs()));
    let translation = joint.w_axis.truncate().length() / size;
    linear.max(translation)
}

/// The joint with the lowest skeleton index is the only candidate for a root joint
/// (parents come before children); the closest common ancestor of all the joints is the
/// first ancestor of it whose contiguous sub-tree spans the lowest and highest joint.
fn roots(ctx: &mut Ctx, s: usize) {
    let Some(skin) = ctx.asset.skins.get(s) else {
        return;
    };
    let skel = &ctx.asset.skeleton;
    let (Some(&lo), Some(&hi)) = (skin.joints.iter().min(), skin.joints.iter().max()) else {
        return;
    };
    let spans = |a: JointIndex| {
        let r = skel.subtree(a);
        r.contains(&lo.get()) && r.contains(&hi.get())
    };
    let mut common = Some(lo);
    while let Some(a) = common
        && !spans(a)
    {
        common = skel.parent(a);
    }
    if common != Some(lo) {
        let where_ = match common {
            Some(a) => format!(
                "their closest common ancestor is {}, which is not a joint of the skin",
                ctx.node_label(ctx.node(a))
            ),
            None => "they lie in separate trees of the scene".to_owned(),
        };
        let tops: Vec<String> = skin
            .joints
            .iter()
            .filter(|&&j| {
                skel.parent(j)
                    .is_none_or(|p| !skin.joints.iter().any(|&o| skel.is_ancestor_or_self(o, p)))
            })
            .map(|&j| ctx.node_label(ctx.node(j)))
            .collect();
        ctx.push(
            Code::SkinNoCommonRoot,
            format!("/skins/{s}/joints"),
            Subject {
                skin: Some(s),
                node: common.map(|a| ctx.node(a)),
                ..Subject::default()
            },
            tops.len(),
            format!(
                "skin {s} has {} top-level joints ({}): {where_}",
                tops.len(),
                list(&tops)
            ),
        );
    }
    if let Some(root) = skin.skeleton_root
        && common.is_none_or(|c| !skel.is_ancestor_or_self(root, c))
    {
        let expected = common.map_or_else(
            || "the joints have no common ancestor".to_owned(),
            |c| {
                format!(
                    "the joints' closest common root is {}",
                    ctx.node_label(ctx.node(c))
                )
            },
        );
        let node = ctx.node(root);
        ctx.push(
            Code::SkinSkeletonNotRoot,
            format!("/skins/{s}/skeleton"),
            Subject {
                skin: Some(s),
                node: Some(node),
                ..Subject::default()
            },
            1,
            format!(
                "skin {s}'s skeleton is {}, but {expected}",
                ctx.node_label(node)
            ),
        );
    }
}

/// Rest and keyed scale of every joint of every skin.
fn scales(ctx: &mut Ctx) {
    let asset = ctx.asset;
    let mut is_joint = vec![false; asset.skeleton.len()];
    for skin in &asset.skins {
        for j in &skin.joints {
            if let Some(b) = is_joint.get_mut(j.get()) {
                *b = true;
            }
        }
    }
    for (j, rest) in asset.skeleton.rest_pose().iter().enumerate() {
        if !is_joint.get(j).copied().unwrap_or(false) {
            continue;
        }
        let node = ctx.node(JointIndex(j as u32));
        let label = ctx.node_label(node);
        let s = rest.scale;
        let subject = Subject {
            node: Some(node),
            ..Subject::default()
        };
        if s.min_element() < 0.0 {
            ctx.push(
                Code::JointScaleNegative,
                format!("/nodes/{node}"),
                subject.clone(),
                1,
                format!("joint {label} has rest scale {:?}", s.to_array()),
            );
        }
        if non_uniform(s) {
            ctx.push(
                Code::JointScaleNonUniform,
                format!("/nodes/{node}"),
                subject,
                1,
                format!("joint {label} has rest scale {:?}", s.to_array()),
            );
        }
    }
    for (a, clip) in asset.clips.iter().enumerate() {
        for track in &clip.scales {
            if !is_joint.get(track.joint.get()).copied().unwrap_or(false) {
                continue;
            }
            let per_key = if track.values.len() == 3 * track.times.len() {
                3
            } else {
                1
            };
            let (mut negative, mut uneven) = (Span::default(), Span::default());
            let (mut neg_value, mut uneven_value) = (Vec3::ONE, Vec3::ONE);
            for (k, v) in track.values.iter().enumerate() {
                if per_key == 3 && k % 3 != 1 {
                    continue;
                }
                let key = k / per_key;
                if v.min_element() < 0.0 {
                    if negative.count == 0 {
                        neg_value = *v;
                    }
                    negative.add(key);
                }
                if non_uniform(*v) {
                    if uneven.count == 0 {
                        uneven_value = *v;
                    }
                    uneven.add(key);
                }
            }
            let node = ctx.node(track.joint);
            let channel = ctx.channel(a, node, "scale");
            let pointer = channel.map_or_else(
                || format!("/animations/{a}"),
                |c| format!("/animations/{a}/channels/{}", c.channel),
            );
            let label = format!(
                "{} keys of {}",
                ctx.animation_label(a),
                ctx.node_label(node)
            );
            for (code, span, value) in [
                (Code::JointScaleNegative, negative, neg_value),
                (Code::JointScaleNonUniform, uneven, uneven_value),
            ] {
                if span.count == 0 {
                    continue;
                }
                let subject = Subject {
                    node: Some(node),
                    animation: Some(a),
                    accessor: channel.map(|c| c.output),
                    items: span.range(),
                    ..Subject::default()
                };
                ctx.push(
                    code,
                    pointer.clone(),
                    subject,
                    span.count,
                    format!(
                        "{} scale {label} (keys {}..={}; key {} is {:?})",
                        span.count,
                        span.first,
                        span.last,
                        span.first,
                        value.to_array()
                    ),
                );
            }
        }
    }
}

fn non_uniform(s: Vec3) -> bool {
    let a = s.abs();
    let (lo, hi) = (a.min_element(), a.max_element());
    // A zero scale (a hidden part) is uniform.
    hi > 0.0 && (lo.is_nan() || lo <= 0.0 || hi / lo - 1.0 > UNIFORM_SCALE_TOLERANCE)
}
