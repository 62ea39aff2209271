//! The AVX-512 family (F, BW and DQ): a whole column-major matrix is one 512-bit
//! register, so blending `K` matrices is `K` FMAs. Positions go four vertices at a time;
//! positions with normals and tangents sixteen at a time, their blended matrices
//! transposed to one vertex per lane. Every stream is prefetched [`PREFETCH_AHEAD`]
//! vertices ahead.

use super::Skin;
use super::x86::{floats3, floats3_mut, floats4, floats4_mut, joint_out_of_range};
use glam::{Mat4, Vec3, Vec3A};
use std::arch::x86_64::*;

/// `Σ_k w_k · matrices[j_k]`, one matrix per 512-bit register; four influences are
/// summed as a tree, `(w₀M₀ + w₁M₁) + (w₂M₂ + w₃M₃)`, for a shorter dependency chain.
///
/// # Safety
/// AVX-512F must be available, and every `j[k]` below `matrices.len()`.
#[inline(always)]
unsafe fn blend512<const K: usize>(matrices: &[Mat4], j: &[u16; K], w: &[f32; K]) -> __m512 {
    // SAFETY: AVX-512F and the joint indices per the contract.
    unsafe {
        let term = |k: usize| {
            let m: &[f32; 16] = matrices.get_unchecked(usize::from(j[k])).as_ref();
            (_mm512_loadu_ps(m.as_ptr()), _mm512_set1_ps(w[k]))
        };
        if K == 4 {
            let ((m0, w0), (m1, w1)) = (term(0), term(1));
            let ((m2, w2), (m3, w3)) = (term(2), term(3));
            let a = _mm512_fmadd_ps(m1, w1, _mm512_mul_ps(m0, w0));
            let b = _mm512_fmadd_ps(m3, w3, _mm512_mul_ps(m2, w2));
            return _mm512_add_ps(a, b);
        }
        let mut acc = _mm512_setzero_ps();
        for k in 0..K {
            let (m, w) = term(k);
            acc = _mm512_fmadd_ps(m, w, acc);
        }
        acc
    }
}

/// `count` in every 16-bit lane: joint indices at or above it are out of range. `None`
/// with 65 536 matrices or more, when every index is in range.
///
/// # Safety
/// AVX-512F must be available.
#[inline(always)]
unsafe fn index_limit(count: usize) -> Option<__m512i> {
    // SAFETY: AVX-512F per the contract.
    (count <= usize::from(u16::MAX)).then(|| unsafe { _mm512_set1_epi16(count as u16 as i16) })
}

/// Whether any of the `len` joint indices at `p` is at or above `limit`'s lanes,
/// checked 32 at a time (one compare for a block's indices instead of a branch per
/// influence).
///
/// # Safety
/// AVX-512F and BW must be available, and `p` point at `len` readable indices.
#[inline(always)]
unsafe fn any_at_or_above(p: *const i16, len: usize, limit: __m512i) -> bool {
    // SAFETY: per the contract; masked lanes are not read.
    unsafe {
        let mut bad = 0;
        for i in (0..len).step_by(32) {
            let left = len - i;
            let mask: __mmask32 = if left >= 32 {
                u32::MAX
            } else {
                (1 << left) - 1
            };
            let v = _mm512_maskz_loadu_epi16(mask, p.add(i));
            bad |= _mm512_mask_cmpge_epu16_mask(mask, v, limit);
        }
        bad != 0
    }
}

/// How far ahead, in vertices, the AVX-512 kernels prefetch their streams. A mesh
/// the size of the benchmark's (100 000 vertices, 6 MB of inputs and outputs) does
/// not stay in L2, and when it has left L3 too the hardware prefetcher alone keeps
/// too few lines in flight: prefetching every stream this far ahead (written lines
/// for writing) was 30 % faster on a cold mesh and within noise on a warm one (on the
/// AVX-512 Xeon; the AVX2 kernel does not prefetch, see its module).
const PREFETCH_AHEAD: usize = 128;

/// Prefetches, into L1, the cache lines of the `bytes` bytes at `p` (`T0`), or with
/// intent to write (`ET0`). `p` may point anywhere: it is only an address (computed
/// with wrapping arithmetic by the callers), and prefetches never fault.
#[inline(always)]
fn prefetch<const WRITE: bool>(p: *const u8, bytes: usize) {
    for offset in (0..bytes).step_by(64) {
        let line = p.wrapping_add(offset).cast::<i8>();
        // SAFETY: a prefetch reads nothing architecturally and never faults.
        unsafe {
            if WRITE {
                _mm_prefetch::<_MM_HINT_ET0>(line);
            } else {
                _mm_prefetch::<_MM_HINT_T0>(line);
            }
        }
    }
}

