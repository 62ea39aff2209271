//! The AVX2 + FMA family. Vertices go eight at a time: each blended matrix is summed as
//! two 256-bit halves (see [`halves`]), the eight are transposed to one vertex per lane,
//! and positions, cofactor normals and tangents are then plain lane-wise arithmetic. The
//! block's inputs and outputs convert between records and rows with in-lane shuffles
//! (no gathers); its joint indices are checked with two vector operations instead of a
//! branch per influence. Nothing is prefetched in software: unlike the AVX-512 kernels on
//! the Xeon, prefetching every stream 128 vertices ahead was 3-5 % slower on Zen 3 with
//! the mesh in cache and no faster with it flushed (its hardware prefetcher keeps up).
//! The last `n % 8` vertices go one at a time, and so do positions alone with one or two
//! influences.

pub(super) mod dual_quaternion;

use super::Skin;
use super::x86::{floats3, floats3_mut, floats4, floats4_mut, halves, joint_out_of_range};
use glam::{Mat4, Vec3, Vec3A};
use std::arch::x86_64::*;

/// [`super::skin_positions_fixed`]. With up to two influences one vertex at a time, the
/// matrix halves times the position summed per influence: a block's transposes would
/// cost more than they save (one vertex at a time was 10-15 % faster for K = 1, 2 on
/// Zen 3, and 5-10 % slower for K = 4). With more, the frames kernel with neither normals
/// nor tangents.
#[target_feature(enable = "avx2,fma")]
pub(super) fn positions<const K: usize>(
    matrices: &[Mat4],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    out: &mut [Vec3],
) {
    if K > 2 {
        frames::<K>(&mut Skin {
            matrices,
            joints,
            weights,
            positions,
            normals: None,
            tangents: None,
            out_positions: out,
            out_normals: None,
            out_tangents: None,
        });
        return;
    }
    for (((o, p), j), w) in out.iter_mut().zip(positions).zip(joints).zip(weights) {
        let pxy = _mm256_set_m128(_mm_set1_ps(p.y), _mm_set1_ps(p.x));
        let pz1 = _mm256_set_m128(_mm_set1_ps(1.0), _mm_set1_ps(p.z));
        let mut acc = _mm256_setzero_ps();
        for k in 0..K {
            // SAFETY: AVX2 + FMA are enabled for this function.
            let (c01, c23) = unsafe { halves(&matrices[usize::from(j[k])]) };
            let s = _mm256_fmadd_ps(c01, pxy, _mm256_mul_ps(c23, pz1));
            acc = _mm256_fmadd_ps(s, _mm256_set1_ps(w[k]), acc);
        }
        let r = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps::<1>(acc));
        *o = Vec3::from(Vec3A::from(r));
    }
}

/// [`super::skin_fixed`]: blocks of 8 vertices ([`block8`]), then the rest one by one.
/// Every slice of `job` holds exactly its vertices.
#[target_feature(enable = "avx2,fma")]
pub(super) fn frames<const K: usize>(job: &mut Skin<'_, K>) {
    let n = job.positions.len();
    let blocks = n / 8 * 8;
    let count = job.matrices.len();
    if count == 0 && K > 0 && blocks > 0 {
        joint_out_of_range(count);
    }
    // The largest index in range, in every 16-bit lane; with 65 536 matrices or more
    // every index is (and with none there are no blocks, or no indices).
    let max = (1..=usize::from(u16::MAX))
        .contains(&count)
        .then(|| _mm256_set1_epi16((count - 1) as i16));
    for base in (0..blocks).step_by(8) {
        // SAFETY: AVX2 + FMA are enabled; `base + 8 <= n`; there are matrices.
        unsafe { block8::<K>(base, job, max) };
    }
    each::<K>(blocks..n, job);
}

