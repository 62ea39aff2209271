//! CPU reference skinning: linear blend skinning with any number of influences per vertex.
//! It is the oracle the GPU path is tested against.
//!
//! `skinned = Σ_k w_k · joint_matrix[j_k] · p`, with `joint_matrix[j] = model[joint j] ·
//! inverse_bind[j]` (see [`joint_matrices`]); weights that do not sum to 1 are renormalised;
//! normals use the inverse-transpose of the blended matrix.
//!
//! [`skin`] is the general reference (any influence count, renormalised weights);
//! [`skin_positions_fixed`] and [`skin_fixed`] are the hot paths for exactly `K`
//! influences, with one kernel per [`KernelFamily`]:
//!
//! ```text
//!  skin_positions_fixed / skin_fixed ──KernelFamily::active()──┬─▶ avx512 (16 vertices a step)
//!   (lengths checked here)                                     ├─▶ avx2   (8 vertices a step)
//!                                                              └─▶ scalar (any CPU)
//! ```
//!
//! The family is the best the CPU has unless `PUPPETRY_SIMD` or
//! [`KernelFamily::force_on_this_thread`] says otherwise (see [`KernelFamily`]).
//!
//! Dual-quaternion skinning ([`SkinningMethod::DualQuaternion`]) is in
//! [`dual_quaternion`]: [`joint_dual_quaternions`] splits the joint matrices once per
//! frame, [`skin_dual_quaternion`] and [`skin_dual_quaternion_fixed`] blend them (scalar
//! on every family).

use glam::{Mat3, Mat4, Vec3, Vec4};

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
pub mod dual_quaternion;
mod family;
mod scalar;
#[cfg(test)]
mod tests;
#[cfg(target_arch = "x86_64")]
mod x86;

pub use dual_quaternion::{
    JointDq, SkinningMethod, joint_dual_quaternions, skin_dual_quaternion,
    skin_dual_quaternion_fixed,
};
pub use family::{ENV_VAR, FamilyUnavailable, KernelFamily, UnknownFamily};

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
/// benchmarks measure. Weights are used as given (assumed to sum to 1). Runs the
/// [`KernelFamily::active`] kernel: AVX-512 (up to 8 influences; more take the AVX2
/// kernel), AVX2 + FMA, or scalar; the vector kernels make the same sums with fused
/// multiply-adds (four influences summed pairwise by AVX-512).
///
/// # Panics
/// When the slices are too short or a joint index is outside `matrices`.
pub fn skin_positions_fixed<const K: usize>(
    matrices: &[Mat4],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    out: &mut [Vec3],
) {
    let n = positions.len();
    assert!(joints.len() >= n && weights.len() >= n && out.len() >= n);
    let (joints, weights, out) = (&joints[..n], &weights[..n], &mut out[..n]);
    #[cfg(target_arch = "x86_64")]
    {
        let family = KernelFamily::active();
        if family >= KernelFamily::Avx2 {
            x86::with_aligned_palette(matrices, |m| {
                // SAFETY: `active` returns only families the CPU supports.
                unsafe {
                    if family == KernelFamily::Avx512 && K <= 8 {
                        avx512::positions::<K>(m, joints, weights, positions, out);
                    } else {
                        avx2::positions::<K>(m, joints, weights, positions, out);
                    }
                }
            });
            return;
        }
    }
    scalar::positions::<K>(matrices, joints, weights, positions, out);
}

