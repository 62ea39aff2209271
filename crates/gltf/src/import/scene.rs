//! The node hierarchy: parents (forest check), the scene's roots, and each node's rest
//! transform.

use super::{R, bounded, check_index, fail, finite, invalid};
use crate::asset::{Mesh, MeshInstance};
use crate::error::ImportErrorKind as K;
use crate::import::ImportOptions;
use crate::json;
use crate::warning::{WarningCode as W, Warnings};
use glam::{Mat4, Quat, Vec3};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};

/// Parent of every node; errors for out-of-range children, two parents and cycles.
pub(super) fn parents(doc: &json::Root) -> R<Vec<Option<usize>>> {
    let n = doc.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for (i, node) in doc.nodes.iter().enumerate() {
        for (k, &c) in node.children.iter().enumerate() {
            let ptr = format!("/nodes/{i}/children/{k}");
            check_index(&ptr, "node", c, n)?;
            if c == i {
                return Err(fail(
                    ptr,
                    K::Hierarchy(format!("node {i} is its own child")),
                ));
            }
            let slot = parent
                .get_mut(c)
                .ok_or_else(|| invalid(&ptr, "node vanished"))?;
            if let Some(p) = *slot {
                return Err(fail(
                    ptr,
                    K::Hierarchy(format!("node {c} has two parents: node {p} and node {i}")),
                ));
            }
            *slot = Some(i);
        }
    }
    // Every node has at most one parent, so a cycle is a loop when walking up.
    let mut walk_of = vec![usize::MAX; n];
    for start in 0..n {
        if walk_of.get(start) != Some(&usize::MAX) {
            continue;
        }
        let mut j = start;
        loop {
            match walk_of.get(j) {
                Some(&w) if w == start => {
                    return Err(fail(
                        format!("/nodes/{j}/children"),
                        K::Hierarchy(format!("the node hierarchy has a cycle through node {j}")),
                    ));
                }
                Some(&w) if w != usize::MAX => break,
                _ => {}
            }
            if let Some(w) = walk_of.get_mut(j) {
                *w = start;
            }
            match parent.get(j).copied().flatten() {
                Some(p) => j = p,
                None => break,
            }
        }
    }
    Ok(parent)
}

pub(super) fn choose_scene(
    doc: &json::Root,
    options: &ImportOptions,
    parents: &[Option<usize>],
) -> R<(Option<usize>, Vec<usize>)> {
    let index = match (options.scene, doc.scene) {
        (Some(s), _) => Some(check_index("/scenes", "scene", s, doc.scenes.len())?),
        (None, Some(s)) => Some(check_index("/scene", "scene", s, doc.scenes.len())?),
        (None, None) if !doc.scenes.is_empty() => Some(0),
        (None, None) => None,
    };
    let Some(index) = index else {
        let roots = (0..doc.nodes.len())
            .filter(|&n| parents.get(n).copied().flatten().is_none())
            .collect();
        return Ok((None, roots));
    };
    let scene = doc
        .scenes
        .get(index)
        .ok_or_else(|| invalid("/scenes", "scene vanished"))?;
    let mut seen = vec![false; doc.nodes.len()];
    for (k, &r) in scene.nodes.iter().enumerate() {
        let ptr = format!("/scenes/{index}/nodes/{k}");
        check_index(&ptr, "node", r, doc.nodes.len())?;
        if let Some(p) = parents.get(r).copied().flatten() {
            return Err(fail(
                ptr,
                K::Hierarchy(format!("scene root node {r} is a child of node {p}")),
            ));
        }
        if let Some(s) = seen.get_mut(r) {
            if *s {
                return Err(fail(ptr, K::Hierarchy(format!("node {r} is listed twice"))));
            }
            *s = true;
        }
    }
    Ok((Some(index), scene.nodes.clone()))
}