/// Whether every joint index of these vertices is at most `limit` (`max` is `limit` in
/// every 16-bit lane): a saturating `index − max` is non-zero exactly for an index above
/// it (AVX2 has no unsigned compare).
///
/// # Safety
/// AVX2 must be available.
#[inline(always)]
pub(super) unsafe fn indices_at_most<const K: usize>(
    joints: &[[u16; K]],
    max: __m256i,
    limit: u16,
) -> bool {
    let flat = joints.as_flattened();
    let (wide, rest) = flat.as_chunks::<16>();
    let (narrow, rest) = rest.as_chunks::<8>();
    // SAFETY: each load reads one chunk; AVX2 per the contract.
    let bad = unsafe {
        let mut bad = _mm256_setzero_si256();
        for c in wide {
            let v = _mm256_loadu_si256(c.as_ptr().cast());
            bad = _mm256_or_si256(bad, _mm256_subs_epu16(v, max));
        }
        let mut bad = _mm_or_si128(
            _mm256_castsi256_si128(bad),
            _mm256_extracti128_si256::<1>(bad),
        );
        for c in narrow {
            let v = _mm_loadu_si128(c.as_ptr().cast());
            bad = _mm_or_si128(bad, _mm_subs_epu16(v, _mm256_castsi256_si128(max)));
        }
        _mm_testz_si128(bad, bad) == 0
    };
    !bad && rest.iter().all(|&j| j <= limit)
}

/// Panics unless every joint index in `joints` is at most `max`'s lanes, 16 at a time:
/// AVX2 has no unsigned compare, but a saturating `index − max` is non-zero exactly for
/// an index above `max`.
///
/// # Safety
/// AVX2 must be available.
#[inline(always)]
unsafe fn check_indices<const K: usize>(joints: &[[u16; K]], max: __m256i, count: usize) {
    let limit = u16::try_from(count.saturating_sub(1)).unwrap_or(u16::MAX);
    // SAFETY: AVX2 per the contract.
    if !unsafe { indices_at_most(joints, max, limit) } {
        joint_out_of_range(count);
    }
}

/// Skins vertices `base..base + 8` of `job`.
///
/// # Safety
/// AVX2 + FMA must be available, `base + 8` at most the job's vertex count and
/// `job.matrices` not empty; `max` is `matrices.len() − 1` in every lane, or `None`
/// when every `u16` index is in range.
#[inline(always)]
unsafe fn block8<const K: usize>(base: usize, job: &mut Skin<'_, K>, max: Option<__m256i>) {
    let (matrices, joints, weights) = (job.matrices, job.joints, job.weights);
    let (positions, normals, tangents) = (job.positions, job.normals, job.tangents);
    let joints = &joints[base..base + 8];
    if let Some(max) = max {
        // SAFETY: AVX2 per the contract.
        unsafe { check_indices(joints, max, matrices.len()) };
    }
    // Indexed addressing is fine here: unlike the AVX-512 kernel's FMAs with an embedded
    // broadcast operand (which split in two with an index, hence its base + displacement
    // weights), a broadcast load is one micro-op either way; reading the weights through
    // an opaque pointer measured the same.
    let w = &weights[base..base + 8];
    // SAFETY: AVX2 + FMA per the contract; every index was checked above (or every
    // `u16` is in range), and `matrices` is not empty.
    unsafe {
        let zero = _mm256_setzero_ps();
        let (mut lo, mut hi) = ([zero; 8], [zero; 8]);
        for l in 0..8 {
            let (mut a01, mut a23) = (zero, zero);
            for k in 0..K {
                let (c01, c23) = halves(matrices.get_unchecked(usize::from(joints[l][k])));
                let wk = _mm256_set1_ps(w[l][k]);
                // The first influence multiplies: one instruction with its matrix load
                // where a fused add to zero needs a register move as well (5-6 % on PNT).
                if k == 0 {
                    (a01, a23) = (_mm256_mul_ps(c01, wk), _mm256_mul_ps(c23, wk));
                } else {
                    a01 = _mm256_fmadd_ps(c01, wk, a01);
                    a23 = _mm256_fmadd_ps(c23, wk, a23);
                }
            }
            (lo[l], hi[l]) = (a01, a23);
        }
        // Rows: c0 xyzw, c1 xyzw (lo); c2 xyzw, c3 xyzw (hi); one vertex per lane.
        let lo = transpose8(&lo);
        let hi = transpose8(&hi);
        let c = [
            [lo[0], lo[1], lo[2]],
            [lo[4], lo[5], lo[6]],
            [hi[0], hi[1], hi[2]],
        ];
        let c3 = [hi[4], hi[5], hi[6]];
        let p = load3(floats3(&positions[base..base + 8]));
        let r = apply(&c, &p, Some(&c3));
        store3(&r, floats3_mut(&mut job.out_positions[base..base + 8]));
        if let (Some(i), Some(o)) = (normals, job.out_normals.as_deref_mut()) {
            let n = load3(floats3(&i[base..base + 8]));
            let r = cofactor_times(&c, &n);
            store3(&normalize8(r), floats3_mut(&mut o[base..base + 8]));
        }
        if let (Some(i), Some(o)) = (tangents, job.out_tangents.as_deref_mut()) {
            let [x, y, z, w] = load4(floats4(&i[base..base + 8]));
            let [x, y, z] = normalize8(apply(&c, &[x, y, z], None));
            store4(&[x, y, z, w], floats4_mut(&mut o[base..base + 8]));
        }
    }
}

