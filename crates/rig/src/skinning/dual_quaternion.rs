//! Dual-quaternion skinning (Kavan, Collins, Žára, O'Sullivan 2008, "Geometric skinning
//! with approximate dual quaternion blending"): the joints' rigid motions are blended as
//! unit dual quaternions, which keeps the volume that linear blending loses where joints
//! twist (the "candy wrapper").
//!
//! ```text
//!  joint matrix M_j ──joint_dual_quaternions──▶ JointDq { real r_j, dual d_j, scale K_j }
//!      (M_j's 3×3 part = R(r_j) · K_j, translation t_j: d_j = ½ (t_j, 0) r_j)
//!                                 │
//!  per vertex, influences (j_k, w_k), pivot = the first influence with w ≠ 0:
//!   1. s_k = sign(r_{j_k} · r_pivot)            (antipodality: one hemisphere)
//!   2. b = Σ w_k s_k (r_{j_k}, d_{j_k}),  K = Σ w_k K_{j_k} / Σ w_k
//!   3. (r, d) = b / |b.real|                    (unit dual quaternion)
//!   4. p' = r · (K p) · r̄ + t,  t = 2 (d r̄).xyz
//!      n' = normalize(r · (cof(K) n · sign det K) · r̄),  t' = normalize(r · (K t.xyz) · r̄)
//! ```
//!
//! **Joints with scale or shear** (the usual split, as in the paper's section 4.3): each
//! joint matrix is split into a rotation and translation, blended as dual quaternions, and
//! the rest of its 3×3 part, `K_j = R_jᵀ · M_j₃ₓ₃` (scale and shear; for a mirroring matrix
//! also the reflection), blended *linearly* and applied first, in the bind pose's space.
//! `R_j` is the rotation of the polar decomposition of `M_j₃ₓ₃` (the rotation nearest to
//! it), so for a rigid joint `K_j` is the identity and for a scaled one it is the joint's
//! scale expressed in bind space. A vertex with one influence is therefore moved by
//! exactly `M_j` (to rounding), as with linear blending. A joint whose 3×3 part is
//! singular (zero scale) gets `R_j = I` and `K_j = M_j₃ₓ₃`.
//!
//! The kernels run the [`KernelFamily::active`] family: on `avx2` and `avx512` the
//! AVX2 + FMA kernel (`skinning/avx2/dual_quaternion.rs`, eight vertices a block, the
//! same arithmetic lane-wise) takes the whole blocks of 8 vertices and the scalar code
//! here the rest; the scalar family runs the scalar code for every vertex. Only
//! [`skin_dual_quaternion`] with 4 or 8 slots per vertex and
//! [`skin_dual_quaternion_fixed`] use the vector kernel, and only for a palette that is
//! not empty and all finite (anything else is the scalar code's).

use super::{Influences, KernelFamily, Skin};
use glam::{Mat3, Mat4, Quat, Vec3, Vec4};

/// Which blend the skinning kernels make of a vertex's joint transforms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SkinningMethod {
    /// Linear blend skinning: the weighted sum of the joint matrices.
    #[default]
    Linear,
    /// Dual-quaternion skinning (see the [module docs](self)).
    DualQuaternion,
}

impl SkinningMethod {
    /// Every method, in the order the command line lists them.
    pub const ALL: [SkinningMethod; 2] = [Self::Linear, Self::DualQuaternion];

    /// The name the command line and suites use: `linear`, `dual-quaternion`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::DualQuaternion => "dual-quaternion",
        }
    }
}

impl std::fmt::Display for SkinningMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One joint's skinning transform split for dual-quaternion blending: `M = T(t) · R(real)
/// · K` with `dual = ½ (t, 0) · real`. `repr(C)`: the vector kernels read `real` and
/// `dual` as one 256-bit row and `scale` as 9 floats from offset 32.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct JointDq {
    /// The rotation, a unit quaternion (the polar decomposition's rotation of `M₃ₓ₃`).
    pub real: Quat,
    /// The dual part, `½ (t, 0) · real` for the translation `t` (metres, model space).
    pub dual: Quat,
    /// Scale and shear, `realᵀ · M₃ₓ₃`, applied before the rigid part (bind space).
    pub scale: Mat3,
}

