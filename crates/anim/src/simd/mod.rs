//! AVX2 + FMA kernels for the hot sampling cases (LINEAR and held keys), eight joints
//! per step, and sixteen for the fused sample + blend where the [`puppetry_rig::skinning::KernelFamily`] is
//! AVX-512. Key blocks are structure-of-arrays (`component × lanes`, see
//! [`crate::animation::KeyGroup`]); results are transposed back to one value per joint
//! and stored into the joint-local pose. Only called after runtime feature detection.
//!
//! ```text
//!  mod.rs     loads, transposes, stores into poses; key spans, lerp and slerp rows
//!  sample.rs  sampling: held keys, lerp, slerp, bundles (T, R, S in one pass)
//!  blend2.rs  fused sample + blend of two animations, 8 joints a step
//!  avx512.rs  the same, 16 joints a step
//!  blend.rs   blending poses (BlendingJob)
//! ```

mod avx512;
mod blend;
mod blend2;
mod sample;

pub(crate) use blend::blend_layers;
pub(crate) use blend2::{Spans, sample_blend2};
pub(crate) use sample::{copy, lerp3, sample_bundle, slerp4};

use crate::animation::LANES;
use crate::quat::{COS_FRAC_PI_4, TERMS, slerp};
use glam::{Quat, Vec3, Vec3A, Vec4};
use puppetry_rig::Transform;
use std::arch::x86_64::*;

/// Loads one 8-float chunk.
///
/// # Safety
/// The CPU must support AVX (callers are AVX2 + FMA functions).
#[inline(always)]
pub(super) unsafe fn load8(chunk: &[f32]) -> __m256 {
    assert!(chunk.len() >= LANES);
    // SAFETY: the chunk holds at least 8 floats; AVX is available per the contract.
    unsafe { _mm256_loadu_ps(chunk.as_ptr()) }
}

/// Loads the 8 floats of `block` from offset `o`, unchecked.
///
/// # Safety
/// The CPU must support AVX, and `o + 8 <= block.len()` (the callers check their spans
/// once with [`Span::check`] instead of at every load).
#[inline(always)]
pub(super) unsafe fn load8_at(block: &[f32], o: usize) -> __m256 {
    debug_assert!(o + LANES <= block.len());
    // SAFETY: per the contract.
    unsafe { _mm256_loadu_ps(block.as_ptr().add(o)) }
}

/// Row `c` of a structure-of-arrays block, split into 8-lane chunks.
#[inline(always)]
pub(super) fn rows(block: &[f32], lanes: usize, c: usize) -> std::slice::ChunksExact<'_, f32> {
    block[c * lanes..(c + 1) * lanes].chunks_exact(LANES)
}

/// Transposes four 8-lane component vectors into eight 4-component vectors, lane order.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
pub(super) unsafe fn transpose(x: __m256, y: __m256, z: __m256, w: __m256) -> [__m128; 8] {
    // SAFETY: AVX is available per the contract.
    unsafe {
        let t0 = _mm256_unpacklo_ps(x, y); // x0 y0 x1 y1 | x4 y4 x5 y5
        let t1 = _mm256_unpackhi_ps(x, y); // x2 y2 x3 y3 | x6 y6 x7 y7
        let t2 = _mm256_unpacklo_ps(z, w);
        let t3 = _mm256_unpackhi_ps(z, w);
        let v04 = _mm256_shuffle_ps::<0b01_00_01_00>(t0, t2);
        let v15 = _mm256_shuffle_ps::<0b11_10_11_10>(t0, t2);
        let v26 = _mm256_shuffle_ps::<0b01_00_01_00>(t1, t3);
        let v37 = _mm256_shuffle_ps::<0b11_10_11_10>(t1, t3);
        [
            _mm256_castps256_ps128(v04),
            _mm256_castps256_ps128(v15),
            _mm256_castps256_ps128(v26),
            _mm256_castps256_ps128(v37),
            _mm256_extractf128_ps::<1>(v04),
            _mm256_extractf128_ps::<1>(v15),
            _mm256_extractf128_ps::<1>(v26),
            _mm256_extractf128_ps::<1>(v37),
        ]
    }
}