/// `M₃ₓ₃ · v (+ t)` for columns `c` (one vertex per lane).
#[inline(always)]
unsafe fn apply(c: &[[__m256; 3]; 3], v: &[__m256; 3], t: Option<&[__m256; 3]>) -> [__m256; 3] {
    // SAFETY: FMA per the caller's contract (no closures: they would not inherit the
    // caller's target features).
    unsafe {
        let mut r = [_mm256_setzero_ps(); 3];
        for (i, r) in r.iter_mut().enumerate() {
            let x = match t {
                Some(t) => _mm256_fmadd_ps(c[2][i], v[2], t[i]),
                None => _mm256_mul_ps(c[2][i], v[2]),
            };
            let x = _mm256_fmadd_ps(c[1][i], v[1], x);
            *r = _mm256_fmadd_ps(c[0][i], v[0], x);
        }
        r
    }
}

/// `±cof(M₃ₓ₃) · n` with the sign of `det M` (the inverse-transpose rule up to a positive
/// factor): `cof(M) = (c1 × c2 | c2 × c0 | c0 × c1)`, `det = c0 · (c1 × c2)`.
#[inline(always)]
unsafe fn cofactor_times(c: &[[__m256; 3]; 3], n: &[__m256; 3]) -> [__m256; 3] {
    // SAFETY: AVX + FMA per the caller's contract.
    unsafe {
        let cross = |a: &[__m256; 3], b: &[__m256; 3]| -> [__m256; 3] {
            let mut r = [_mm256_setzero_ps(); 3];
            for (i, r) in r.iter_mut().enumerate() {
                let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                *r = _mm256_fmsub_ps(a[j], b[k], _mm256_mul_ps(a[k], b[j]));
            }
            r
        };
        let k = [
            cross(&c[1], &c[2]),
            cross(&c[2], &c[0]),
            cross(&c[0], &c[1]),
        ];
        let det = _mm256_fmadd_ps(
            c[0][2],
            k[0][2],
            _mm256_fmadd_ps(c[0][1], k[0][1], _mm256_mul_ps(c[0][0], k[0][0])),
        );
        let sign = _mm256_and_ps(det, _mm256_set1_ps(-0.0));
        let mut r = [_mm256_setzero_ps(); 3];
        for (i, r) in r.iter_mut().enumerate() {
            let x = _mm256_mul_ps(k[0][i], n[0]);
            let x = _mm256_fmadd_ps(k[1][i], n[1], x);
            *r = _mm256_xor_ps(_mm256_fmadd_ps(k[2][i], n[2], x), sign);
        }
        r
    }
}

/// `v · (1 / |v|)` of 8-lane rows, zero where `|v|²` is below `f32::MIN_POSITIVE` (the
/// estimate below takes subnormals for zero) or not finite. `1 / |v|` is the 12-bit
/// estimate with one Newton step (relative error about 1e-6 against glam's
/// `normalize_or_zero`): a 256-bit square root and division measured 1-3 % slower.
#[inline(always)]
unsafe fn normalize8(v: [__m256; 3]) -> [__m256; 3] {
    // SAFETY: AVX + FMA per the caller's contract.
    unsafe {
        let len2 = _mm256_fmadd_ps(
            v[2],
            v[2],
            _mm256_fmadd_ps(v[1], v[1], _mm256_mul_ps(v[0], v[0])),
        );
        let y = _mm256_rsqrt_ps(len2);
        let hx = _mm256_mul_ps(len2, _mm256_set1_ps(0.5));
        let inv = _mm256_mul_ps(
            y,
            _mm256_fnmadd_ps(_mm256_mul_ps(hx, y), y, _mm256_set1_ps(1.5)),
        );
        let ok = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GE_OQ>(len2, _mm256_set1_ps(f32::MIN_POSITIVE)),
            _mm256_cmp_ps::<_CMP_LT_OQ>(len2, _mm256_set1_ps(f32::INFINITY)),
        );
        v.map(|c| _mm256_and_ps(_mm256_mul_ps(c, inv), ok))
    }
}

