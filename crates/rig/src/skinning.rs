//! CPU reference skinning: linear blend skinning with any number of influences per vertex.
//! It is the oracle the GPU path is tested against.
//!
//! `skinned = Σ_k w_k · joint_matrix[j_k] · p`, with `joint_matrix[j] = model[joint j] ·
//! inverse_bind[j]` (see [`joint_matrices`]); weights that do not sum to 1 are renormalised;
//! normals use the inverse-transpose of the blended matrix.

use glam::{Mat3, Mat4, Vec3, Vec4};

/// Per-vertex joint influences, `per_vertex` slots per vertex (4 per JOINTS_n set).
/// Slot `k` of vertex `v` is at `v * per_vertex + k`. Joint indices index the skin's
/// joint list (not the skeleton).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Influences {
    /// Slots per vertex (a multiple of 4 for glTF data, but any count works).
    pub per_vertex: usize,
    /// Skin-joint index per slot.
    pub joints: Vec<u16>,
    /// Weight per slot (zero for an unused slot).
    pub weights: Vec<f32>,
}

impl Influences {
    /// Number of vertices described.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.joints.len().checked_div(self.per_vertex).unwrap_or(0)
    }

    /// Largest number of non-zero weights on any vertex.
    #[must_use]
    pub fn max_used(&self) -> usize {
        if self.per_vertex == 0 {
            return 0;
        }
        self.weights
            .chunks(self.per_vertex)
            .map(|w| w.iter().filter(|&&x| x != 0.0).count())
            .max()
            .unwrap_or(0)
    }
}

/// Skinning matrices `model[joint j] · inverse_bind[j]` for one skin. `skin_joints[j]` is
/// the skeleton joint of skin joint `j`; `model` holds model-space joint transforms.
///
/// # Panics
/// When the slices disagree in length or a joint index is out of range.
pub fn joint_matrices(
    model: &[Mat4],
    skin_joints: &[crate::JointIndex],
    inverse_bind: &[Mat4],
    out: &mut [Mat4],
) {
    assert!(skin_joints.len() == inverse_bind.len() && out.len() >= skin_joints.len());
    for ((o, j), ib) in out.iter_mut().zip(skin_joints).zip(inverse_bind) {
        *o = model[j.get()] * *ib;
    }
}

/// Blended matrix of one vertex, renormalised; `None` when all weights are zero.
#[inline]
fn blended(matrices: &[Mat4], joints: &[u16], weights: &[f32]) -> Option<Mat4> {
    let mut sum = 0.0;
    let mut m = Mat4::ZERO;
    for (&j, &w) in joints.iter().zip(weights) {
        if w != 0.0 {
            let jm = matrices.get(j as usize)?;
            m += *jm * w;
            sum += w;
        }
    }
    if sum <= 0.0 || !sum.is_finite() {
        return None;
    }
    if (sum - 1.0).abs() > 1e-6 {
        m *= 1.0 / sum;
    }
    Some(m)
}

/// Skins positions (and optionally normals and tangents) with linear blend skinning.
/// A vertex whose weights are all zero, or that names a joint outside `matrices`, keeps
/// its input. Outputs are in the space of the joint matrices (model space for glTF).
///
/// # Panics
/// When output slices are shorter than the inputs or `influences` covers fewer vertices.
#[allow(clippy::too_many_arguments)] // the signature is shared with callers
pub fn skin(
    matrices: &[Mat4],
    influences: &Influences,
    positions: &[Vec3],
    normals: Option<&[Vec3]>,
    tangents: Option<&[Vec4]>,
    out_positions: &mut [Vec3],
    mut out_normals: Option<&mut [Vec3]>,
    mut out_tangents: Option<&mut [Vec4]>,
) {
    let k = influences.per_vertex;
    assert!(influences.vertex_count() >= positions.len() && out_positions.len() >= positions.len());
    for v in 0..positions.len() {
        let range = v * k..(v + 1) * k;
        let m = blended(
            matrices,
            &influences.joints[range.clone()],
            &influences.weights[range],
        );
        let Some(m) = m else {
            out_positions[v] = positions[v];
            if let (Some(n), Some(o)) = (normals, out_normals.as_deref_mut()) {
                o[v] = n[v];
            }
            if let (Some(t), Some(o)) = (tangents, out_tangents.as_deref_mut()) {
                o[v] = t[v];
            }
            continue;
        };
        out_positions[v] = m.transform_point3(positions[v]);
        let linear = Mat3::from_mat4(m);
        if let (Some(n), Some(o)) = (normals, out_normals.as_deref_mut()) {
            let nm = linear.inverse().transpose();
            o[v] = (nm * n[v]).normalize_or_zero();
        }
        if let (Some(t), Some(o)) = (tangents, out_tangents.as_deref_mut()) {
            let d = (linear * t[v].truncate()).normalize_or_zero();
            o[v] = d.extend(t[v].w);
        }
    }
}

/// Positions-only skinning with exactly `K` influences per vertex — the hot path the
/// benchmarks measure. Weights are used as given (assumed to sum to 1).
///
/// # Panics
/// When the slices are too short.
pub fn skin_positions_fixed<const K: usize>(
    matrices: &[Mat4],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    out: &mut [Vec3],
) {
    let n = positions.len();
    assert!(joints.len() >= n && weights.len() >= n && out.len() >= n);
    for v in 0..n {
        let p = positions[v].extend(1.0);
        let mut acc = Vec4::ZERO;
        for k in 0..K {
            let m = &matrices[joints[v][k] as usize];
            acc += (*m * p) * weights[v][k];
        }
        out[v] = acc.truncate();
    }
}

/// Applies morph targets: `out = base + Σ_i weight_i · delta_i`. Targets shorter than
/// `base` are ignored past their end.
pub fn apply_morph(base: &[Vec3], deltas: &[&[Vec3]], weights: &[f32], out: &mut [Vec3]) {
    out[..base.len()].copy_from_slice(base);
    for (delta, &w) in deltas.iter().zip(weights) {
        if w == 0.0 {
            continue;
        }
        for (o, d) in out.iter_mut().zip(delta.iter()) {
            *o += *d * w;
        }
    }
}