/// AVX-512 (F and BW): a whole matrix is one register, so blending `K`
/// matrices is `K` FMAs; `M · p` is one multiply by `(px×4 | py×4 | pz×4 | 1×4)` and
/// a sum of the four column quarters. Vertices go four at a time: one masked load
/// brings their 12 position floats, one compare checks their `4·K` joint indices
/// (instead of a branch per influence), the four sums are reduced together (two
/// shuffle-and-add levels instead of four horizontal sums) and one masked store
/// writes 12 floats.
#[target_feature(enable = "avx512f,avx512bw")]
pub(super) fn positions<const K: usize>(
    matrices: &[Mat4],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    out: &mut [Vec3],
) {
    let n = positions.len();
    let blocks = n / 4 * 4;
    // Lanes of the loaded block (12 position floats, then 1.0s) that vertex `l`
    // multiplies its blended matrix by: x×4, y×4, z×4, 1×4.
    let spread: [__m512i; 4] = std::array::from_fn(|l| {
        let (x, y, z) = (3 * l as i32, 3 * l as i32 + 1, 3 * l as i32 + 2);
        _mm512_set_epi32(15, 15, 15, 15, z, z, z, z, y, y, y, y, x, x, x, x)
    });
    let pack = _mm512_set_epi32(15, 15, 15, 15, 14, 13, 12, 10, 9, 8, 6, 5, 4, 2, 1, 0);
    let ones = _mm512_set1_ps(1.0);
    let count = matrices.len();
    // SAFETY: AVX-512F is enabled for this function.
    let limit = unsafe { index_limit(count) };
    for (((o, p), j), w) in out[..blocks]
        .chunks_exact_mut(4)
        .zip(positions[..blocks].chunks_exact(4))
        .zip(joints[..blocks].chunks_exact(4))
        .zip(weights[..blocks].chunks_exact(4))
    {
        prefetch::<false>(p.as_ptr().wrapping_add(PREFETCH_AHEAD).cast(), 48);
        prefetch::<false>(j.as_ptr().wrapping_add(PREFETCH_AHEAD).cast(), 8 * K);
        prefetch::<false>(w.as_ptr().wrapping_add(PREFETCH_AHEAD).cast(), 16 * K);
        prefetch::<true>(o.as_ptr().wrapping_add(PREFETCH_AHEAD).cast(), 48);
        // SAFETY: the 12 floats of the 4 vertices in `p`; the masked lanes are
        // not read.
        let p = unsafe { _mm512_mask_loadu_ps(ones, 0x0FFF, p.as_ptr().cast::<f32>()) };
        // SAFETY: the 4·K indices of the 4 vertices in `j`.
        if let Some(limit) = limit
            && unsafe { any_at_or_above(j.as_ptr().cast(), 4 * K, limit) }
        {
            joint_out_of_range(count);
        }
        // The weights are read through a pointer the optimiser cannot tie to the
        // loop counter, so it addresses them base + displacement: an indexed
        // memory operand would split each broadcast-FMA into two micro-ops (about
        // a tenth of the kernel's time).
        // SAFETY: `w` is a chunk of exactly 4 weight records.
        let w = unsafe { &*std::hint::black_box(w.as_ptr().cast::<[[f32; K]; 4]>()) };
        // SAFETY: AVX-512F is enabled for this function; the indices were checked.
        let prod = unsafe {
            [
                blend512(matrices, &j[0], &w[0]),
                blend512(matrices, &j[1], &w[1]),
                blend512(matrices, &j[2], &w[2]),
                blend512(matrices, &j[3], &w[3]),
            ]
        };
        let prod = [
            _mm512_mul_ps(prod[0], _mm512_permutexvar_ps(spread[0], p)),
            _mm512_mul_ps(prod[1], _mm512_permutexvar_ps(spread[1], p)),
            _mm512_mul_ps(prod[2], _mm512_permutexvar_ps(spread[2], p)),
            _mm512_mul_ps(prod[3], _mm512_permutexvar_ps(spread[3], p)),
        ];
        // Quarters q0..q3 of each product: (q0 + q2) + (q1 + q3), as one vertex at
        // a time would sum them.
        let ab = _mm512_add_ps(
            _mm512_shuffle_f32x4::<0b01_00_01_00>(prod[0], prod[1]),
            _mm512_shuffle_f32x4::<0b11_10_11_10>(prod[0], prod[1]),
        );
        let cd = _mm512_add_ps(
            _mm512_shuffle_f32x4::<0b01_00_01_00>(prod[2], prod[3]),
            _mm512_shuffle_f32x4::<0b11_10_11_10>(prod[2], prod[3]),
        );
        let r = _mm512_add_ps(
            _mm512_shuffle_f32x4::<0b10_00_10_00>(ab, cd),
            _mm512_shuffle_f32x4::<0b11_01_11_01>(ab, cd),
        );
        let r = _mm512_permutexvar_ps(pack, r);
        // SAFETY: the 12 floats of the 4 vertices in `o`; the masked lanes are not
        // written.
        unsafe { _mm512_mask_storeu_ps(o.as_mut_ptr().cast::<f32>(), 0x0FFF, r) };
    }
    let spread1 = _mm512_set_epi32(3, 3, 3, 3, 2, 2, 2, 2, 1, 1, 1, 1, 0, 0, 0, 0);
    for v in blocks..n {
        let p = positions[v];
        let p4 = _mm512_castps128_ps512(_mm_set_ps(1.0, p.z, p.y, p.x));
        if joints[v].iter().any(|&j| usize::from(j) >= count) {
            joint_out_of_range(count);
        }
        // SAFETY: AVX-512F is enabled for this function; the indices were checked.
        let m = unsafe { blend512(matrices, &joints[v], &weights[v]) };
        let prod = _mm512_mul_ps(m, _mm512_permutexvar_ps(spread1, p4));
        let lo = _mm512_castps512_ps256(prod);
        let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(prod)));
        let s = _mm256_add_ps(lo, hi);
        let r = _mm_add_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps::<1>(s));
        out[v] = Vec3::from(Vec3A::from(r));
    }
}

