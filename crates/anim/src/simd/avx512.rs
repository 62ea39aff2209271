//! The AVX-512 family of the fused sample + blend: 16 joints a block in 512-bit
//! registers, the same operations lane for lane as the 8-joint chunks.

use super::blend2::{Blend2, blend2_chunk8, store_blended};
use super::{SlerpCoeffs, Span};
use crate::animation::LANES;
use crate::quat::{COS_FRAC_PI_4, TERMS};
use puppetry_rig::Transform;
use std::arch::x86_64::*;

/// Blocks of 16 joints of [`super::sample_blend2`] in 512-bit registers, the same operations
/// lane for lane as [`blend2_chunk8`] (so the same bits); a block with a key pair more
/// than 90° apart in either clip is done as two 8-joint chunks (their scalar slerp).
/// Returns the first joint not done (a multiple of 16; the caller does the rest).
///
/// # Safety
/// The spans must have passed their checks for `x.lanes`, and `limit <= x.lanes`.
#[target_feature(enable = "avx512f,avx512dq,avx2,fma")]
pub(super) unsafe fn sample_blend2_x16(
    x: &Blend2<'_, '_>,
    limit: usize,
    rest: &[Transform],
    out: &mut [Transform],
) -> usize {
    let n = rest.len();
    let lanes = x.lanes;
    let (vwa, vwb) = (_mm512_set1_ps(x.wa), _mm512_set1_ps(x.wb));
    let inv_total = _mm512_set1_ps(1.0 / x.total);
    let sign_mask = _mm512_set1_ps(-0.0);
    let one = _mm512_set1_ps(1.0);
    let zero = _mm512_setzero_ps();
    let blocks = limit / 16 * 16;
    let mut first = 0;
    while first < blocks {
        // SAFETY: `first + 16 <= limit <= lanes`, so every row load is inside the checked
        // blocks; AVX-512F is enabled.
        let done = unsafe {
            match (
                slerp16(x.a.r, x.ka, lanes, first),
                slerp16(x.b.r, x.kb, lanes, first),
            ) {
                (Some(qa), Some(qb)) => {
                    let (ta, tb) = (lerp16(x.a.t, lanes, first), lerp16(x.b.t, lanes, first));
                    let (sa, sb) = (lerp16(x.a.s, lanes, first), lerp16(x.b.s, lanes, first));
                    let wbq = _mm512_xor_ps(vwb, _mm512_and_ps(dot16(&qa, &qb), sign_mask));
                    let mut q = [zero; 4];
                    for c in 0..4 {
                        q[c] = _mm512_fmadd_ps(qb[c], wbq, _mm512_mul_ps(qa[c], vwa));
                    }
                    let len2 = dot16(&q, &q);
                    let inv = _mm512_div_ps(one, _mm512_sqrt_ps(len2));
                    for qc in &mut q {
                        *qc = _mm512_mul_ps(*qc, inv);
                    }
                    let ok = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(len2, _mm512_set1_ps(1e-30))
                        & _mm512_cmp_ps_mask::<_CMP_LT_OQ>(len2, _mm512_set1_ps(f32::INFINITY));
                    let mut t = [zero; 3];
                    let mut sc = [zero; 3];
                    for c in 0..3 {
                        let tc = _mm512_fmadd_ps(tb[c], vwb, _mm512_mul_ps(ta[c], vwa));
                        let s = _mm512_fmadd_ps(sb[c], vwb, _mm512_mul_ps(sa[c], vwa));
                        t[c] = _mm512_mul_ps(tc, inv_total);
                        sc[c] = _mm512_mul_ps(s, inv_total);
                    }
                    let q = transpose16(q[0], q[1], q[2], q[3]);
                    let t = transpose16(t[0], t[1], t[2], zero);
                    let sc = transpose16(sc[0], sc[1], sc[2], zero);
                    let count = 16.min(n - first);
                    let range = first..first + count;
                    store_blended(
                        &mut out[range.clone()],
                        &rest[range],
                        &q,
                        &t,
                        &sc,
                        u32::from(ok),
                    );
                    true
                }
                _ => false,
            }
        };
        if !done {
            // SAFETY: as above, `first + 16 <= lanes`.
            unsafe {
                blend2_chunk8(x, first, rest, out);
                blend2_chunk8(x, first + LANES, rest, out);
            }
        }
        first += 16;
    }
    blocks
}