impl JointDq {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        real: Quat::IDENTITY,
        dual: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
        scale: Mat3::IDENTITY,
    };

    /// Splits one joint matrix (affine: its last row is taken to be `0 0 0 1`).
    #[must_use]
    pub fn from_matrix(m: &Mat4) -> Self {
        let a = Mat3::from_mat4(*m);
        let t = m.w_axis.truncate();
        let real = polar_rotation(a).unwrap_or(Quat::IDENTITY);
        let scale = Mat3::from_quat(real).transpose() * a;
        Self {
            real,
            dual: quat_mul(Quat::from_xyzw(t.x, t.y, t.z, 0.0), real) * 0.5,
            scale,
        }
    }

    /// The translation, `2 (dual · real̄).xyz`.
    #[must_use]
    pub fn translation(&self) -> Vec3 {
        translation(self.real, self.dual)
    }

    /// Whether every number is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.real.is_finite() && self.dual.is_finite() && self.scale.is_finite()
    }
}

/// Splits every joint matrix: `out[j] = JointDq::from_matrix(&matrices[j])`.
///
/// # Panics
/// When `out` is shorter than `matrices`.
pub fn joint_dual_quaternions(matrices: &[Mat4], out: &mut [JointDq]) {
    assert!(out.len() >= matrices.len(), "one output per joint matrix");
    for (o, m) in out.iter_mut().zip(matrices) {
        *o = JointDq::from_matrix(m);
    }
}

/// The Hamilton product (glam's would assert unit length in some builds; the dual parts
/// are not unit).
#[inline]
fn quat_mul(a: Quat, b: Quat) -> Quat {
    let (av, bv) = (Vec3::new(a.x, a.y, a.z), Vec3::new(b.x, b.y, b.z));
    let v = bv * a.w + av * b.w + av.cross(bv);
    Quat::from_xyzw(v.x, v.y, v.z, a.w * b.w - av.dot(bv))
}

/// `2 (d · r̄).xyz` of a unit dual quaternion `(r, d)`.
#[inline]
fn translation(r: Quat, d: Quat) -> Vec3 {
    let (rv, dv) = (Vec3::new(r.x, r.y, r.z), Vec3::new(d.x, d.y, d.z));
    (dv * r.w - rv * d.w + rv.cross(dv)) * 2.0
}

/// `q v q̄` for a unit quaternion.
#[inline]
fn rotate(q: Quat, v: Vec3) -> Vec3 {
    let u = Vec3::new(q.x, q.y, q.z);
    let t = u.cross(v) * 2.0;
    v + t * q.w + u.cross(t)
}

/// The rotation of the polar decomposition `A = R · P` (P symmetric positive
/// semi-definite), by scaled Newton iteration `X ← ½ (γ X + X⁻ᵀ / γ)`; for `det A < 0`, of
/// `A · diag(-1, 1, 1)`, so that `R` is a rotation. `None` when `A` is singular or not
/// finite.
fn polar_rotation(a: Mat3) -> Option<Quat> {
    let det = a.determinant();
    let size = a.x_axis.length() * a.y_axis.length() * a.z_axis.length();
    if !(det.is_finite() && size.is_finite() && det.abs() > 1e-9 * size) {
        return None;
    }
    let mut x = if det < 0.0 {
        Mat3::from_cols(-a.x_axis, a.y_axis, a.z_axis)
    } else {
        a
    };
    for _ in 0..32 {
        let d = x.determinant();
        if !(d.is_finite() && d > 0.0) {
            return None;
        }
        let gamma = d.abs().powf(-1.0 / 3.0);
        let next = (x * gamma + x.inverse().transpose() * (1.0 / gamma)) * 0.5;
        let change = (next - x).abs();
        x = next;
        if change
            .x_axis
            .max_element()
            .max(change.y_axis.max_element())
            .max(change.z_axis.max_element())
            < 1e-7
        {
            break;
        }
    }
    // `x` is orthonormal to about 1e-7; from_mat3 reads its rotation, normalize removes
    // what is left.
    let q = Quat::from_mat3(&x);
    let len = q.length();
    (len.is_finite() && len > 0.5).then(|| q / len)
}