/// Permute tables for the 16-vertex AoS ↔ SoA conversions (`_mm512_permutex2var_ps`
/// indices: 0..16 pick from the first register, 16..32 from the second).
struct Tables {
    /// `deinterleave3`: component k from (a, b), then (that, c).
    d3a: [[i32; 16]; 3],
    d3b: [[i32; 16]; 3],
    /// `interleave3`: output register k from (x, y), then (that, z).
    i3a: [[i32; 16]; 3],
    i3b: [[i32; 16]; 3],
    /// `deinterleave4`: component k of vertices 0..8 from (r0, r1), 8..16 from (r2, r3).
    d4: [[i32; 16]; 4],
    /// `interleave4`: output register q from (x, y) and from (z, w).
    i4: [[i32; 16]; 4],
}

const fn tables() -> Tables {
    let mut t = Tables {
        d3a: [[0; 16]; 3],
        d3b: [[0; 16]; 3],
        i3a: [[0; 16]; 3],
        i3b: [[0; 16]; 3],
        d4: [[0; 16]; 4],
        i4: [[0; 16]; 4],
    };
    let mut k = 0;
    while k < 4 {
        let mut i = 0;
        while i < 16 {
            if k < 3 {
                // Component k of vertex i is float 3i + k of the 48 (a: 0..16, b, c).
                let s = (3 * i + k) as i32;
                t.d3a[k][i] = if s < 32 { s } else { 0 };
                t.d3b[k][i] = if s < 32 { i as i32 } else { 16 + s - 32 };
                // Output register k, lane i: float 16k + i, vertex g / 3, component g % 3.
                let g = 16 * k + i;
                let v = (g / 3) as i32;
                t.i3a[k][i] = match g % 3 {
                    0 => v,
                    1 => 16 + v,
                    _ => 0,
                };
                t.i3b[k][i] = if g % 3 < 2 { i as i32 } else { 16 + v };
            }
            // Component k of vertex i is float 4i + k of the 64.
            t.d4[k][i] = (4 * (i % 8) + k) as i32;
            // Output register k (four vertices), lane i: vertex 4k + i / 4, component
            // i % 4, taken from the first (components 0 and 2) or second (1 and 3) row.
            t.i4[k][i] = ((4 * k + i / 4) + 16 * ((i % 4) % 2)) as i32;
            i += 1;
        }
        k += 1;
    }
    t
}

const TABLES: Tables = tables();

/// An index table as a register.
///
/// # Safety
/// AVX-512F.
#[inline(always)]
unsafe fn idx(t: &[i32; 16]) -> __m512i {
    // SAFETY: 16 i32s; AVX-512F per the contract.
    unsafe { _mm512_loadu_si512(t.as_ptr().cast()) }
}

