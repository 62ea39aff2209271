//! AVX2 + FMA kernels for the hot sampling cases (LINEAR and held keys), eight joints
//! per step (sixteen for the fused sample + blend where the CPU has AVX-512). Key blocks are structure-of-arrays (`component × lanes`, see
//! [`crate::animation::KeyGroup`]); results are transposed back to one value per joint
//! and stored into the joint-local pose. Only called after runtime feature detection.

use crate::animation::LANES;
use crate::quat::{COS_FRAC_PI_4, TERMS, series_poly, slerp};
use glam::{Quat, Vec3, Vec3A, Vec4};
use puppetry_rig::Transform;
use std::arch::x86_64::*;

/// Loads one 8-float chunk.
///
/// # Safety
/// The CPU must support AVX (callers are AVX2 + FMA functions).
#[inline(always)]
unsafe fn load8(chunk: &[f32]) -> __m256 {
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
unsafe fn load8_at(block: &[f32], o: usize) -> __m256 {
    debug_assert!(o + LANES <= block.len());
    // SAFETY: per the contract.
    unsafe { _mm256_loadu_ps(block.as_ptr().add(o)) }
}

/// Row `c` of a structure-of-arrays block, split into 8-lane chunks.
#[inline(always)]
fn rows(block: &[f32], lanes: usize, c: usize) -> std::slice::ChunksExact<'_, f32> {
    block[c * lanes..(c + 1) * lanes].chunks_exact(LANES)
}

/// Transposes four 8-lane component vectors into eight 4-component vectors, lane order.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
unsafe fn transpose(x: __m256, y: __m256, z: __m256, w: __m256) -> [__m128; 8] {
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
fn put<const P: u8>(o: &mut Transform, v: __m128) {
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
const FLAT: bool = std::mem::offset_of!(Transform, rotation) == 0
    && std::mem::offset_of!(Transform, translation) == 16
    && std::mem::offset_of!(Transform, scale) == 28
    && std::mem::size_of::<Transform>() == 48;

/// `(tx, ty, tz, sx)` and `(tz, sx, sy, sz)` of a transform laid out [`FLAT`].
///
/// # Safety
/// `FLAT` must hold.
#[inline(always)]
unsafe fn load_ts(t: &Transform) -> (__m128, __m128) {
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
unsafe fn store_ts(o: &mut Transform, lo: __m128, hi: __m128) {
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
unsafe fn store_trs(o: &mut Transform, t: __m128, q: __m128, s: __m128) {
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
unsafe fn store_all(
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
fn store<const P: u8>(targets: Targets<'_>, first: usize, v: &[__m128; 8], out: &mut [Transform]) {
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
    fn check(&self, components: usize, lanes: usize) {
        assert!(
            lanes.is_multiple_of(LANES)
                && self.a.len() >= components * lanes
                && self.b.len() >= components * lanes,
            "key blocks shorter than {components} rows of {lanes} lanes"
        );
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

/// Lerp of 3-component rows at chunk offset `first`.
///
/// # Safety
/// The CPU must support AVX2 + FMA (callers are AVX2 + FMA functions); `span` must
/// pass [`Span::check`] for 3 components and `lanes`, and `first + 8 <= lanes`.
#[inline(always)]
unsafe fn lerp_rows(span: Span<'_>, lanes: usize, first: usize) -> [__m256; 3] {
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
struct SlerpCoeffs {
    pt: [f32; TERMS + 1],
    pd: [f32; TERMS + 1],
    alpha: f32,
}

/// Slerp of 8 quaternion pairs at chunk offset `first`; a chunk with a pair more than
/// 90° apart is done lane by lane with the scalar slerp (arc halving).
///
/// # Safety
/// The CPU must support AVX2 + FMA (callers are AVX2 + FMA functions); `span` must
/// pass [`Span::check`] for 4 components and `lanes`, and `first + 8 <= lanes`.
#[inline(always)]
unsafe fn slerp_rows(span: Span<'_>, k: &SlerpCoeffs, lanes: usize, first: usize) -> [__m256; 4] {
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
fn wide_rows(span: Span<'_>, lanes: usize, first: usize) -> [__m256; 4] {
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

/// `(m0 + m1) + (m2 + m3)` for `m = a ⊙ b` over four component rows — the sum order
/// of [`dot4`], so results match the per-joint blend bit for bit.
///
/// # Safety
/// The CPU must support AVX.
#[inline(always)]
unsafe fn dot_rows(a: &[__m256; 4], b: &[__m256; 4]) -> __m256 {
    // SAFETY: AVX per the contract.
    unsafe {
        let m01 = _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1]));
        let m23 = _mm256_add_ps(_mm256_mul_ps(a[2], b[2]), _mm256_mul_ps(a[3], b[3]));
        _mm256_add_ps(m01, m23)
    }
}

/// Samples two animations that each cover joints `0..n` with one full bundle and
/// blends them with weights `wa`, `wb` (`wa + wb = total ≥` the threshold), 8 joints at
/// a time in registers: the same sums as [`sample_bundle`] twice followed by
/// [`blend_layers`], without the two intermediate poses.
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
    if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512dq") {
        // SAFETY: the CPU supports the features the function is compiled for; the spans
        // passed their checks above.
        first = unsafe { sample_blend2_x16(&blend, limit, rest, out) };
    }
    for first in (first..limit).step_by(LANES) {
        // SAFETY: as above; `first + 8 <= limit <= lanes`.
        unsafe { blend2_chunk8(&blend, first, rest, out) };
    }
}

/// The shared inputs of [`sample_blend2`]'s chunks.
struct Blend2<'a, 'k> {
    a: Spans<'a>,
    b: Spans<'a>,
    ka: &'k SlerpCoeffs,
    kb: &'k SlerpCoeffs,
    wa: f32,
    wb: f32,
    total: f32,
    lanes: usize,
}

/// Joints `first..first + 8` of [`sample_blend2`] (fewer at the end of `out`).
///
/// # Safety
/// The spans must have passed their checks for `x.lanes`, and `first + 8 <= x.lanes`.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn blend2_chunk8(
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
fn store_blended(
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

/// Blocks of 16 joints of [`sample_blend2`] in 512-bit registers, the same operations
/// lane for lane as [`blend2_chunk8`] (so the same bits); a block with a key pair more
/// than 90° apart in either clip is done as two 8-joint chunks (their scalar slerp).
/// Returns the first joint not done (a multiple of 16; the caller does the rest).
///
/// # Safety
/// The spans must have passed their checks for `x.lanes`, and `limit <= x.lanes`.
#[target_feature(enable = "avx512f,avx512dq,avx2,fma")]
unsafe fn sample_blend2_x16(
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

/// [`transpose`] for 16 lanes: four 16-lane component vectors into sixteen 4-component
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

/// [`slerp_rows`] for 16 lanes; `None` when a pair is more than 90° apart.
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

/// [`lerp_rows`] for 16 lanes.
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

/// [`dot_rows`] for 16 lanes (the same sum order).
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