/// One vertex's blend: the unit dual quaternion and the blended scale, or `None` when all
/// weights are zero, they do not sum to a positive number, or a joint is outside `dqs`.
#[inline]
pub(super) fn blend(
    dqs: &[JointDq],
    joints: &[u16],
    weights: &[f32],
) -> Option<(Quat, Quat, Mat3)> {
    let mut pivot = None;
    let (mut real, mut dual) = (Vec4::ZERO, Vec4::ZERO);
    let mut scale = Mat3::ZERO;
    let mut sum = 0.0;
    for (&j, &w) in joints.iter().zip(weights) {
        if w == 0.0 {
            continue;
        }
        let dq = dqs.get(usize::from(j))?;
        let r = Vec4::from(dq.real);
        let p = *pivot.get_or_insert(r);
        let signed = if r.dot(p) < 0.0 { -w } else { w };
        real += r * signed;
        dual += Vec4::from(dq.dual) * signed;
        scale += dq.scale * w;
        sum += w;
    }
    if !(sum > 0.0 && sum.is_finite()) {
        return None;
    }
    let len = real.length();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    if (sum - 1.0).abs() > 1e-6 {
        scale *= 1.0 / sum;
    }
    let inv = 1.0 / len;
    Some((
        Quat::from_vec4(real * inv),
        Quat::from_vec4(dual * inv),
        scale,
    ))
}

/// `cof(K) · sign(det K)`: the inverse-transpose of `K` up to a positive factor.
#[inline]
fn normal_matrix(k: Mat3) -> Mat3 {
    let (c0, c1, c2) = (k.x_axis, k.y_axis, k.z_axis);
    let cof = Mat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1));
    if c0.dot(c1.cross(c2)) < 0.0 {
        -cof
    } else {
        cof
    }
}

/// `r · (K p) · r̄ + t` for the blended `(r, d)` and scale `K`.
#[inline]
fn move_point(r: Quat, d: Quat, k: Mat3, p: Vec3) -> Vec3 {
    rotate(r, k * p) + translation(r, d)
}

/// `normalize(r · (cof(K) n · sign det K) · r̄)`, zero when it vanishes.
#[inline]
fn move_normal(r: Quat, k: Mat3, n: Vec3) -> Vec3 {
    rotate(r, normal_matrix(k) * n).normalize_or_zero()
}

/// `normalize(r · (K t.xyz) · r̄)` with `t.w` kept, zero when it vanishes.
#[inline]
fn move_tangent(r: Quat, k: Mat3, t: Vec4) -> Vec4 {
    rotate(r, k * t.truncate()).normalize_or_zero().extend(t.w)
}

/// Skins positions (and optionally normals and tangents) with dual-quaternion blending
/// (see the [module docs](self)), any number of influences per vertex. The conventions
/// are those of [`super::skin`]: weights that do not sum to 1 are renormalised; a vertex
/// whose weights are all zero, or that names a joint outside `dqs`, keeps its input; a
/// normal or tangent that vanishes comes out zero; outputs are in the space of the joint
/// matrices (model space for glTF).
///
/// # Panics
/// When output slices are shorter than the inputs or `influences` covers fewer vertices.
#[allow(clippy::too_many_arguments)] // the signature of `skin`
pub fn skin_dual_quaternion(
    dqs: &[JointDq],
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
    if k == 4 || k == 8 {
        // The fixed-width kernels (and with them the kernel family) for glTF's layouts;
        // a normal or tangent input without its output is not used, as below.
        let (normals, out_normals) = match (normals, out_normals) {
            (Some(i), Some(o)) => (Some(i), Some(o)),
            _ => (None, None),
        };
        let (tangents, out_tangents) = match (tangents, out_tangents) {
            (Some(i), Some(o)) => (Some(i), Some(o)),
            _ => (None, None),
        };
        let (joints, weights) = (&influences.joints[..], &influences.weights[..]);
        if k == 4 {
            skin_dual_quaternion_fixed::<4>(
                dqs,
                joints.as_chunks().0,
                weights.as_chunks().0,
                positions,
                normals,
                tangents,
                out_positions,
                out_normals,
                out_tangents,
            );
        } else {
            skin_dual_quaternion_fixed::<8>(
                dqs,
                joints.as_chunks().0,
                weights.as_chunks().0,
                positions,
                normals,
                tangents,
                out_positions,
                out_normals,
                out_tangents,
            );
        }
        return;
    }
    for v in 0..positions.len() {
        let range = v * k..(v + 1) * k;
        let blended = blend(
            dqs,
            &influences.joints[range.clone()],
            &influences.weights[range],
        );
        let inputs = (positions, normals, tangents);
        let outputs = (
            &mut *out_positions,
            out_normals.as_deref_mut(),
            out_tangents.as_deref_mut(),
        );
        write_vertex(v, blended, inputs, outputs);
    }
}