pub(super) fn node_rest(node: &json::Node, n: usize) -> R<Transform> {
    if let Some(m) = &node.matrix {
        let ptr = format!("/nodes/{n}/matrix");
        bounded(&ptr, "matrix", &m[..])?;
        let row3 = [m[3], m[7], m[11], m[15]];
        if row3[0].abs() > 1e-6
            || row3[1].abs() > 1e-6
            || row3[2].abs() > 1e-6
            || (row3[3] - 1.0).abs() > 1e-6
        {
            return Err(invalid(
                ptr,
                format!("matrix is not affine: last row is {row3:?}, expected [0, 0, 0, 1]"),
            ));
        }
        let mat = Mat4::from_cols_array(m);
        let t = Transform::from_mat4(mat);
        if t.is_finite() {
            return Ok(t);
        }
        // A singular matrix (zero scale) has no rotation to recover.
        return Ok(Transform::from_trs(
            mat.w_axis.truncate(),
            Quat::IDENTITY,
            Vec3::new(
                mat.x_axis.truncate().length(),
                mat.y_axis.truncate().length(),
                mat.z_axis.truncate().length(),
            ),
        ));
    }
    let t = node.translation.unwrap_or([0.0; 3]);
    let r = node.rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let s = node.scale.unwrap_or([1.0; 3]);
    bounded(&format!("/nodes/{n}/translation"), "translation", &t)?;
    finite(&format!("/nodes/{n}/rotation"), "rotation", &r)?;
    bounded(&format!("/nodes/{n}/scale"), "scale", &s)?;
    let q = unit_quat(Quat::from_array(r)).ok_or_else(|| {
        invalid(
            format!("/nodes/{n}/rotation"),
            format!("rotation {r:?} has length 0, not a unit quaternion"),
        )
    })?;
    Ok(Transform::from_trs(
        Vec3::from_array(t),
        q,
        Vec3::from_array(s),
    ))
}

/// Normalizes in f64, so that huge (squares past f32) and tiny finite quaternions become
/// unit ones too; `None` for a zero quaternion.
pub(super) fn unit_quat(q: Quat) -> Option<Quat> {
    let v = q.to_array().map(f64::from);
    let len = v.iter().map(|c| c * c).sum::<f64>().sqrt();
    if !(len > 1e-30 && len.is_finite()) {
        return None;
    }
    // Already unit to f32 precision: keep the bits, so export → import → export is stable.
    if (len - 1.0).abs() < 1e-6 {
        return Some(q);
    }
    let u = v.map(|c| (c / len) as f32);
    Some(Quat::from_array(u))
}

/// The imported scene's nodes as a [`Skeleton`] (depth-first from the roots), and the maps
/// between glTF nodes and skeleton joints.
pub(super) struct SceneGraph {
    /// The scene imported; `None` for a file without scenes (every parentless node).
    pub(super) index: Option<usize>,
    pub(super) skeleton: Skeleton,
    pub(super) node_of_joint: Vec<usize>,
    pub(super) joint_of_node: Vec<Option<JointIndex>>,
}

/// Checks the hierarchy, picks the scene and builds its skeleton; warns about every node
/// of the file that breaks a rule the importer tolerates.
pub(super) fn scene_graph(
    doc: &json::Root,
    options: &ImportOptions,
    warnings: &mut Warnings,
) -> R<SceneGraph> {
    node_warnings(doc, warnings);
    let parents = parents(doc)?;
    let (index, roots) = choose_scene(doc, options, &parents)?;
    let mut order = Vec::new();
    let mut stack: Vec<usize> = roots.iter().rev().copied().collect();
    while let Some(n) = stack.pop() {
        order.push(n);
        if let Some(node) = doc.nodes.get(n) {
            stack.extend(node.children.iter().rev());
        }
    }
    let mut raw_of_node = vec![None; doc.nodes.len()];
    for (r, &n) in order.iter().enumerate() {
        if let Some(slot) = raw_of_node.get_mut(n) {
            *slot = Some(r);
        }
    }
    let mut raw = RawSkeleton {
        joints: Vec::with_capacity(order.len()),
    };
    for &n in &order {
        let Some(node) = doc.nodes.get(n) else {
            continue;
        };
        raw.joints.push(RawJoint {
            name: node.name.clone(),
            parent: parents
                .get(n)
                .copied()
                .flatten()
                .and_then(|p| raw_of_node.get(p).copied().flatten()),
            rest: node_rest(node, n)?,
        });
    }
    // Freed before the skeleton is built: the peak of a large file's import is here.
    drop((raw_of_node, parents));
    let (skeleton, raw_to_joint) =
        Skeleton::build(&raw).map_err(|e| fail("/nodes", K::Hierarchy(e.to_string())))?;
    drop(raw);
    let mut node_of_joint = vec![0usize; order.len()];
    let mut joint_of_node: Vec<Option<JointIndex>> = vec![None; doc.nodes.len()];
    for (r, &n) in order.iter().enumerate() {
        let j = raw_to_joint.get(r).copied().unwrap_or_default();
        if let Some(slot) = node_of_joint.get_mut(j.get()) {
            *slot = n;
        }
        if let Some(slot) = joint_of_node.get_mut(n) {
            *slot = Some(j);
        }
    }

    Ok(SceneGraph {
        index,
        skeleton,
        node_of_joint,
        joint_of_node,
    })
}

