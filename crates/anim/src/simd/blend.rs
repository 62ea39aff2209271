//! Blending poses (steps 1–4 of [`crate::blend`]) per joint in 128-bit registers, and the
//! two-layer cross-fade with 8 rotations normalised together.

use super::{FLAT, load_ts, load8, store_ts};
use crate::animation::LANES;
use glam::{Quat, Vec3, Vec3A, Vec4};
use puppetry_rig::Transform;
use std::arch::x86_64::*;

/// Sum of the four lanes of `a · b`, in every lane.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn dot4(a: __m128, b: __m128) -> __m128 {
    let m = _mm_mul_ps(a, b);
    let s = _mm_add_ps(m, _mm_permute_ps::<0b10_11_00_01>(m));
    _mm_add_ps(s, _mm_permute_ps::<0b01_00_11_10>(s))
}

/// A joint-local transform as three 128-bit vectors (translation, rotation, scale).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn load_transform(t: &Transform) -> (__m128, __m128, __m128) {
    (
        Vec3A::from(t.translation).into(),
        Vec4::from(t.rotation).into(),
        Vec3A::from(t.scale).into(),
    )
}

/// Running weighted sums of one joint.
struct Sums {
    t: __m128,
    q: __m128,
    s: __m128,
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn accumulate(sums: &mut Sums, pose: &Transform, w: f32) {
    let (t, q, s) = load_transform(pose);
    let vw = _mm_set1_ps(w);
    sums.t = _mm_fmadd_ps(t, vw, sums.t);
    sums.s = _mm_fmadd_ps(s, vw, sums.s);
    // Hemisphere alignment: flip the weight's sign when q points away from the sum.
    let sign = _mm_and_ps(dot4(sums.q, q), _mm_set1_ps(-0.0));
    sums.q = _mm_fmadd_ps(q, _mm_xor_ps(vw, sign), sums.q);
}

/// Steps 1–4 of the blend (see [`crate::blend`]) for every joint of `rest`.
#[target_feature(enable = "avx2,fma")]
pub(crate) fn blend_layers(
    rest: &[Transform],
    layers: &[crate::BlendLayer<'_>],
    threshold: f32,
    output: &mut [Transform],
) {
    let uniform = layers.iter().all(|l| l.joint_weights.is_none());
    let total: f32 = layers.iter().map(|l| l.weight).filter(|&w| w > 0.0).sum();
    if uniform && layers.len() == 2 && total >= threshold && layers.iter().all(|l| l.weight > 0.0) {
        blend_two(rest, &layers[0], &layers[1], total, output);
        return;
    }
    let zero = _mm_setzero_ps();
    for (j, (out, rest)) in output.iter_mut().zip(rest).enumerate() {
        let mut sums = Sums {
            t: zero,
            q: zero,
            s: zero,
        };
        let mut total = 0.0f32;
        for layer in layers {
            let w = layer.weight * layer.joint_weights.map_or(1.0, |m| m[j]);
            if w > 0.0 {
                accumulate(&mut sums, &layer.pose[j], w);
                total += w;
            }
        }
        if total < threshold {
            accumulate(&mut sums, rest, threshold - total);
            total = threshold;
        }
        finish(&sums, total, rest, out);
    }
}

/// Step 4 for one joint.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn finish(sums: &Sums, total: f32, rest: &Transform, out: &mut Transform) {
    let inv = _mm_set1_ps(1.0 / total);
    out.translation = Vec3::from(Vec3A::from(_mm_mul_ps(sums.t, inv)));
    out.scale = Vec3::from(Vec3A::from(_mm_mul_ps(sums.s, inv)));
    let len2 = dot4(sums.q, sums.q);
    // q · (1 / |q|), as the portable `normalize_or`.
    let q = _mm_mul_ps(sums.q, _mm_div_ps(_mm_set1_ps(1.0), _mm_sqrt_ps(len2)));
    // A vanishing (or non-finite) sum falls back to the rest rotation.
    let ok = _mm_and_ps(
        _mm_cmp_ps::<_CMP_GT_OQ>(len2, _mm_set1_ps(1e-30)),
        _mm_cmp_ps::<_CMP_LT_OQ>(len2, _mm_set1_ps(f32::INFINITY)),
    );
    let q = _mm_blendv_ps(Vec4::from(rest.rotation).into(), q, ok);
    out.rotation = Quat::from_vec4(Vec4::from(q));
}

/// Two full-weight layers without masks (a cross-fade): every joint has the same
/// total, the rest pose never fills in. Sums per joint, then the rotations of 8 joints
/// normalised together (one 256-bit square root and division instead of 8).
#[target_feature(enable = "avx2,fma")]
fn blend_two(
    rest: &[Transform],
    a: &crate::BlendLayer<'_>,
    b: &crate::BlendLayer<'_>,
    total: f32,
    output: &mut [Transform],
) {
    let n = rest.len();
    let (pa, pb, output) = (&a.pose[..n], &b.pose[..n], &mut output[..n]);
    let wa = _mm_set1_ps(a.weight);
    let wb = _mm_set1_ps(b.weight);
    let inv_total = _mm_set1_ps(1.0 / total);
    let sign_mask = _mm_set1_ps(-0.0);
    for first in (0..n).step_by(LANES) {
        let count = LANES.min(n - first);
        let range = first..first + count;
        let mut q = [_mm_setzero_ps(); LANES];
        let mut len2 = Lanes([1.0; LANES]);
        for (l, ((out, pa), pb)) in output[range.clone()]
            .iter_mut()
            .zip(&pa[range.clone()])
            .zip(&pb[range.clone()])
            .enumerate()
        {
            let (qa, qb) = (
                Vec4::from(pa.rotation).into(),
                Vec4::from(pb.rotation).into(),
            );
            if FLAT {
                // Translation and scale lane by lane, as two overlapping vectors.
                // SAFETY: FLAT holds.
                unsafe {
                    let ((la, ha), (lb, hb)) = (load_ts(pa), load_ts(pb));
                    let lo = _mm_fmadd_ps(lb, wb, _mm_mul_ps(la, wa));
                    let hi = _mm_fmadd_ps(hb, wb, _mm_mul_ps(ha, wa));
                    store_ts(out, _mm_mul_ps(lo, inv_total), _mm_mul_ps(hi, inv_total));
                }
            } else {
                let (ta, _, sa) = load_transform(pa);
                let (tb, _, sb) = load_transform(pb);
                let t = _mm_fmadd_ps(tb, wb, _mm_mul_ps(ta, wa));
                let s = _mm_fmadd_ps(sb, wb, _mm_mul_ps(sa, wa));
                out.translation = Vec3::from(Vec3A::from(_mm_mul_ps(t, inv_total)));
                out.scale = Vec3::from(Vec3A::from(_mm_mul_ps(s, inv_total)));
            }
            let sign = _mm_and_ps(dot4(qa, qb), sign_mask);
            q[l] = _mm_fmadd_ps(qb, _mm_xor_ps(wb, sign), _mm_mul_ps(qa, wa));
            len2.0[l] = _mm_cvtss_f32(dot4(q[l], q[l]));
        }
        // SAFETY: AVX is enabled; `len2` holds 8 floats.
        let l2 = unsafe { load8(&len2.0) };
        let ok = _mm256_movemask_ps(_mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(l2, _mm256_set1_ps(1e-30)),
            _mm256_cmp_ps::<_CMP_LT_OQ>(l2, _mm256_set1_ps(f32::INFINITY)),
        ));
        let mut inv = Lanes([0.0; LANES]);
        // SAFETY: AVX is enabled; `inv` holds 8 floats.
        unsafe {
            let r = _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_sqrt_ps(l2));
            _mm256_storeu_ps(inv.0.as_mut_ptr(), r);
        }
        for (l, (out, rest)) in output[range.clone()]
            .iter_mut()
            .zip(&rest[range.clone()])
            .enumerate()
        {
            // A vanishing (or non-finite) sum falls back to the rest rotation.
            out.rotation = if ok & (1 << l) != 0 {
                let v = _mm_mul_ps(q[l], _mm_set1_ps(inv.0[l]));
                Quat::from_vec4(Vec4::from(v))
            } else {
                rest.rotation
            };
        }
    }
}

/// Eight floats on a 32-byte boundary.
#[repr(C, align(32))]
struct Lanes([f32; LANES]);