/// Which part of the transform a kernel writes.
pub(crate) const TRANSLATION: u8 = 0;
/// Rotation.
pub(crate) const ROTATION: u8 = 1;
/// Scale.
pub(crate) const SCALE: u8 = 2;

#[inline(always)]
pub(super) fn put<const P: u8>(o: &mut Transform, v: __m128) {
    match P {
        TRANSLATION => o.translation = Vec3::from(Vec3A::from(v)),
        SCALE => o.scale = Vec3::from(Vec3A::from(v)),
        _ => o.rotation = Quat::from_vec4(Vec4::from(v)),
    }
}

/// Where rustc puts a [`Transform`]'s fields today: rotation in bytes 0..16,
/// translation 16..28, scale 28..40, padding 40..48. When this holds (checked at compile
/// time) a joint's translation and scale are read as two overlapping 16-byte loads at 16
/// and 24 (initialised bytes only) and written as 16-byte stores (the scale's reaching
/// into the padding), with no shuffles; otherwise the field-by-field code runs.
pub(super) const FLAT: bool = std::mem::offset_of!(Transform, rotation) == 0
    && std::mem::offset_of!(Transform, translation) == 16
    && std::mem::offset_of!(Transform, scale) == 28
    && std::mem::size_of::<Transform>() == 48;

/// `(tx, ty, tz, sx)` and `(tz, sx, sy, sz)` of a transform laid out [`FLAT`].
///
/// # Safety
/// `FLAT` must hold.
#[inline(always)]
pub(super) unsafe fn load_ts(t: &Transform) -> (__m128, __m128) {
    let p = std::ptr::from_ref(t).cast::<u8>();
    // SAFETY: with the FLAT layout bytes 16..40 are the translation and scale fields,
    // all initialised; 128-bit loads need SSE, part of x86_64.
    unsafe {
        (
            _mm_loadu_ps(p.add(16).cast::<f32>()),
            _mm_loadu_ps(p.add(24).cast::<f32>()),
        )
    }
}

/// Writes `lo = (tx, ty, tz, sx)`, `hi = (tz, sx, sy, sz)` (as from [`load_ts`]; the
/// lanes they share must agree) to a transform laid out [`FLAT`].
///
/// # Safety
/// `FLAT` must hold.
#[inline(always)]
pub(super) unsafe fn store_ts(o: &mut Transform, lo: __m128, hi: __m128) {
    let p = std::ptr::from_mut(o).cast::<u8>();
    // SAFETY: bytes 16..40 are the translation and scale fields (FLAT layout); any
    // float bits are valid values for them.
    unsafe {
        _mm_storeu_ps(p.add(16).cast::<f32>(), lo);
        _mm_storeu_ps(p.add(24).cast::<f32>(), hi);
    }
}

/// Writes a whole transform laid out [`FLAT`]: `q`, then `t = (tx, ty, tz, ·)` at 16
/// and `s = (sx, sy, sz, ·)` at 28 (its 4th lane lands in the padding).
///
/// # Safety
/// `FLAT` must hold.
#[inline(always)]
pub(super) unsafe fn store_trs(o: &mut Transform, t: __m128, q: __m128, s: __m128) {
    let p = std::ptr::from_mut(o).cast::<u8>();
    // SAFETY: bytes 0..40 are the fields and 40..44 padding (FLAT layout), all inside
    // `*o`; the translation's 4th lane is overwritten by the scale's store right after.
    unsafe {
        _mm_storeu_ps(p.cast::<f32>(), q);
        _mm_storeu_ps(p.add(16).cast::<f32>(), t);
        _mm_storeu_ps(p.add(28).cast::<f32>(), s);
    }
}

