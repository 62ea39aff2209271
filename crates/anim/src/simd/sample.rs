//! Sampling kernels: a held key copied, 3-component keys lerped, rotations slerped, and
//! a bundle's translation, rotation and scale sampled in one pass.

use super::{
    FLAT, ROTATION, SCALE, SlerpCoeffs, Span, TRANSLATION, Targets, lerp_rows, load8, rows,
    slerp_rows, store, store_all, transpose,
};
use crate::animation::LANES;
use crate::quat::{COS_FRAC_PI_4, TERMS, series_poly, slerp};
use glam::Quat;
use puppetry_rig::Transform;
use std::arch::x86_64::*;

/// Copies one key's values (3 or 4 components) to the joints of the group.
#[target_feature(enable = "avx2,fma")]
pub(crate) fn copy<const P: u8>(
    block: &[f32],
    lanes: usize,
    targets: Targets<'_>,
    out: &mut [Transform],
) {
    let (xs, ys, zs) = (
        rows(block, lanes, 0),
        rows(block, lanes, 1),
        rows(block, lanes, 2),
    );
    let zero = [0.0f32; LANES];
    let ws = if P == ROTATION {
        rows(block, lanes, 3)
    } else {
        zero.chunks_exact(LANES)
    };
    let ws = ws.chain(std::iter::repeat(&zero[..]));
    for (first, (((x, y), z), w)) in (0..lanes).step_by(LANES).zip(xs.zip(ys).zip(zs).zip(ws)) {
        // SAFETY: this function runs only where AVX2 + FMA are available.
        let v = unsafe { transpose(load8(x), load8(y), load8(z), load8(w)) };
        store::<P>(targets, first, &v, out);
    }
}

/// `a · (1 − alpha) + b · alpha` for 3-component keys.
#[target_feature(enable = "avx2,fma")]
pub(crate) fn lerp3<const P: u8>(
    a: &[f32],
    b: &[f32],
    lanes: usize,
    alpha: f32,
    targets: Targets<'_>,
    out: &mut [Transform],
) {
    let wa = _mm256_set1_ps(1.0 - alpha);
    let wb = _mm256_set1_ps(alpha);
    let ra = rows(a, lanes, 0)
        .zip(rows(a, lanes, 1))
        .zip(rows(a, lanes, 2));
    let rb = rows(b, lanes, 0)
        .zip(rows(b, lanes, 1))
        .zip(rows(b, lanes, 2));
    for (first, (((ax, ay), az), ((bx, by), bz))) in (0..lanes).step_by(LANES).zip(ra.zip(rb)) {
        // SAFETY: this function runs only where AVX2 + FMA are available.
        let v = unsafe {
            let c =
                |a: &[f32], b: &[f32]| _mm256_fmadd_ps(load8(b), wb, _mm256_mul_ps(load8(a), wa));
            transpose(c(ax, bx), c(ay, by), c(az, bz), _mm256_setzero_ps())
        };
        store::<P>(targets, first, &v, out);
    }
}

/// Shortest-path slerp of unit quaternions (see [`crate::quat`]), 8 joints at a time;
/// chunks with a pair more than 90° apart take the scalar path with arc halving.
#[target_feature(enable = "avx2,fma")]
pub(crate) fn slerp4(
    a: &[f32],
    b: &[f32],
    lanes: usize,
    alpha: f32,
    targets: Targets<'_>,
    out: &mut [Transform],
) {
    let pt = series_poly(alpha);
    let pd = series_poly(1.0 - alpha);
    let one = _mm256_set1_ps(1.0);
    let sign_mask = _mm256_set1_ps(-0.0);
    let cos_limit = _mm256_set1_ps(COS_FRAC_PI_4);
    let va = _mm256_set1_ps(alpha);
    let vd = _mm256_set1_ps(1.0 - alpha);
    let ra = rows(a, lanes, 0)
        .zip(rows(a, lanes, 1))
        .zip(rows(a, lanes, 2))
        .zip(rows(a, lanes, 3));
    let rb = rows(b, lanes, 0)
        .zip(rows(b, lanes, 1))
        .zip(rows(b, lanes, 2))
        .zip(rows(b, lanes, 3));
    for (first, ((((ax, ay), az), aw), (((bx, by), bz), bw))) in
        (0..lanes).step_by(LANES).zip(ra.zip(rb))
    {
        // SAFETY: this function runs only where AVX2 + FMA are available.
        let qa = unsafe { [load8(ax), load8(ay), load8(az), load8(aw)] };
        // SAFETY: as above.
        let qb = unsafe { [load8(bx), load8(by), load8(bz), load8(bw)] };
        let mut x = _mm256_mul_ps(qa[0], qb[0]);
        x = _mm256_fmadd_ps(qa[1], qb[1], x);
        x = _mm256_fmadd_ps(qa[2], qb[2], x);
        x = _mm256_fmadd_ps(qa[3], qb[3], x);
        let sign = _mm256_and_ps(x, sign_mask);
        let ax = _mm256_andnot_ps(sign_mask, x);
        if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(ax, cos_limit)) != 0 {
            wide_chunk(a, b, lanes, first, alpha, targets.joints, out);
            continue;
        }
        let xm1 = _mm256_sub_ps(_mm256_min_ps(ax, one), one);
        let mut c1 = _mm256_set1_ps(pt[TERMS]);
        let mut c0 = _mm256_set1_ps(pd[TERMS]);
        for k in (0..TERMS).rev() {
            c1 = _mm256_fmadd_ps(c1, xm1, _mm256_set1_ps(pt[k]));
            c0 = _mm256_fmadd_ps(c0, xm1, _mm256_set1_ps(pd[k]));
        }
        let c1 = _mm256_xor_ps(_mm256_mul_ps(c1, va), sign);
        let c0 = _mm256_mul_ps(c0, vd);
        let r: [__m256; 4] =
            std::array::from_fn(|c| _mm256_fmadd_ps(qb[c], c1, _mm256_mul_ps(qa[c], c0)));
        // SAFETY: as above.
        let v = unsafe { transpose(r[0], r[1], r[2], r[3]) };
        store::<ROTATION>(targets, first, &v, out);
    }
}