/// Skinning with exactly `K` influences per vertex and optional normals and tangents:
/// the blended matrix `M = Σ w_k · matrices[j_k]` (weights used as given) moves
/// positions (`M · p`), tangents (`normalize(M₃ₓ₃ · t.xyz)`, `w` kept) and normals
/// (`normalize(cof(M₃ₓ₃) · n)`: the cofactor matrix is `det · M⁻ᵀ`, so this is the
/// inverse-transpose rule, with the sign of the determinant applied). A normal or
/// tangent that vanishes comes out zero. Outputs are in the space of the matrices.
/// Runs the [`KernelFamily::active`] kernel (the vector ones normalise with a
/// reciprocal square root estimate and a Newton step, to about 1e-6 relative, and give
/// zero for vectors shorter than about 1e-19 too).
///
/// # Panics
/// When a slice is too short, a normal (tangent) input is given without its output or
/// the other way round, or a joint index is outside `matrices`.
#[allow(clippy::too_many_arguments)] // inputs and outputs, as in `skin`
pub fn skin_fixed<const K: usize>(
    matrices: &[Mat4],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    normals: Option<&[Vec3]>,
    tangents: Option<&[Vec4]>,
    out_positions: &mut [Vec3],
    out_normals: Option<&mut [Vec3]>,
    out_tangents: Option<&mut [Vec4]>,
) {
    let n = positions.len();
    assert!(joints.len() >= n && weights.len() >= n && out_positions.len() >= n);
    assert_eq!(
        normals.is_some(),
        out_normals.is_some(),
        "normals need an output"
    );
    assert_eq!(
        tangents.is_some(),
        out_tangents.is_some(),
        "tangents need an output"
    );
    if let (Some(i), Some(o)) = (normals, out_normals.as_deref()) {
        assert!(i.len() >= n && o.len() >= n);
    }
    if let (Some(i), Some(o)) = (tangents, out_tangents.as_deref()) {
        assert!(i.len() >= n && o.len() >= n);
    }
    // Every slice cut to the `n` vertices: the kernels rely on these lengths.
    let mut job = Skin {
        matrices,
        joints: &joints[..n],
        weights: &weights[..n],
        positions,
        normals: normals.map(|x| &x[..n]),
        tangents: tangents.map(|x| &x[..n]),
        out_positions: &mut out_positions[..n],
        out_normals: out_normals.map(|x| &mut x[..n]),
        out_tangents: out_tangents.map(|x| &mut x[..n]),
    };
    #[cfg(target_arch = "x86_64")]
    {
        let family = KernelFamily::active();
        if family >= KernelFamily::Avx2 {
            x86::with_aligned_palette(matrices, |matrices| {
                let mut job = Skin { matrices, ..job };
                // SAFETY: `active` returns only families the CPU supports.
                unsafe {
                    if family == KernelFamily::Avx512 {
                        avx512::frames::<K>(&mut job);
                    } else {
                        avx2::frames::<K>(&mut job);
                    }
                }
            });
            return;
        }
    }
    scalar::frames::<K>(&mut job);
}

/// One frames skinning job: the palette (joint matrices, or [`JointDq`]s for the
/// dual-quaternion kernels), the influences, the inputs and their outputs (normals and
/// tangents each optional, with their output). Lengths are checked by [`skin_fixed`]
/// and [`skin_dual_quaternion_fixed`].
struct Skin<'a, const K: usize, J = Mat4> {
    pub matrices: &'a [J],
    pub joints: &'a [[u16; K]],
    pub weights: &'a [[f32; K]],
    pub positions: &'a [Vec3],
    pub normals: Option<&'a [Vec3]>,
    pub tangents: Option<&'a [Vec4]>,
    pub out_positions: &'a mut [Vec3],
    pub out_normals: Option<&'a mut [Vec3]>,
    pub out_tangents: Option<&'a mut [Vec4]>,
}

impl<const K: usize, J> Skin<'_, K, J> {
    /// The same job for vertices `from..` (reborrowed).
    fn tail(&mut self, from: usize) -> Skin<'_, K, J> {
        Skin {
            matrices: self.matrices,
            joints: &self.joints[from..],
            weights: &self.weights[from..],
            positions: &self.positions[from..],
            normals: self.normals.map(|x| &x[from..]),
            tangents: self.tangents.map(|x| &x[from..]),
            out_positions: &mut self.out_positions[from..],
            out_normals: self.out_normals.as_deref_mut().map(|x| &mut x[from..]),
            out_tangents: self.out_tangents.as_deref_mut().map(|x| &mut x[from..]),
        }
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