/// Writes 8 whole transforms (see [`store_trs`]) to the targets of a chunk.
///
/// # Safety
/// `FLAT` must hold.
#[inline(always)]
pub(super) unsafe fn store_all(
    targets: Targets<'_>,
    first: usize,
    t: &[__m128; 8],
    q: &[__m128; 8],
    s: &[__m128; 8],
    out: &mut [Transform],
) {
    let joints = targets.joints;
    let count = LANES.min(joints.len() - first);
    if targets.dense && count == LANES {
        let base = joints[0] as usize + first;
        for (l, o) in out[base..base + LANES].iter_mut().enumerate() {
            // SAFETY: FLAT per the contract.
            unsafe { store_trs(o, t[l], q[l], s[l]) };
        }
    } else {
        for (l, &joint) in joints[first..first + count].iter().enumerate() {
            // SAFETY: FLAT per the contract.
            unsafe { store_trs(&mut out[joint as usize], t[l], q[l], s[l]) };
        }
    }
}

/// Where a group's results go: slot `s` to joint `joints[s]`, or (dense groups, joints
/// consecutive) to `first_joint + s` without the per-slot index.
#[derive(Clone, Copy)]
pub(crate) struct Targets<'a> {
    /// Joint of each slot.
    pub joints: &'a [u32],
    /// `joints[s] == joints[0] + s` for all slots.
    pub dense: bool,
}

#[inline(always)]
pub(super) fn store<const P: u8>(
    targets: Targets<'_>,
    first: usize,
    v: &[__m128; 8],
    out: &mut [Transform],
) {
    let joints = targets.joints;
    let count = LANES.min(joints.len() - first);
    if targets.dense && count == LANES {
        let base = joints[0] as usize + first;
        for (o, &v) in out[base..base + LANES].iter_mut().zip(v) {
            put::<P>(o, v);
        }
    } else {
        for (&joint, &v) in joints[first..first + count].iter().zip(v) {
            put::<P>(&mut out[joint as usize], v);
        }
    }
}

/// Two key blocks and the factor between them, `a · (1 − alpha) + b · alpha` (slerp
/// for rotations); `b = a` with `alpha = 0` holds a key exactly.
#[derive(Clone, Copy)]
pub(crate) struct Span<'a> {
    /// Block of key k0.
    pub a: &'a [f32],
    /// Block of key k1.
    pub b: &'a [f32],
    /// Position between them, in [0, 1].
    pub alpha: f32,
}

impl Span<'_> {
    /// Panics unless both blocks hold `components` rows of `lanes` floats, `lanes` a
    /// multiple of 8: what lets [`lerp_rows`] and [`slerp_rows`] load unchecked.
    pub(super) fn check(&self, components: usize, lanes: usize) {
        assert!(
            lanes.is_multiple_of(LANES)
                && self.a.len() >= components * lanes
                && self.b.len() >= components * lanes,
            "key blocks shorter than {components} rows of {lanes} lanes"
        );
    }
}

/// Lerp of 3-component rows at chunk offset `first`.
///
/// # Safety
/// The CPU must support AVX2 + FMA (callers are AVX2 + FMA functions); `span` must
/// pass [`Span::check`] for 3 components and `lanes`, and `first + 8 <= lanes`.
#[inline(always)]
pub(super) unsafe fn lerp_rows(span: Span<'_>, lanes: usize, first: usize) -> [__m256; 3] {
    // SAFETY: AVX2 + FMA and the block lengths per the contract.
    unsafe {
        let wa = _mm256_set1_ps(1.0 - span.alpha);
        let wb = _mm256_set1_ps(span.alpha);
        // No closures here: they would not inherit the caller's target features.
        let mut r = [_mm256_setzero_ps(); 3];
        for (c, r) in r.iter_mut().enumerate() {
            let o = c * lanes + first;
            let (a, b) = (load8_at(span.a, o), load8_at(span.b, o));
            *r = _mm256_fmadd_ps(b, wb, _mm256_mul_ps(a, wa));
        }
        r
    }
}

/// The slerp coefficients shared by a chunk: polynomial of `f(alpha, ·)` and
/// `f(1 − alpha, ·)` (see [`crate::quat`]).
pub(super) struct SlerpCoeffs {
    pub pt: [f32; TERMS + 1],
    pub pd: [f32; TERMS + 1],
    pub alpha: f32,
}