/// 8 `Vec3`s (24 floats) as rows `x, y, z`, vertex `l` in lane `l`: vertices 0..4 from
/// the low 128-bit halves, 4..8 from the high: three 256-bit loads, two blends and one
/// cross-lane permute, then five in-lane shuffles (three 128-bit inserts from memory in
/// place of the blends and permute measured 3 % slower for positions on Zen 3).
///
/// # Panics
/// When `f` holds fewer than 24 floats.
#[inline(always)]
unsafe fn load3(f: &[f32]) -> [__m256; 3] {
    let f = &f[..24];
    // SAFETY: AVX per the caller's contract; every load is inside `f`.
    unsafe {
        let p = f.as_ptr();
        // Three 256-bit loads; two blends and one cross-lane permute regroup their halves.
        let (f0, f8, f16) = (
            _mm256_loadu_ps(p),
            _mm256_loadu_ps(p.add(8)),
            _mm256_loadu_ps(p.add(16)),
        );
        let m03 = _mm256_blend_ps::<0xF0>(f0, f8); // x0 y0 z0 x1 | x4 y4 z4 x5
        let m14 = _mm256_permute2f128_ps::<0x21>(f0, f16); // y1 z1 x2 y2 | y5 z5 x6 y6
        let m25 = _mm256_blend_ps::<0xF0>(f8, f16); // z2 x3 y3 z3 | z6 x7 y7 z7
        let xy = _mm256_shuffle_ps::<0b10_01_11_10>(m14, m25); // x2 y2 x3 y3
        let yz = _mm256_shuffle_ps::<0b01_00_10_01>(m03, m14); // y0 z0 y1 z1
        [
            _mm256_shuffle_ps::<0b10_00_11_00>(m03, xy),
            _mm256_shuffle_ps::<0b11_01_10_00>(yz, xy),
            _mm256_shuffle_ps::<0b11_00_11_01>(yz, m25),
        ]
    }
}

/// Rows `x, y, z` (vertex `l` in lane `l`) stored as 8 `Vec3`s (24 floats), the inverse
/// of [`load3`].
///
/// # Panics
/// When `f` holds fewer than 24 floats.
#[inline(always)]
unsafe fn store3(v: &[__m256; 3], f: &mut [f32]) {
    let f = &mut f[..24];
    // SAFETY: AVX per the caller's contract; every store is inside `f`.
    unsafe {
        let [x, y, z] = *v;
        let xy = _mm256_shuffle_ps::<0b10_00_10_00>(x, y); // x0 x2 y0 y2
        let yz = _mm256_shuffle_ps::<0b11_01_11_01>(y, z); // y1 y3 z1 z3
        let zx = _mm256_shuffle_ps::<0b11_01_10_00>(z, x); // z0 z2 x1 x3
        let m03 = _mm256_shuffle_ps::<0b10_00_10_00>(xy, zx); // x0 y0 z0 x1
        let m14 = _mm256_shuffle_ps::<0b11_01_10_00>(yz, xy); // y1 z1 x2 y2
        let m25 = _mm256_shuffle_ps::<0b11_01_11_01>(zx, yz); // z2 x3 y3 z3
        let p = f.as_mut_ptr();
        _mm256_storeu_ps(p, _mm256_permute2f128_ps::<0x20>(m03, m14));
        _mm256_storeu_ps(p.add(8), _mm256_permute2f128_ps::<0x30>(m25, m03));
        _mm256_storeu_ps(p.add(16), _mm256_permute2f128_ps::<0x31>(m14, m25));
    }
}