/// [`super::transpose`] for 16 lanes: four 16-lane component vectors into sixteen 4-component
/// vectors, lane order.
///
/// # Safety
/// The CPU must support AVX-512F.
#[inline(always)]
unsafe fn transpose16(x: __m512, y: __m512, z: __m512, w: __m512) -> [__m128; 16] {
    // SAFETY: AVX-512F per the contract.
    unsafe {
        let t0 = _mm512_unpacklo_ps(x, y);
        let t1 = _mm512_unpackhi_ps(x, y);
        let t2 = _mm512_unpacklo_ps(z, w);
        let t3 = _mm512_unpackhi_ps(z, w);
        // Lane L (128 bits) of v_i is component vector 4L + i.
        let v = [
            _mm512_shuffle_ps::<0b01_00_01_00>(t0, t2),
            _mm512_shuffle_ps::<0b11_10_11_10>(t0, t2),
            _mm512_shuffle_ps::<0b01_00_01_00>(t1, t3),
            _mm512_shuffle_ps::<0b11_10_11_10>(t1, t3),
        ];
        let lane = |v: __m512, l: usize| match l {
            0 => _mm512_castps512_ps128(v),
            1 => _mm512_extractf32x4_ps::<1>(v),
            2 => _mm512_extractf32x4_ps::<2>(v),
            _ => _mm512_extractf32x4_ps::<3>(v),
        };
        [
            lane(v[0], 0),
            lane(v[1], 0),
            lane(v[2], 0),
            lane(v[3], 0),
            lane(v[0], 1),
            lane(v[1], 1),
            lane(v[2], 1),
            lane(v[3], 1),
            lane(v[0], 2),
            lane(v[1], 2),
            lane(v[2], 2),
            lane(v[3], 2),
            lane(v[0], 3),
            lane(v[1], 3),
            lane(v[2], 3),
            lane(v[3], 3),
        ]
    }
}

/// The 16 floats of `block` from offset `o`, unchecked.
///
/// # Safety
/// AVX-512F, and `o + 16 <= block.len()`.
#[inline(always)]
unsafe fn ld16(block: &[f32], o: usize) -> __m512 {
    debug_assert!(o + 16 <= block.len());
    // SAFETY: per the contract.
    unsafe { _mm512_loadu_ps(block.as_ptr().add(o)) }
}

/// [`super::slerp_rows`] for 16 lanes; `None` when a pair is more than 90° apart.
///
/// # Safety
/// AVX-512F and DQ; `span` checked for 4 components and `lanes`, `first + 16 <= lanes`.
#[inline(always)]
unsafe fn slerp16(
    span: Span<'_>,
    k: &SlerpCoeffs,
    lanes: usize,
    first: usize,
) -> Option<[__m512; 4]> {
    // SAFETY: per the contract.
    unsafe {
        let zero = _mm512_setzero_ps();
        let one = _mm512_set1_ps(1.0);
        let sign_mask = _mm512_set1_ps(-0.0);
        let mut qa = [zero; 4];
        let mut qb = [zero; 4];
        for c in 0..4 {
            qa[c] = ld16(span.a, c * lanes + first);
            qb[c] = ld16(span.b, c * lanes + first);
        }
        let mut d = _mm512_mul_ps(qa[0], qb[0]);
        d = _mm512_fmadd_ps(qa[1], qb[1], d);
        d = _mm512_fmadd_ps(qa[2], qb[2], d);
        d = _mm512_fmadd_ps(qa[3], qb[3], d);
        let sign = _mm512_and_ps(d, sign_mask);
        let ad = _mm512_andnot_ps(sign_mask, d);
        if _mm512_cmp_ps_mask::<_CMP_LT_OQ>(ad, _mm512_set1_ps(COS_FRAC_PI_4)) != 0 {
            return None;
        }
        let xm1 = _mm512_sub_ps(_mm512_min_ps(ad, one), one);
        let mut c1 = _mm512_set1_ps(k.pt[TERMS]);
        let mut c0 = _mm512_set1_ps(k.pd[TERMS]);
        for i in (0..TERMS).rev() {
            c1 = _mm512_fmadd_ps(c1, xm1, _mm512_set1_ps(k.pt[i]));
            c0 = _mm512_fmadd_ps(c0, xm1, _mm512_set1_ps(k.pd[i]));
        }
        let c1 = _mm512_xor_ps(_mm512_mul_ps(c1, _mm512_set1_ps(k.alpha)), sign);
        let c0 = _mm512_mul_ps(c0, _mm512_set1_ps(1.0 - k.alpha));
        for c in 0..4 {
            qa[c] = _mm512_fmadd_ps(qb[c], c1, _mm512_mul_ps(qa[c], c0));
        }
        Some(qa)
    }
}

/// [`super::lerp_rows`] for 16 lanes.
///
/// # Safety
/// AVX-512F; `span` checked for 3 components and `lanes`, `first + 16 <= lanes`.
#[inline(always)]
unsafe fn lerp16(span: Span<'_>, lanes: usize, first: usize) -> [__m512; 3] {
    // SAFETY: per the contract.
    unsafe {
        let wa = _mm512_set1_ps(1.0 - span.alpha);
        let wb = _mm512_set1_ps(span.alpha);
        let mut r = [_mm512_setzero_ps(); 3];
        for (c, r) in r.iter_mut().enumerate() {
            let o = c * lanes + first;
            *r = _mm512_fmadd_ps(ld16(span.b, o), wb, _mm512_mul_ps(ld16(span.a, o), wa));
        }
        r
    }
}

/// [`super::dot_rows`] for 16 lanes (the same sum order).
///
/// # Safety
/// AVX-512F.
#[inline(always)]
unsafe fn dot16(p: &[__m512; 4], q: &[__m512; 4]) -> __m512 {
    // SAFETY: per the contract.
    unsafe {
        let m01 = _mm512_add_ps(_mm512_mul_ps(p[0], q[0]), _mm512_mul_ps(p[1], q[1]));
        let m23 = _mm512_add_ps(_mm512_mul_ps(p[2], q[2]), _mm512_mul_ps(p[3], q[3]));
        _mm512_add_ps(m01, m23)
    }
}