/// 16 `Vec3`s (48 floats from `p`) as three 16-lane rows `x, y, z`.
///
/// # Safety
/// AVX-512F; `p` points at 48 readable floats.
#[inline(always)]
unsafe fn deinterleave3(p: *const f32) -> [__m512; 3] {
    // SAFETY: per the contract.
    unsafe {
        let (a, b, c) = (
            _mm512_loadu_ps(p),
            _mm512_loadu_ps(p.add(16)),
            _mm512_loadu_ps(p.add(32)),
        );
        let mut r = [_mm512_setzero_ps(); 3];
        for ((r, first), second) in r.iter_mut().zip(&TABLES.d3a).zip(&TABLES.d3b) {
            let t = _mm512_permutex2var_ps(a, idx(first), b);
            *r = _mm512_permutex2var_ps(t, idx(second), c);
        }
        r
    }
}

/// Three 16-lane rows `x, y, z` stored as 16 `Vec3`s (48 floats at `p`).
///
/// # Safety
/// AVX-512F; `p` points at 48 writable floats.
#[inline(always)]
unsafe fn interleave3(v: &[__m512; 3], p: *mut f32) {
    // SAFETY: per the contract.
    unsafe {
        for k in 0..3 {
            let t = _mm512_permutex2var_ps(v[0], idx(&TABLES.i3a[k]), v[1]);
            let o = _mm512_permutex2var_ps(t, idx(&TABLES.i3b[k]), v[2]);
            _mm512_storeu_ps(p.add(16 * k), o);
        }
    }
}

/// 16 `Vec4`s (64 floats from `p`) as four 16-lane rows.
///
/// # Safety
/// AVX-512F; `p` points at 64 readable floats.
#[inline(always)]
unsafe fn deinterleave4(p: *const f32) -> [__m512; 4] {
    // SAFETY: per the contract.
    unsafe {
        let r = [
            _mm512_loadu_ps(p),
            _mm512_loadu_ps(p.add(16)),
            _mm512_loadu_ps(p.add(32)),
            _mm512_loadu_ps(p.add(48)),
        ];
        let mut o = [_mm512_setzero_ps(); 4];
        for (o, t) in o.iter_mut().zip(&TABLES.d4) {
            let lo = _mm512_permutex2var_ps(r[0], idx(t), r[1]);
            let hi = _mm512_permutex2var_ps(r[2], idx(t), r[3]);
            *o = _mm512_mask_blend_ps(0xFF00, lo, hi);
        }
        o
    }
}

/// Four 16-lane rows stored as 16 `Vec4`s (64 floats at `p`).
///
/// # Safety
/// AVX-512F; `p` points at 64 writable floats.
#[inline(always)]
unsafe fn interleave4(v: &[__m512; 4], p: *mut f32) {
    // SAFETY: per the contract.
    unsafe {
        for q in 0..4 {
            let xz = _mm512_permutex2var_ps(v[0], idx(&TABLES.i4[q]), v[1]);
            let zw = _mm512_permutex2var_ps(v[2], idx(&TABLES.i4[q]), v[3]);
            // Components 0, 1 of each vertex from the first, 2, 3 from the second.
            _mm512_storeu_ps(p.add(16 * q), _mm512_mask_blend_ps(0xCCCC, xz, zw));
        }
    }
}

