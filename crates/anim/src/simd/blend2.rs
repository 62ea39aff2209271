//! The fused sample + blend of two animations that each cover every joint with one
//! bundle ([`sample_blend2`]), 8 joints a step, or 16 on the AVX-512 family
//! ([`super::avx512`]).

use super::avx512::sample_blend2_x16;
use super::{FLAT, SlerpCoeffs, Span, dot_rows, lerp_rows, slerp_rows, store_trs, transpose};
use crate::animation::LANES;
use crate::quat::series_poly;
use glam::{Quat, Vec3, Vec3A, Vec4};
use puppetry_rig::Transform;
use puppetry_rig::skinning::KernelFamily;
use std::arch::x86_64::*;

/// Where one animation of a [`sample_blend2`] is: the spans of its covering bundle.
#[derive(Clone, Copy)]
pub(crate) struct Spans<'a> {
    /// Translation keys.
    pub t: Span<'a>,
    /// Rotation keys.
    pub r: Span<'a>,
    /// Scale keys.
    pub s: Span<'a>,
}

/// Samples two animations that each cover joints `0..n` with one full bundle and
/// blends them with weights `wa`, `wb` (`wa + wb = total ≥` the threshold), 8 joints at
/// a time in registers: the same sums as [`super::sample_bundle`] twice followed by
/// [`super::blend_layers`], without the two intermediate poses.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_blend2(
    a: Spans<'_>,
    b: Spans<'_>,
    wa: f32,
    wb: f32,
    total: f32,
    lanes: usize,
    rest: &[Transform],
    out: &mut [Transform],
) {
    let n = rest.len();
    let out = &mut out[..n];
    for x in [a, b] {
        x.r.check(4, lanes);
        x.t.check(3, lanes);
        x.s.check(3, lanes);
    }
    let ka = SlerpCoeffs {
        pt: series_poly(a.r.alpha),
        pd: series_poly(1.0 - a.r.alpha),
        alpha: a.r.alpha,
    };
    let kb = SlerpCoeffs {
        pt: series_poly(b.r.alpha),
        pd: series_poly(1.0 - b.r.alpha),
        alpha: b.r.alpha,
    };
    let limit = lanes.min(n.div_ceil(LANES) * LANES);
    let blend = Blend2 {
        a,
        b,
        ka: &ka,
        kb: &kb,
        wa,
        wb,
        total,
        lanes,
    };
    let mut first = 0;
    if KernelFamily::active() == KernelFamily::Avx512 {
        // SAFETY: `active` returns only families the CPU supports (AVX-512 F, BW and DQ);
        // the spans passed their checks above.
        first = unsafe { sample_blend2_x16(&blend, limit, rest, out) };
    }
    for first in (first..limit).step_by(LANES) {
        // SAFETY: as above; `first + 8 <= limit <= lanes`.
        unsafe { blend2_chunk8(&blend, first, rest, out) };
    }
}

/// The shared inputs of [`sample_blend2`]'s chunks.
pub(super) struct Blend2<'a, 'k> {
    pub a: Spans<'a>,
    pub b: Spans<'a>,
    pub ka: &'k SlerpCoeffs,
    pub kb: &'k SlerpCoeffs,
    pub wa: f32,
    pub wb: f32,
    pub total: f32,
    pub lanes: usize,
}

/// Joints `first..first + 8` of [`sample_blend2`] (fewer at the end of `out`).
///
/// # Safety
/// The spans must have passed their checks for `x.lanes`, and `first + 8 <= x.lanes`.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn blend2_chunk8(
    x: &Blend2<'_, '_>,
    first: usize,
    rest: &[Transform],
    out: &mut [Transform],
) {
    let (a, b, ka, kb, wa, wb, total, lanes) = (x.a, x.b, x.ka, x.kb, x.wa, x.wb, x.total, x.lanes);
    let n = rest.len();
    let (vwa, vwb) = (_mm256_set1_ps(wa), _mm256_set1_ps(wb));
    let inv_total = _mm256_set1_ps(1.0 / total);
    let sign_mask = _mm256_set1_ps(-0.0);
    let zero = _mm256_setzero_ps();
    // SAFETY: AVX2 + FMA are enabled for this function.
    let v = unsafe {
        let qa = slerp_rows(a.r, ka, lanes, first);
        let qb = slerp_rows(b.r, kb, lanes, first);
        let ta = lerp_rows(a.t, lanes, first);
        let tb = lerp_rows(b.t, lanes, first);
        let sa = lerp_rows(a.s, lanes, first);
        let sb = lerp_rows(b.s, lanes, first);
        let wbq = _mm256_xor_ps(vwb, _mm256_and_ps(dot_rows(&qa, &qb), sign_mask));
        let mut q = [zero; 4];
        for c in 0..4 {
            q[c] = _mm256_fmadd_ps(qb[c], wbq, _mm256_mul_ps(qa[c], vwa));
        }
        let len2 = dot_rows(&q, &q);
        let inv = _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_sqrt_ps(len2));
        for qc in &mut q {
            *qc = _mm256_mul_ps(*qc, inv);
        }
        let ok = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(len2, _mm256_set1_ps(1e-30)),
            _mm256_cmp_ps::<_CMP_LT_OQ>(len2, _mm256_set1_ps(f32::INFINITY)),
        );
        let mut t = [zero; 3];
        let mut s = [zero; 3];
        for c in 0..3 {
            let tc = _mm256_fmadd_ps(tb[c], vwb, _mm256_mul_ps(ta[c], vwa));
            let sc = _mm256_fmadd_ps(sb[c], vwb, _mm256_mul_ps(sa[c], vwa));
            t[c] = _mm256_mul_ps(tc, inv_total);
            s[c] = _mm256_mul_ps(sc, inv_total);
        }
        (
            transpose(q[0], q[1], q[2], q[3]),
            transpose(t[0], t[1], t[2], zero),
            transpose(s[0], s[1], s[2], zero),
            _mm256_movemask_ps(ok),
        )
    };
    let (q, t, s, ok) = v;
    let count = LANES.min(n - first);
    let range = first..first + count;
    store_blended(&mut out[range.clone()], &rest[range], &q, &t, &s, ok as u32);
}

/// Writes blended joints `out[l]` from lane `l` of `q`, `t`, `s`; a joint whose bit in
/// `ok` is clear (its rotation sum vanished or is not finite) takes `rest`'s rotation.
#[inline(always)]
pub(super) fn store_blended(
    out: &mut [Transform],
    rest: &[Transform],
    q: &[__m128],
    t: &[__m128],
    s: &[__m128],
    ok: u32,
) {
    for (l, (o, r)) in out.iter_mut().zip(rest).enumerate() {
        let rotation = if ok & (1 << l) != 0 {
            Quat::from_vec4(Vec4::from(q[l]))
        } else {
            r.rotation
        };
        if FLAT {
            // SAFETY: FLAT holds.
            unsafe { store_trs(o, t[l], rotation.into(), s[l]) };
            continue;
        }
        *o = Transform {
            translation: Vec3::from(Vec3A::from(t[l])),
            rotation,
            scale: Vec3::from(Vec3A::from(s[l])),
        };
    }
}