/// Slerp of 8 quaternion pairs at chunk offset `first`; a chunk with a pair more than
/// 90° apart is done lane by lane with the scalar slerp (arc halving).
///
/// # Safety
/// The CPU must support AVX2 + FMA (callers are AVX2 + FMA functions); `span` must
/// pass [`Span::check`] for 4 components and `lanes`, and `first + 8 <= lanes`.
#[inline(always)]
pub(super) unsafe fn slerp_rows(
    span: Span<'_>,
    k: &SlerpCoeffs,
    lanes: usize,
    first: usize,
) -> [__m256; 4] {
    let (a, b) = (span.a, span.b);
    // SAFETY: AVX2 + FMA and the block lengths per the contract.
    unsafe {
        // No closures here: they would not inherit the caller's target features.
        let mut qa = [_mm256_setzero_ps(); 4];
        let mut qb = [_mm256_setzero_ps(); 4];
        for c in 0..4 {
            qa[c] = load8_at(a, c * lanes + first);
            qb[c] = load8_at(b, c * lanes + first);
        }
        let mut x = _mm256_mul_ps(qa[0], qb[0]);
        x = _mm256_fmadd_ps(qa[1], qb[1], x);
        x = _mm256_fmadd_ps(qa[2], qb[2], x);
        x = _mm256_fmadd_ps(qa[3], qb[3], x);
        let sign_mask = _mm256_set1_ps(-0.0);
        let sign = _mm256_and_ps(x, sign_mask);
        let ax = _mm256_andnot_ps(sign_mask, x);
        let wide = _mm256_cmp_ps::<_CMP_LT_OQ>(ax, _mm256_set1_ps(COS_FRAC_PI_4));
        if _mm256_movemask_ps(wide) != 0 {
            return wide_rows(span, lanes, first);
        }
        let one = _mm256_set1_ps(1.0);
        let xm1 = _mm256_sub_ps(_mm256_min_ps(ax, one), one);
        let mut c1 = _mm256_set1_ps(k.pt[TERMS]);
        let mut c0 = _mm256_set1_ps(k.pd[TERMS]);
        for i in (0..TERMS).rev() {
            c1 = _mm256_fmadd_ps(c1, xm1, _mm256_set1_ps(k.pt[i]));
            c0 = _mm256_fmadd_ps(c0, xm1, _mm256_set1_ps(k.pd[i]));
        }
        let c1 = _mm256_xor_ps(_mm256_mul_ps(c1, _mm256_set1_ps(k.alpha)), sign);
        let c0 = _mm256_mul_ps(c0, _mm256_set1_ps(1.0 - k.alpha));
        for c in 0..4 {
            qa[c] = _mm256_fmadd_ps(qb[c], c1, _mm256_mul_ps(qa[c], c0));
        }
        qa
    }
}

/// The scalar slerp (with arc halving) for one chunk, as 4 component rows.
#[inline(never)]
#[target_feature(enable = "avx2,fma")]
pub(super) fn wide_rows(span: Span<'_>, lanes: usize, first: usize) -> [__m256; 4] {
    let (a, b) = (span.a, span.b);
    let mut r = [[0.0f32; LANES]; 4];
    for (l, s) in (first..first + LANES).enumerate() {
        let q0 = Quat::from_xyzw(a[s], a[lanes + s], a[2 * lanes + s], a[3 * lanes + s]);
        let q1 = Quat::from_xyzw(b[s], b[lanes + s], b[2 * lanes + s], b[3 * lanes + s]);
        let q = slerp(q0, q1, span.alpha);
        (r[0][l], r[1][l], r[2][l], r[3][l]) = (q.x, q.y, q.z, q.w);
    }
    // SAFETY: AVX is enabled; each row holds 8 floats.
    std::array::from_fn(|c| unsafe { load8(&r[c]) })
}

/// `(m0 + m1) + (m2 + m3)` for `m = a ⊙ b` over four component rows — the sum order
/// of `blend::dot4`, so results match the per-joint blend bit for bit.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
pub(super) unsafe fn dot_rows(a: &[__m256; 4], b: &[__m256; 4]) -> __m256 {
    // SAFETY: AVX per the contract.
    unsafe {
        let m01 = _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1]));
        let m23 = _mm256_add_ps(_mm256_mul_ps(a[2], b[2]), _mm256_mul_ps(a[3], b[3]));
        _mm256_add_ps(m01, m23)
    }
}