/// The scene's nodes that draw a mesh, in skeleton order, and which skins they use.
pub(super) fn instances(
    doc: &json::Root,
    node_of_joint: &[usize],
    meshes: &[Mesh],
) -> R<(Vec<MeshInstance>, Vec<bool>)> {
    let mut instances = Vec::new();
    let mut skin_used = vec![false; doc.skins.len()];
    for (j, &n) in node_of_joint.iter().enumerate() {
        let Some(node) = doc.nodes.get(n) else {
            continue;
        };
        let Some(m) = node.mesh else { continue };
        let m = check_index(format!("/nodes/{n}/mesh"), "mesh", m, meshes.len())?;
        let skin = match node.skin {
            Some(s) => {
                let s = check_index(format!("/nodes/{n}/skin"), "skin", s, doc.skins.len())?;
                if let Some(u) = skin_used.get_mut(s) {
                    *u = true;
                }
                Some(s)
            }
            None => None,
        };
        let mesh = meshes.get(m).ok_or_else(|| invalid("", "mesh vanished"))?;
        let weights = match &node.weights {
            Some(w) => {
                let ptr = format!("/nodes/{n}/weights");
                if w.len() != mesh.weights.len() {
                    return Err(invalid(
                        ptr,
                        format!(
                            "{} weights but mesh {m} has {} morph targets",
                            w.len(),
                            mesh.weights.len()
                        ),
                    ));
                }
                finite(&ptr, "weight", w)?;
                Some(w.clone())
            }
            None => None,
        };
        instances.push(MeshInstance {
            joint: JointIndex(j as u32),
            mesh: m,
            skin,
            weights,
        });
    }

    Ok((instances, skin_used))
}

/// `skin` or `weights` without `mesh`, `matrix` with TRS, and matrices with shear.
fn node_warnings(doc: &json::Root, warnings: &mut Warnings) {
    for (n, node) in doc.nodes.iter().enumerate() {
        if node.mesh.is_none() {
            if let Some(s) = node.skin {
                warnings.push(
                    W::NodeSkinWithoutMesh,
                    format!("/nodes/{n}/skin"),
                    format!(
                        "node {n} has skin {s} but no mesh (skin requires mesh); it skins nothing"
                    ),
                );
            }
            if let Some(w) = &node.weights {
                warnings.push(
                    W::NodeWeightsWithoutMesh,
                    format!("/nodes/{n}/weights"),
                    format!(
                        "node {n} has {} morph weights but no mesh (weights requires mesh); they are ignored",
                        w.len()
                    ),
                );
            }
        }
        let Some(m) = &node.matrix else { continue };
        if node.translation.is_some() || node.rotation.is_some() || node.scale.is_some() {
            warnings.push(
                W::NodeMatrixAndTrs,
                format!("/nodes/{n}"),
                format!(
                    "node {n} has matrix and translation, rotation or scale (only one form is allowed); the matrix is used"
                ),
            );
        }
        if let Some(cos) = shear(m) {
            warnings.push(
                W::NodeMatrixShear,
                format!("/nodes/{n}/matrix"),
                format!(
                    "matrix has shear (two of its axes meet at cosine {cos:.4}, not 0), so it has no TRS form; the shear is dropped"
                ),
            );
        }
    }
}

/// The largest |cosine| between two axes of a matrix's upper 3×3 when above 1e-3 (about
/// 0.06° off square); `None` for orthogonal axes, zero axes and non-finite matrices.
fn shear(m: &[f32; 16]) -> Option<f32> {
    let axes = [
        Vec3::new(m[0], m[1], m[2]),
        Vec3::new(m[4], m[5], m[6]),
        Vec3::new(m[8], m[9], m[10]),
    ]
    .map(Vec3::normalize_or_zero);
    let cos = [
        axes[0].dot(axes[1]),
        axes[0].dot(axes[2]),
        axes[1].dot(axes[2]),
    ]
    .into_iter()
    .map(f32::abs)
    .fold(0.0, f32::max);
    (cos > 1e-3).then_some(cos)
}
