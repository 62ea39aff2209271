//! The AVX2 + FMA dual-quaternion kernel: eight vertices a block, the arithmetic of
//! `skinning::dual_quaternion` made lane-wise (one vertex per lane).
//!
//! ```text
//!  per block of 8 vertices, influences k = 0..K:
//!   scale:  Σ_k w_k K_{j_k} per vertex (two 256-bit rows of the 9 floats: unsigned
//!           weights, so summed as loaded), then transposed to 9 rows
//!   rigid:  (real | dual) of influence k for the 8 vertices, transposed to 8 rows;
//!           pivot = the first influence with w ≠ 0 (a blend per row), s = sign(r · pivot),
//!           real += s w r, dual += s w d
//!   then:   (r, d) / |real| (a true square root and division), K renormalised when
//!           |Σ w − 1| > 1e-6; p' = r (K p) r̄ + t; n' = normalize(r (±cof(K) n) r̄);
//!           t' = normalize(r (K t) r̄); lanes with no usable blend keep their input
//! ```
//!
//! A block with a joint index outside the palette goes through the scalar per-vertex
//! step (its vertices keep their input, as there), found with one saturating compare of
//! the block's indices. The caller hands over only whole blocks, a palette that is not
//! empty and whose numbers are all finite (so that a zero weight times an unused joint
//! is zero, as the scalar kernel's skipping it is); everything else runs the scalar
//! kernel. The results match the scalar kernel's to rounding: the sums are fused
//! multiply-adds in the same order, normals and tangents are normalised with a
//! reciprocal square root estimate and a Newton step (about 1e-6 relative, zero below
//! `|v|² = f32::MIN_POSITIVE`).

use super::{
    apply, cofactor_times, indices_at_most, load3, load4, normalize8, store3, store4, transpose8,
};
// Relative paths (not `crate::skinning`), so that a benchmark harness outside the
// repository can include the skinning module by path.
use super::super::Skin;
use super::super::dual_quaternion::{JointDq, blend, write_vertex};
use super::super::x86::{floats3, floats3_mut, floats4, floats4_mut};
use std::arch::x86_64::*;

/// Floats per [`JointDq`]: real 0..4, dual 4..8, scale 8..17 (column-major), padding.
const STRIDE: usize = size_of::<JointDq>() / size_of::<f32>();
const _: () = assert!(
    std::mem::offset_of!(JointDq, real) == 0
        && std::mem::offset_of!(JointDq, dual) == 16
        && std::mem::offset_of!(JointDq, scale) == 32
        && size_of::<JointDq>() >= 68
        && size_of::<JointDq>().is_multiple_of(4)
);

/// Skins every vertex of `job` (whose vertex count is a multiple of 8) in blocks of 8.
///
/// # Safety
/// AVX2 and FMA must be available; `job.positions.len()` must be a multiple of 8 and
/// every slice of `job` hold exactly that many vertices; `job.matrices` must not be empty
/// and every number in it finite.
#[target_feature(enable = "avx2,fma")]
pub(in super::super) unsafe fn blocks<const K: usize>(job: &mut Skin<'_, K, JointDq>) {
    let n = job.positions.len();
    debug_assert!(n.is_multiple_of(8) && !job.matrices.is_empty());
    let count = job.matrices.len();
    // The largest index in range; `None` when every u16 is in range.
    let max = u16::try_from(count - 1).ok();
    let max_lanes = _mm256_set1_epi16(max.unwrap_or(u16::MAX) as i16);
    for base in (0..n).step_by(8) {
        let in_range = match max {
            // SAFETY: AVX2 is enabled.
            Some(max) => unsafe { indices_at_most(&job.joints[base..base + 8], max_lanes, max) },
            None => true,
        };
        if in_range {
            // SAFETY: AVX2 + FMA; `base + 8 <= n`; the indices are in range; the palette
            // is finite and not empty, per the contract.
            unsafe { block8::<K>(base, job) };
        } else {
            for v in base..base + 8 {
                let b = blend(job.matrices, &job.joints[v], &job.weights[v]);
                let inputs = (job.positions, job.normals, job.tangents);
                let outputs = (
                    &mut *job.out_positions,
                    job.out_normals.as_deref_mut(),
                    job.out_tangents.as_deref_mut(),
                );
                write_vertex(v, b, inputs, outputs);
            }
        }
    }
}