/// The x, y, z rows of the 16 blended matrices' columns, one vertex per lane:
/// `c[column][row]`, from `m` (one column-major matrix per register).
///
/// # Safety
/// AVX-512F.
#[inline(always)]
unsafe fn transpose_columns(m: &[__m512; 16]) -> [[__m512; 3]; 4] {
    // SAFETY: AVX-512F per the contract.
    unsafe {
        let zero = _mm512_setzero_ps();
        let mut t = [zero; 16];
        for j in 0..8 {
            t[2 * j] = _mm512_unpacklo_ps(m[2 * j], m[2 * j + 1]);
            t[2 * j + 1] = _mm512_unpackhi_ps(m[2 * j], m[2 * j + 1]);
        }
        // u[4g + i], 128-bit lane L: element 4L + i of matrices 4g..4g + 4 (i < 3).
        let mut u = [zero; 16];
        for g in 0..4 {
            let pd = |x: __m512| _mm512_castps_pd(x);
            let (t0, t1, t2, t3) = (t[4 * g], t[4 * g + 1], t[4 * g + 2], t[4 * g + 3]);
            u[4 * g] = _mm512_castpd_ps(_mm512_unpacklo_pd(pd(t0), pd(t2)));
            u[4 * g + 1] = _mm512_castpd_ps(_mm512_unpackhi_pd(pd(t0), pd(t2)));
            u[4 * g + 2] = _mm512_castpd_ps(_mm512_unpacklo_pd(pd(t1), pd(t3)));
        }
        let mut c = [[zero; 3]; 4];
        for i in 0..3 {
            let p = _mm512_shuffle_f32x4::<0x44>(u[i], u[4 + i]);
            let q = _mm512_shuffle_f32x4::<0xEE>(u[i], u[4 + i]);
            let p2 = _mm512_shuffle_f32x4::<0x44>(u[8 + i], u[12 + i]);
            let q2 = _mm512_shuffle_f32x4::<0xEE>(u[8 + i], u[12 + i]);
            c[0][i] = _mm512_shuffle_f32x4::<0x88>(p, p2);
            c[1][i] = _mm512_shuffle_f32x4::<0xDD>(p, p2);
            c[2][i] = _mm512_shuffle_f32x4::<0x88>(q, q2);
            c[3][i] = _mm512_shuffle_f32x4::<0xDD>(q, q2);
        }
        c
    }
}

/// `v · (1 / |v|)` of 16-lane rows, zero where `|v|²` is 0 or not finite (as
/// the AVX2 kernel's, to about 1e-7 relative).
///
/// # Safety
/// AVX-512F and DQ.
#[inline(always)]
unsafe fn normalize16(v: [__m512; 3]) -> [__m512; 3] {
    // SAFETY: per the contract.
    unsafe {
        let len2 = _mm512_fmadd_ps(
            v[2],
            v[2],
            _mm512_fmadd_ps(v[1], v[1], _mm512_mul_ps(v[0], v[0])),
        );
        // 1/√x from the 14-bit estimate and one Newton step (relative error ≈ 1e-7):
        // the divider's 512-bit square root and division took a sixth of the time.
        let y = _mm512_rsqrt14_ps(len2);
        let hx = _mm512_mul_ps(len2, _mm512_set1_ps(0.5));
        let inv = _mm512_mul_ps(
            y,
            _mm512_fnmadd_ps(_mm512_mul_ps(hx, y), y, _mm512_set1_ps(1.5)),
        );
        let ok = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(len2, _mm512_setzero_ps())
            & _mm512_cmp_ps_mask::<_CMP_LT_OQ>(len2, _mm512_set1_ps(f32::INFINITY));
        [
            _mm512_maskz_mul_ps(ok, v[0], inv),
            _mm512_maskz_mul_ps(ok, v[1], inv),
            _mm512_maskz_mul_ps(ok, v[2], inv),
        ]
    }
}