/// 8 `Vec4`s (32 floats) as rows `x, y, z, w`, vertex `l` in lane `l`: four 256-bit
/// loads, four cross-lane permutes, then a 4 × 4 transpose in each 128-bit half.
///
/// # Panics
/// When `f` holds fewer than 32 floats.
#[inline(always)]
unsafe fn load4(f: &[f32]) -> [__m256; 4] {
    let f = &f[..32];
    // SAFETY: AVX per the caller's contract; every load is inside `f`.
    unsafe {
        let p = f.as_ptr();
        // Vertices 0 1, 2 3, 4 5, 6 7 as 256-bit loads, then vertex l | l + 4.
        let (v01, v23) = (_mm256_loadu_ps(p), _mm256_loadu_ps(p.add(8)));
        let (v45, v67) = (_mm256_loadu_ps(p.add(16)), _mm256_loadu_ps(p.add(24)));
        let a = _mm256_permute2f128_ps::<0x20>(v01, v45);
        let b = _mm256_permute2f128_ps::<0x31>(v01, v45);
        let c = _mm256_permute2f128_ps::<0x20>(v23, v67);
        let d = _mm256_permute2f128_ps::<0x31>(v23, v67);
        let t0 = _mm256_unpacklo_ps(a, b); // x0 x1 y0 y1
        let t1 = _mm256_unpacklo_ps(c, d); // x2 x3 y2 y3
        let t2 = _mm256_unpackhi_ps(a, b); // z0 z1 w0 w1
        let t3 = _mm256_unpackhi_ps(c, d); // z2 z3 w2 w3
        [
            _mm256_shuffle_ps::<0x44>(t0, t1),
            _mm256_shuffle_ps::<0xEE>(t0, t1),
            _mm256_shuffle_ps::<0x44>(t2, t3),
            _mm256_shuffle_ps::<0xEE>(t2, t3),
        ]
    }
}

/// Rows `x, y, z, w` stored as 8 `Vec4`s (32 floats), the inverse of [`load4`].
///
/// # Panics
/// When `f` holds fewer than 32 floats.
#[inline(always)]
unsafe fn store4(v: &[__m256; 4], f: &mut [f32]) {
    let f = &mut f[..32];
    // SAFETY: AVX per the caller's contract; every store is inside `f`.
    unsafe {
        let [x, y, z, w] = *v;
        let u0 = _mm256_unpacklo_ps(x, y); // x0 y0 x1 y1
        let u1 = _mm256_unpackhi_ps(x, y); // x2 y2 x3 y3
        let u2 = _mm256_unpacklo_ps(z, w); // z0 w0 z1 w1
        let u3 = _mm256_unpackhi_ps(z, w); // z2 w2 z3 w3
        let v04 = _mm256_shuffle_ps::<0x44>(u0, u2);
        let v15 = _mm256_shuffle_ps::<0xEE>(u0, u2);
        let v26 = _mm256_shuffle_ps::<0x44>(u1, u3);
        let v37 = _mm256_shuffle_ps::<0xEE>(u1, u3);
        let p = f.as_mut_ptr();
        _mm256_storeu_ps(p, _mm256_permute2f128_ps::<0x20>(v04, v15));
        _mm256_storeu_ps(p.add(8), _mm256_permute2f128_ps::<0x20>(v26, v37));
        _mm256_storeu_ps(p.add(16), _mm256_permute2f128_ps::<0x31>(v04, v15));
        _mm256_storeu_ps(p.add(24), _mm256_permute2f128_ps::<0x31>(v26, v37));
    }
}

/// `a × b` of the xyz lanes.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn cross(a: __m128, b: __m128) -> __m128 {
    let a_yzx = _mm_permute_ps::<0b11_00_10_01>(a);
    let b_yzx = _mm_permute_ps::<0b11_00_10_01>(b);
    let c = _mm_fmsub_ps(a, b_yzx, _mm_mul_ps(a_yzx, b));
    _mm_permute_ps::<0b11_00_10_01>(c)
}

/// Sum of the xyz lanes of `a · b`, in every lane.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn dot3(a: __m128, b: __m128) -> __m128 {
    _mm_dp_ps::<0x7F>(a, b)
}

/// `v / |v|`, or zero when `v` vanishes.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn normalize_or_zero(v: __m128) -> __m128 {
    let len2 = dot3(v, v);
    let r = _mm_div_ps(v, _mm_sqrt_ps(len2));
    let ok = _mm_and_ps(
        _mm_cmp_ps::<_CMP_GT_OQ>(len2, _mm_setzero_ps()),
        _mm_cmp_ps::<_CMP_LT_OQ>(len2, _mm_set1_ps(f32::INFINITY)),
    );
    _mm_and_ps(r, ok)
}