/// The weights of 8 vertices as `K` rows, weight `k` of vertex `l` in lane `l` of row `k`.
///
/// # Safety
/// AVX2 must be available; `w` holds 8 vertices.
#[inline(always)]
unsafe fn weight_rows<const K: usize>(w: &[[f32; K]]) -> [__m256; K] {
    let w = &w[..8];
    let flat = w.as_flattened();
    // SAFETY: AVX per the contract; every load is inside `flat`.
    unsafe {
        let mut rows = [_mm256_setzero_ps(); K];
        if K == 4 {
            rows.copy_from_slice(&load4(flat));
        } else if K == 1 {
            rows[0] = _mm256_loadu_ps(flat.as_ptr());
        } else if K == 8 {
            let mut r = [_mm256_setzero_ps(); 8];
            for (l, r) in r.iter_mut().enumerate() {
                *r = _mm256_loadu_ps(flat.as_ptr().add(8 * l));
            }
            rows.copy_from_slice(&transpose8(&r));
        } else {
            for (k, row) in rows.iter_mut().enumerate() {
                *row = _mm256_setr_ps(
                    w[0][k], w[1][k], w[2][k], w[3][k], w[4][k], w[5][k], w[6][k], w[7][k],
                );
            }
        }
        rows
    }
}

// No closures around intrinsics below: a closure does not get the kernel's target
// features, and one that LLVM leaves out of line calls each intrinsic (it measured 2-3×
// slower where that happened).

/// `a × b` of rows (one vector per lane).
#[inline(always)]
unsafe fn cross8(a: &[__m256; 3], b: &[__m256; 3]) -> [__m256; 3] {
    // SAFETY: FMA per the caller's contract.
    unsafe {
        let mut r = [_mm256_setzero_ps(); 3];
        for (i, r) in r.iter_mut().enumerate() {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            *r = _mm256_fmsub_ps(a[j], b[k], _mm256_mul_ps(a[k], b[j]));
        }
        r
    }
}

/// `q v q̄` for unit quaternions `q` (rows x, y, z, w): `v + w t + u × t`, `t = 2 u × v`.
#[inline(always)]
unsafe fn rotate8(q: &[__m256; 4], v: &[__m256; 3]) -> [__m256; 3] {
    // SAFETY: FMA per the caller's contract.
    unsafe {
        let u = [q[0], q[1], q[2]];
        let two = _mm256_set1_ps(2.0);
        let mut t = cross8(&u, v);
        for t in &mut t {
            *t = _mm256_mul_ps(*t, two);
        }
        let ut = cross8(&u, &t);
        let mut r = [_mm256_setzero_ps(); 3];
        for (i, r) in r.iter_mut().enumerate() {
            *r = _mm256_add_ps(_mm256_fmadd_ps(q[3], t[i], v[i]), ut[i]);
        }
        r
    }
}

/// `2 (d r̄).xyz = 2 (d.xyz r.w − r.xyz d.w + r.xyz × d.xyz)`.
#[inline(always)]
unsafe fn translation8(r: &[__m256; 4], d: &[__m256; 4]) -> [__m256; 3] {
    // SAFETY: FMA per the caller's contract.
    unsafe {
        let (rv, dv) = ([r[0], r[1], r[2]], [d[0], d[1], d[2]]);
        let c = cross8(&rv, &dv);
        let two = _mm256_set1_ps(2.0);
        let mut t = [_mm256_setzero_ps(); 3];
        for (i, t) in t.iter_mut().enumerate() {
            let x = _mm256_fnmadd_ps(rv[i], d[3], _mm256_mul_ps(dv[i], r[3]));
            *t = _mm256_mul_ps(_mm256_add_ps(x, c[i]), two);
        }
        t
    }
}