/// The AVX2 kernel's block of 8 for 16 vertices in 512-bit registers: each blended matrix is one
/// register (one FMA per influence), the 16 are transposed to one vertex per lane,
/// and inputs and outputs convert between 16 records and rows with two-source
/// permutes instead of gathers.
///
/// # Safety
/// AVX-512F, BW and DQ; `base + 16` vertices in every given slice.
#[inline(always)]
unsafe fn block16<const K: usize>(base: usize, job: &mut Skin<'_, K>) {
    let (matrices, joints, weights) = (job.matrices, job.joints, job.weights);
    let (positions, normals, tangents) = (job.positions, job.normals, job.tangents);
    let out_positions = &mut *job.out_positions;
    let (out_normals, out_tangents) = (
        job.out_normals.as_deref_mut(),
        job.out_tangents.as_deref_mut(),
    );
    // The streams `PREFETCH_AHEAD` vertices on (see [`positions`]).
    let ahead = base + PREFETCH_AHEAD;
    prefetch::<false>(positions.as_ptr().wrapping_add(ahead).cast(), 16 * 12);
    prefetch::<false>(joints.as_ptr().wrapping_add(ahead).cast(), 16 * 2 * K);
    prefetch::<false>(weights.as_ptr().wrapping_add(ahead).cast(), 16 * 4 * K);
    prefetch::<true>(out_positions.as_ptr().wrapping_add(ahead).cast(), 16 * 12);
    if let (Some(i), Some(o)) = (normals, out_normals.as_deref()) {
        prefetch::<false>(i.as_ptr().wrapping_add(ahead).cast(), 16 * 12);
        prefetch::<true>(o.as_ptr().wrapping_add(ahead).cast(), 16 * 12);
    }
    if let (Some(i), Some(o)) = (tangents, out_tangents.as_deref()) {
        prefetch::<false>(i.as_ptr().wrapping_add(ahead).cast(), 16 * 16);
        prefetch::<true>(o.as_ptr().wrapping_add(ahead).cast(), 16 * 16);
    }
    // SAFETY: per the contract; every slice access below is checked.
    unsafe {
        let zero = _mm512_setzero_ps();
        // The block's 16·K joint indices checked 32 at a time (instead of a branch
        // per influence); with 65 536 matrices or more every index is in range.
        let joints = &joints[base..base + 16];
        let count = matrices.len();
        if let Some(limit) = index_limit(count)
            && any_at_or_above(joints.as_ptr().cast(), 16 * K, limit)
        {
            joint_out_of_range(count);
        }
        // Weights through an opaque pointer, addressed base + displacement (see
        // [`positions`]).
        let w = &*std::hint::black_box(weights[base..base + 16].as_ptr().cast::<[[f32; K]; 16]>());
        let mut m = [zero; 16];
        for ((m, j), w) in m.iter_mut().zip(joints).zip(w) {
            *m = blend512(matrices, j, w);
        }
        let [c0, c1, c2, c3] = transpose_columns(&m);
        let apply = |v: &[__m512; 3], add: [__m512; 3]| -> [__m512; 3] {
            let mut r = [zero; 3];
            for i in 0..3 {
                let x = _mm512_fmadd_ps(c2[i], v[2], add[i]);
                let x = _mm512_fmadd_ps(c1[i], v[1], x);
                r[i] = _mm512_fmadd_ps(c0[i], v[0], x);
            }
            r
        };
        let p = deinterleave3(floats3(&positions[base..base + 16]).as_ptr());
        let out = floats3_mut(&mut out_positions[base..base + 16]).as_mut_ptr();
        interleave3(&apply(&p, c3), out);
        if let (Some(i), Some(o)) = (normals, out_normals) {
            let n = deinterleave3(floats3(&i[base..base + 16]).as_ptr());
            let cross = |a: &[__m512; 3], b: &[__m512; 3]| -> [__m512; 3] {
                let mut r = [zero; 3];
                for (c, r) in r.iter_mut().enumerate() {
                    let (j, k) = ((c + 1) % 3, (c + 2) % 3);
                    *r = _mm512_fmsub_ps(a[j], b[k], _mm512_mul_ps(a[k], b[j]));
                }
                r
            };
            // cof(M) = (c1 × c2 | c2 × c0 | c0 × c1), det = c0 · (c1 × c2).
            let (k0, k1, k2) = (cross(&c1, &c2), cross(&c2, &c0), cross(&c0, &c1));
            let det = _mm512_fmadd_ps(
                c0[2],
                k0[2],
                _mm512_fmadd_ps(c0[1], k0[1], _mm512_mul_ps(c0[0], k0[0])),
            );
            let sign = _mm512_and_ps(det, _mm512_set1_ps(-0.0));
            let mut v = [zero; 3];
            for c in 0..3 {
                let r = _mm512_mul_ps(k0[c], n[0]);
                let r = _mm512_fmadd_ps(k1[c], n[1], r);
                v[c] = _mm512_xor_ps(_mm512_fmadd_ps(k2[c], n[2], r), sign);
            }
            let out = floats3_mut(&mut o[base..base + 16]).as_mut_ptr();
            interleave3(&normalize16(v), out);
        }
        if let (Some(i), Some(o)) = (tangents, out_tangents) {
            let t = deinterleave4(floats4(&i[base..base + 16]).as_ptr());
            let [x, y, z] = normalize16(apply(&[t[0], t[1], t[2]], [zero; 3]));
            let out = floats4_mut(&mut o[base..base + 16]).as_mut_ptr();
            interleave4(&[x, y, z, t[3]], out);
        }
    }
}

/// Blocks of 16 vertices ([`block16`]), then the rest by the AVX2 kernel.
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx2,fma")]
pub(super) fn frames<const K: usize>(job: &mut Skin<'_, K>) {
    let n = job.positions.len();
    let blocks = n / 16 * 16;
    for base in (0..blocks).step_by(16) {
        // SAFETY: AVX-512F, BW and DQ are enabled; `base + 16 <= n`, within every slice
        // (the caller checked their lengths).
        unsafe { block16::<K>(base, job) };
    }
    super::avx2::frames::<K>(&mut job.tail(blocks));
}