/// Transposes 8 rows of 8: element `i` of row `l` becomes element `l` of row `i`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn transpose8(r: &[__m256; 8]) -> [__m256; 8] {
    let t0 = _mm256_unpacklo_ps(r[0], r[1]);
    let t1 = _mm256_unpackhi_ps(r[0], r[1]);
    let t2 = _mm256_unpacklo_ps(r[2], r[3]);
    let t3 = _mm256_unpackhi_ps(r[2], r[3]);
    let t4 = _mm256_unpacklo_ps(r[4], r[5]);
    let t5 = _mm256_unpackhi_ps(r[4], r[5]);
    let t6 = _mm256_unpacklo_ps(r[6], r[7]);
    let t7 = _mm256_unpackhi_ps(r[6], r[7]);
    let s0 = _mm256_shuffle_ps::<0x44>(t0, t2);
    let s1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
    let s2 = _mm256_shuffle_ps::<0x44>(t1, t3);
    let s3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
    let s4 = _mm256_shuffle_ps::<0x44>(t4, t6);
    let s5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
    let s6 = _mm256_shuffle_ps::<0x44>(t5, t7);
    let s7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
    [
        _mm256_permute2f128_ps::<0x20>(s0, s4),
        _mm256_permute2f128_ps::<0x20>(s1, s5),
        _mm256_permute2f128_ps::<0x20>(s2, s6),
        _mm256_permute2f128_ps::<0x20>(s3, s7),
        _mm256_permute2f128_ps::<0x31>(s0, s4),
        _mm256_permute2f128_ps::<0x31>(s1, s5),
        _mm256_permute2f128_ps::<0x31>(s2, s6),
        _mm256_permute2f128_ps::<0x31>(s3, s7),
    ]
}

/// One vertex at a time, for `range`.
#[target_feature(enable = "avx2,fma")]
fn each<const K: usize>(range: std::ops::Range<usize>, job: &mut Skin<'_, K>) {
    let (matrices, joints, weights) = (job.matrices, job.joints, job.weights);
    let (positions, normals, tangents) = (job.positions, job.normals, job.tangents);
    let out_positions = &mut *job.out_positions;
    let (mut out_normals, mut out_tangents) = (
        job.out_normals.as_deref_mut(),
        job.out_tangents.as_deref_mut(),
    );
    for v in range {
        let mut a01 = _mm256_setzero_ps();
        let mut a23 = _mm256_setzero_ps();
        for k in 0..K {
            // SAFETY: AVX2 + FMA are enabled for this function.
            let (c01, c23) = unsafe { halves(&matrices[joints[v][k] as usize]) };
            let w = _mm256_set1_ps(weights[v][k]);
            a01 = _mm256_fmadd_ps(c01, w, a01);
            a23 = _mm256_fmadd_ps(c23, w, a23);
        }
        let p = positions[v];
        let pxy = _mm256_set_m128(_mm_set1_ps(p.y), _mm_set1_ps(p.x));
        let pz1 = _mm256_set_m128(_mm_set1_ps(1.0), _mm_set1_ps(p.z));
        let s = _mm256_fmadd_ps(a01, pxy, _mm256_mul_ps(a23, pz1));
        let r = _mm_add_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps::<1>(s));
        out_positions[v] = Vec3::from(Vec3A::from(r));
        let c0 = _mm256_castps256_ps128(a01);
        let c1 = _mm256_extractf128_ps::<1>(a01);
        let c2 = _mm256_castps256_ps128(a23);
        if let (Some(i), Some(o)) = (normals, out_normals.as_deref_mut()) {
            let n = i[v];
            let x12 = cross(c1, c2);
            let det = dot3(c0, x12);
            let sign = _mm_and_ps(det, _mm_set1_ps(-0.0));
            let m = _mm_mul_ps(x12, _mm_set1_ps(n.x));
            let m = _mm_fmadd_ps(cross(c2, c0), _mm_set1_ps(n.y), m);
            let m = _mm_fmadd_ps(cross(c0, c1), _mm_set1_ps(n.z), m);
            o[v] = Vec3::from(Vec3A::from(normalize_or_zero(_mm_xor_ps(m, sign))));
        }
        if let (Some(i), Some(o)) = (tangents, out_tangents.as_deref_mut()) {
            let t = i[v];
            let m = _mm_mul_ps(c0, _mm_set1_ps(t.x));
            let m = _mm_fmadd_ps(c1, _mm_set1_ps(t.y), m);
            let m = _mm_fmadd_ps(c2, _mm_set1_ps(t.z), m);
            o[v] = Vec3::from(Vec3A::from(normalize_or_zero(m))).extend(t.w);
        }
    }
}