/// Skins vertices `base..base + 8` of `job`.
///
/// # Safety
/// AVX2 + FMA must be available, `base + 8` at most the job's vertex count, every joint
/// index of those vertices inside `job.matrices`, and every number there finite.
#[inline(always)]
unsafe fn block8<const K: usize>(base: usize, job: &mut Skin<'_, K, JointDq>) {
    let palette = job.matrices.as_ptr().cast::<f32>();
    let joints = &job.joints[base..base + 8];
    let weights = &job.weights[base..base + 8];
    // SAFETY: AVX2 + FMA per the contract; every palette read is inside joint
    // `joints[l][k]`'s JointDq (floats 0..17 of its STRIDE), which is in range.
    unsafe {
        let at = |l: usize, k: usize| palette.add(STRIDE * usize::from(joints[l][k]));
        let zero = _mm256_setzero_ps();
        // Scale and shear, linearly: Σ w K per vertex, floats 0..8 and 8 of K.
        let mut s8 = [zero; 8];
        let mut s1 = [0.0f32; 8];
        for l in 0..8 {
            let (mut a, mut b) = (zero, _mm_setzero_ps());
            for (k, &w) in weights[l].iter().enumerate() {
                let p = at(l, k);
                a = _mm256_fmadd_ps(_mm256_loadu_ps(p.add(8)), _mm256_set1_ps(w), a);
                b = _mm_fmadd_ss(_mm_load_ss(p.add(16)), _mm_set_ss(w), b);
            }
            s8[l] = a;
            s1[l] = _mm_cvtss_f32(b);
        }
        let s8 = transpose8(&s8);
        let w = weight_rows::<K>(weights);
        // The rigid part: signed by the pivot's hemisphere.
        let (mut real, mut dual) = ([zero; 4], [zero; 4]);
        let (mut pivot, mut have) = ([zero; 4], zero);
        let mut sum = zero;
        for (k, &wk) in w.iter().enumerate() {
            let mut rd = [zero; 8];
            for (l, rd) in rd.iter_mut().enumerate() {
                *rd = _mm256_loadu_ps(at(l, k));
            }
            let rd = transpose8(&rd);
            let nonzero = _mm256_cmp_ps::<_CMP_NEQ_UQ>(wk, zero);
            if k == 0 {
                pivot = [rd[0], rd[1], rd[2], rd[3]];
                have = nonzero;
            } else {
                let new = _mm256_andnot_ps(have, nonzero);
                for i in 0..4 {
                    pivot[i] = _mm256_blendv_ps(pivot[i], rd[i], new);
                }
                have = _mm256_or_ps(have, nonzero);
            }
            let dot = _mm256_fmadd_ps(
                rd[3],
                pivot[3],
                _mm256_fmadd_ps(
                    rd[2],
                    pivot[2],
                    _mm256_fmadd_ps(rd[1], pivot[1], _mm256_mul_ps(rd[0], pivot[0])),
                ),
            );
            let flip = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(dot, zero), _mm256_set1_ps(-0.0));
            let signed = _mm256_xor_ps(wk, flip);
            for i in 0..4 {
                real[i] = _mm256_fmadd_ps(rd[i], signed, real[i]);
                dual[i] = _mm256_fmadd_ps(rd[4 + i], signed, dual[i]);
            }
            sum = _mm256_add_ps(sum, wk);
        }
        // Usable lanes: Σ w > 0 and finite, |real| > 0 and finite.
        let inf = _mm256_set1_ps(f32::INFINITY);
        let len2 = _mm256_fmadd_ps(
            real[3],
            real[3],
            _mm256_fmadd_ps(
                real[2],
                real[2],
                _mm256_fmadd_ps(real[1], real[1], _mm256_mul_ps(real[0], real[0])),
            ),
        );
        let len = _mm256_sqrt_ps(len2);
        let ok = _mm256_and_ps(
            _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GT_OQ>(sum, zero),
                _mm256_cmp_ps::<_CMP_LT_OQ>(sum, inf),
            ),
            _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GT_OQ>(len, zero),
                _mm256_cmp_ps::<_CMP_LT_OQ>(len, inf),
            ),
        );
        let inv = _mm256_div_ps(_mm256_set1_ps(1.0), len);
        let (mut r, mut d) = ([zero; 4], [zero; 4]);
        for i in 0..4 {
            r[i] = _mm256_mul_ps(real[i], inv);
            d[i] = _mm256_mul_ps(dual[i], inv);
        }
        // K renormalised where the weights do not sum to 1 (within 1e-6).
        let one = _mm256_set1_ps(1.0);
        let off = _mm256_andnot_ps(_mm256_set1_ps(-0.0), _mm256_sub_ps(sum, one));
        let factor = _mm256_blendv_ps(
            one,
            _mm256_div_ps(one, sum),
            _mm256_cmp_ps::<_CMP_GT_OQ>(off, _mm256_set1_ps(1e-6)),
        );
        let s9 = _mm256_loadu_ps(s1.as_ptr());
        // Columns of K: (s0 s1 s2), (s3 s4 s5), (s6 s7 s9).
        let mut kc = [
            [s8[0], s8[1], s8[2]],
            [s8[3], s8[4], s8[5]],
            [s8[6], s8[7], s9],
        ];
        for x in kc.as_flattened_mut() {
            *x = _mm256_mul_ps(*x, factor);
        }

        let p = load3(floats3(&job.positions[base..base + 8]));
        let mut out = rotate8(&r, &apply(&kc, &p, None));
        let t = translation8(&r, &d);
        for i in 0..3 {
            // Lanes with no usable blend keep their input.
            out[i] = _mm256_blendv_ps(p[i], _mm256_add_ps(out[i], t[i]), ok);
        }
        store3(&out, floats3_mut(&mut job.out_positions[base..base + 8]));
        if let (Some(i), Some(o)) = (job.normals, job.out_normals.as_deref_mut()) {
            let n = load3(floats3(&i[base..base + 8]));
            let mut out = normalize8(rotate8(&r, &cofactor_times(&kc, &n)));
            for c in 0..3 {
                out[c] = _mm256_blendv_ps(n[c], out[c], ok);
            }
            store3(&out, floats3_mut(&mut o[base..base + 8]));
        }
        if let (Some(i), Some(o)) = (job.tangents, job.out_tangents.as_deref_mut()) {
            let t = load4(floats4(&i[base..base + 8]));
            let moved = normalize8(rotate8(&r, &apply(&kc, &[t[0], t[1], t[2]], None)));
            let mut out = t;
            for c in 0..3 {
                out[c] = _mm256_blendv_ps(t[c], moved[c], ok);
            }
            store4(&out, floats4_mut(&mut o[base..base + 8]));
        }
    }
}