/// Inputs of one skinning call: positions, normals, tangents.
pub(super) type Inputs<'a> = (&'a [Vec3], Option<&'a [Vec3]>, Option<&'a [Vec4]>);
/// Outputs of one skinning call, as the kernels hold them.
pub(super) type Outputs<'a> = (
    &'a mut [Vec3],
    Option<&'a mut [Vec3]>,
    Option<&'a mut [Vec4]>,
);

/// Writes vertex `v` moved by its blended transform, or its input unchanged when there is
/// none (all weights zero, or a joint outside the skin): the one per-vertex step of both
/// dual-quaternion kernels.
pub(super) fn write_vertex(
    v: usize,
    blended: Option<(Quat, Quat, Mat3)>,
    (positions, normals, tangents): Inputs<'_>,
    (out_positions, out_normals, out_tangents): Outputs<'_>,
) {
    let Some((r, d, s)) = blended else {
        out_positions[v] = positions[v];
        if let (Some(n), Some(o)) = (normals, out_normals) {
            o[v] = n[v];
        }
        if let (Some(t), Some(o)) = (tangents, out_tangents) {
            o[v] = t[v];
        }
        return;
    };
    out_positions[v] = move_point(r, d, s, positions[v]);
    if let (Some(n), Some(o)) = (normals, out_normals) {
        o[v] = move_normal(r, s, n[v]);
    }
    if let (Some(t), Some(o)) = (tangents, out_tangents) {
        o[v] = move_tangent(r, s, t[v]);
    }
}

/// [`skin_dual_quaternion`] with exactly `K` influences per vertex (the layout of
/// [`super::skin_fixed`]), for the benchmarks and callers with fixed-width data. The
/// same arithmetic; on the `avx2` and `avx512` families whole blocks of 8 vertices run
/// the AVX2 + FMA kernel (see the [module docs](self)), which agrees with the scalar
/// code to rounding (about 1e-6 relative).
///
/// # Panics
/// When a slice is too short, or a normal (tangent) input is given without its output or
/// the other way round.
#[allow(clippy::too_many_arguments)] // inputs and outputs, as in `skin_fixed`
pub fn skin_dual_quaternion_fixed<const K: usize>(
    dqs: &[JointDq],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    normals: Option<&[Vec3]>,
    tangents: Option<&[Vec4]>,
    out_positions: &mut [Vec3],
    mut out_normals: Option<&mut [Vec3]>,
    mut out_tangents: Option<&mut [Vec4]>,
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
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if n >= 8
        && KernelFamily::active() >= KernelFamily::Avx2
        && !dqs.is_empty()
        && dqs.iter().all(JointDq::is_finite)
    {
        let blocks = n / 8 * 8;
        let mut job = Skin {
            matrices: dqs,
            joints: &joints[..blocks],
            weights: &weights[..blocks],
            positions: &positions[..blocks],
            normals: normals.map(|x| &x[..blocks]),
            tangents: tangents.map(|x| &x[..blocks]),
            out_positions: &mut out_positions[..blocks],
            out_normals: out_normals.as_deref_mut().map(|x| &mut x[..blocks]),
            out_tangents: out_tangents.as_deref_mut().map(|x| &mut x[..blocks]),
        };
        // SAFETY: `active` returns only families the CPU supports (AVX2 and FMA for
        // both); the job holds `blocks` vertices, a multiple of 8; the palette is not
        // empty and finite.
        unsafe { super::avx2::dual_quaternion::blocks::<K>(&mut job) };
        done = blocks;
    }
    for v in done..n {
        let inputs = (positions, normals, tangents);
        let outputs = (
            &mut *out_positions,
            out_normals.as_deref_mut(),
            out_tangents.as_deref_mut(),
        );
        write_vertex(v, blend(dqs, &joints[v], &weights[v]), inputs, outputs);
    }
}