/// The scalar slerp for one chunk of lanes.
fn wide_chunk(
    a: &[f32],
    b: &[f32],
    lanes: usize,
    first: usize,
    alpha: f32,
    joints: &[u32],
    out: &mut [Transform],
) {
    let count = LANES.min(joints.len() - first);
    for (l, &joint) in joints[first..first + count].iter().enumerate() {
        let s = first + l;
        let q0 = Quat::from_xyzw(a[s], a[lanes + s], a[2 * lanes + s], a[3 * lanes + s]);
        let q1 = Quat::from_xyzw(b[s], b[lanes + s], b[2 * lanes + s], b[3 * lanes + s]);
        out[joint as usize].rotation = slerp(q0, q1, alpha);
    }
}

/// Translation, rotation and scale groups over the same joints (a
/// [`crate::animation::Bundle`]), sampled in one pass: each joint's transform is
/// written once, from registers, instead of once per property.
#[target_feature(enable = "avx2,fma")]
pub(crate) fn sample_bundle(
    t: Option<Span<'_>>,
    r: Span<'_>,
    s: Option<Span<'_>>,
    lanes: usize,
    targets: Targets<'_>,
    out: &mut [Transform],
) {
    match (t, s) {
        (Some(t), Some(s)) => bundle_with::<true, true>(t, r, s, lanes, targets, out),
        (Some(t), None) => bundle_with::<true, false>(t, r, t, lanes, targets, out),
        (None, Some(s)) => bundle_with::<false, true>(s, r, s, lanes, targets, out),
        (None, None) => bundle_with::<false, false>(r, r, r, lanes, targets, out),
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn bundle_with<const T: bool, const S: bool>(
    t: Span<'_>,
    r: Span<'_>,
    s: Span<'_>,
    lanes: usize,
    targets: Targets<'_>,
    out: &mut [Transform],
) {
    let coeffs = SlerpCoeffs {
        pt: series_poly(r.alpha),
        pd: series_poly(1.0 - r.alpha),
        alpha: r.alpha,
    };
    r.check(4, lanes);
    if T {
        t.check(3, lanes);
    }
    if S {
        s.check(3, lanes);
    }
    let zero = _mm256_setzero_ps();
    for first in (0..lanes).step_by(LANES) {
        // SAFETY: AVX2 + FMA are enabled for this function.
        let q = unsafe { slerp_rows(r, &coeffs, lanes, first) };
        // SAFETY: as above.
        let q = unsafe { transpose(q[0], q[1], q[2], q[3]) };
        if FLAT && T && S {
            // SAFETY: as above.
            let (vt, vs) = unsafe { (lerp_rows(t, lanes, first), lerp_rows(s, lanes, first)) };
            // SAFETY: as above; FLAT holds.
            unsafe {
                let vt = transpose(vt[0], vt[1], vt[2], zero);
                let vs = transpose(vs[0], vs[1], vs[2], zero);
                store_all(targets, first, &vt, &q, &vs, out);
            }
            continue;
        }
        store::<ROTATION>(targets, first, &q, out);
        if T {
            // SAFETY: as above.
            let v = unsafe { lerp_rows(t, lanes, first) };
            // SAFETY: as above.
            let v = unsafe { transpose(v[0], v[1], v[2], zero) };
            store::<TRANSLATION>(targets, first, &v, out);
        }
        if S {
            // SAFETY: as above.
            let v = unsafe { lerp_rows(s, lanes, first) };
            // SAFETY: as above.
            let v = unsafe { transpose(v[0], v[1], v[2], zero) };
            store::<SCALE>(targets, first, &v, out);
        }
    }
}
