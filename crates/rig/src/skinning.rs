//! CPU reference skinning: linear blend skinning with any number of influences per vertex.
//! It is the oracle the GPU path is tested against.
//!
//! `skinned = Σ_k w_k · joint_matrix[j_k] · p`, with `joint_matrix[j] = model[joint j] ·
//! inverse_bind[j]` (see [`joint_matrices`]); weights that do not sum to 1 are renormalised;
//! normals use the inverse-transpose of the blended matrix.

use glam::{Mat3, Mat4, Vec3, Vec4};

/// Per-vertex joint influences, `per_vertex` slots per vertex (4 per JOINTS_n set).
/// Slot `k` of vertex `v` is at `v * per_vertex + k`. Joint indices index the skin's
/// joint list (not the skeleton).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Influences {
    /// Slots per vertex (a multiple of 4 for glTF data, but any count works).
    pub per_vertex: usize,
    /// Skin-joint index per slot.
    pub joints: Vec<u16>,
    /// Weight per slot (zero for an unused slot).
    pub weights: Vec<f32>,
}

impl Influences {
    /// Number of vertices described.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.joints.len().checked_div(self.per_vertex).unwrap_or(0)
    }

    /// Largest number of non-zero weights on any vertex.
    #[must_use]
    pub fn max_used(&self) -> usize {
        if self.per_vertex == 0 {
            return 0;
        }
        self.weights
            .chunks(self.per_vertex)
            .map(|w| w.iter().filter(|&&x| x != 0.0).count())
            .max()
            .unwrap_or(0)
    }
}

/// Skinning matrices `model[joint j] · inverse_bind[j]` for one skin. `skin_joints[j]` is
/// the skeleton joint of skin joint `j`; `model` holds model-space joint transforms.
///
/// # Panics
/// When the slices disagree in length or a joint index is out of range.
pub fn joint_matrices(
    model: &[Mat4],
    skin_joints: &[crate::JointIndex],
    inverse_bind: &[Mat4],
    out: &mut [Mat4],
) {
    assert!(skin_joints.len() == inverse_bind.len() && out.len() >= skin_joints.len());
    for ((o, j), ib) in out.iter_mut().zip(skin_joints).zip(inverse_bind) {
        *o = model[j.get()] * *ib;
    }
}

/// Blended matrix of one vertex, renormalised; `None` when all weights are zero.
#[inline]
fn blended(matrices: &[Mat4], joints: &[u16], weights: &[f32]) -> Option<Mat4> {
    let mut sum = 0.0;
    let mut m = Mat4::ZERO;
    for (&j, &w) in joints.iter().zip(weights) {
        if w != 0.0 {
            let jm = matrices.get(j as usize)?;
            m += *jm * w;
            sum += w;
        }
    }
    if sum <= 0.0 || !sum.is_finite() {
        return None;
    }
    if (sum - 1.0).abs() > 1e-6 {
        m *= 1.0 / sum;
    }
    Some(m)
}

/// Skins positions (and optionally normals and tangents) with linear blend skinning.
/// A vertex whose weights are all zero, or that names a joint outside `matrices`, keeps
/// its input. Outputs are in the space of the joint matrices (model space for glTF).
///
/// # Panics
/// When output slices are shorter than the inputs or `influences` covers fewer vertices.
#[allow(clippy::too_many_arguments)] // the signature is shared with callers
pub fn skin(
    matrices: &[Mat4],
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
    for v in 0..positions.len() {
        let range = v * k..(v + 1) * k;
        let m = blended(
            matrices,
            &influences.joints[range.clone()],
            &influences.weights[range],
        );
        let Some(m) = m else {
            out_positions[v] = positions[v];
            if let (Some(n), Some(o)) = (normals, out_normals.as_deref_mut()) {
                o[v] = n[v];
            }
            if let (Some(t), Some(o)) = (tangents, out_tangents.as_deref_mut()) {
                o[v] = t[v];
            }
            continue;
        };
        out_positions[v] = m.transform_point3(positions[v]);
        let linear = Mat3::from_mat4(m);
        if let (Some(n), Some(o)) = (normals, out_normals.as_deref_mut()) {
            let nm = linear.inverse().transpose();
            o[v] = (nm * n[v]).normalize_or_zero();
        }
        if let (Some(t), Some(o)) = (tangents, out_tangents.as_deref_mut()) {
            let d = (linear * t[v].truncate()).normalize_or_zero();
            o[v] = d.extend(t[v].w);
        }
    }
}

/// Positions-only skinning with exactly `K` influences per vertex — the hot path the
/// benchmarks measure. Weights are used as given (assumed to sum to 1). Uses an AVX-512
/// (up to 8 influences) or AVX2 + FMA kernel when the CPU has one (the same sums, with
/// fused multiply-adds and four influences summed pairwise).
///
/// # Panics
/// When the slices are too short or a joint index is outside `matrices`.
pub fn skin_positions_fixed<const K: usize>(
    matrices: &[Mat4],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    out: &mut [Vec3],
) {
    let n = positions.len();
    assert!(joints.len() >= n && weights.len() >= n && out.len() >= n);
    #[cfg(target_arch = "x86_64")]
    {
        type Kernel<const K: usize> =
            unsafe fn(&[Mat4], &[[u16; K]], &[[f32; K]], &[Vec3], &mut [Vec3]);
        let kernel: Option<Kernel<K>> = if K <= 8
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512bw")
        {
            Some(fast::positions_avx512::<K>)
        } else if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            Some(fast::positions::<K>)
        } else {
            None
        };
        if let Some(kernel) = kernel {
            // SAFETY: the CPU supports the features the kernel is compiled for.
            fast::with_aligned_palette(matrices, |m| unsafe {
                kernel(m, joints, weights, positions, out);
            });
            return;
        }
    }
    for v in 0..n {
        let p = positions[v].extend(1.0);
        let mut acc = Vec4::ZERO;
        for k in 0..K {
            let m = &matrices[joints[v][k] as usize];
            acc += (*m * p) * weights[v][k];
        }
        out[v] = acc.truncate();
    }
}

/// Skinning with exactly `K` influences per vertex and optional normals and tangents:
/// the blended matrix `M = Σ w_k · matrices[j_k]` (weights used as given) moves
/// positions (`M · p`), tangents (`normalize(M₃ₓ₃ · t.xyz)`, `w` kept) and normals
/// (`normalize(cof(M₃ₓ₃) · n)`: the cofactor matrix is `det · M⁻ᵀ`, so this is the
/// inverse-transpose rule, with the sign of the determinant applied). A normal or
/// tangent that vanishes comes out zero. Outputs are in the space of the matrices.
///
/// # Panics
/// When a slice is too short, a normal (tangent) input is given without its output or
/// the other way round, or a joint index is outside `matrices`.
#[allow(clippy::too_many_arguments)] // inputs and outputs, as in `skin`
pub fn skin_fixed<const K: usize>(
    matrices: &[Mat4],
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
    #[cfg(target_arch = "x86_64")]
    {
        let kernel: Option<unsafe fn(&mut fast::Skin<'_, K>)> =
            if std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512bw")
                && std::is_x86_feature_detected!("avx512dq")
            {
                Some(fast::full512::<K>)
            } else if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
            {
                Some(fast::full::<K>)
            } else {
                None
            };
        if let Some(kernel) = kernel {
            fast::with_aligned_palette(matrices, |matrices| {
                let mut job = fast::Skin {
                    matrices,
                    joints,
                    weights,
                    positions,
                    normals,
                    tangents,
                    out_positions,
                    out_normals,
                    out_tangents,
                };
                // SAFETY: the CPU supports the features the kernel is compiled for.
                unsafe { kernel(&mut job) };
            });
            return;
        }
    }
    for v in 0..n {
        let mut m = Mat4::ZERO;
        for k in 0..K {
            m += matrices[joints[v][k] as usize] * weights[v][k];
        }
        out_positions[v] = m.transform_point3(positions[v]);
        let (c0, c1, c2) = (
            m.x_axis.truncate(),
            m.y_axis.truncate(),
            m.z_axis.truncate(),
        );
        if let (Some(i), Some(o)) = (normals, out_normals.as_deref_mut()) {
            let cof = Mat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1));
            let sign = if c0.dot(c1.cross(c2)) < 0.0 {
                -1.0
            } else {
                1.0
            };
            o[v] = (cof * i[v] * sign).normalize_or_zero();
        }
        if let (Some(i), Some(o)) = (tangents, out_tangents.as_deref_mut()) {
            let t = Mat3::from_cols(c0, c1, c2) * i[v].truncate();
            o[v] = t.normalize_or_zero().extend(i[v].w);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod fast {
    //! AVX2 + FMA skinning. A column-major matrix is two 256-bit halves, `(c0 | c1)` and
    //! `(c2 | c3)`, so `M · p = lo + hi` of `(c0 | c1) ⊙ (px | py) + (c2 | c3) ⊙ (pz | 1)`.
    use glam::{Mat4, Vec3, Vec3A, Vec4};
    use std::arch::x86_64::*;

    /// A matrix on a cache line of its own, so that loading it never splits a line.
    #[derive(Clone, Copy)]
    #[repr(C, align(64))]
    struct Line(Mat4);

    /// Palettes up to this many matrices are copied to cache-line-aligned storage.
    const ALIGNED_PALETTE: usize = 256;

    /// Runs `f` on `matrices` copied to 64-byte-aligned storage on the stack (unless
    /// they are aligned already or too many): `glam::Mat4` is only 16-byte aligned, and
    /// a kernel that loads a matrix per influence runs about a fifth slower when every
    /// load straddles two cache lines.
    pub(super) fn with_aligned_palette<R>(matrices: &[Mat4], f: impl FnOnce(&[Mat4]) -> R) -> R {
        if matrices.as_ptr().align_offset(64) == 0 || matrices.len() > ALIGNED_PALETTE {
            return f(matrices);
        }
        let mut palette = [Line(Mat4::ZERO); ALIGNED_PALETTE];
        for (p, m) in palette.iter_mut().zip(matrices) {
            p.0 = *m;
        }
        const { assert!(size_of::<Line>() == size_of::<Mat4>()) };
        // SAFETY: `Line` is `repr(C)` around one `Mat4` and has its size (checked
        // above), so the first `matrices.len()` lines are that many `Mat4`s.
        let aligned =
            unsafe { std::slice::from_raw_parts(palette.as_ptr().cast::<Mat4>(), matrices.len()) };
        f(aligned)
    }

    /// The two halves of a matrix.
    ///
    /// # Safety
    /// AVX must be available.
    #[inline(always)]
    unsafe fn halves(m: &Mat4) -> (__m256, __m256) {
        let a: &[f32; 16] = m.as_ref();
        // SAFETY: `a` holds 16 floats; AVX per the contract.
        unsafe {
            (
                _mm256_loadu_ps(a.as_ptr()),
                _mm256_loadu_ps(a.as_ptr().add(8)),
            )
        }
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn positions<const K: usize>(
        matrices: &[Mat4],
        joints: &[[u16; K]],
        weights: &[[f32; K]],
        positions: &[Vec3],
        out: &mut [Vec3],
    ) {
        let n = positions.len();
        for (((o, p), j), w) in out[..n]
            .iter_mut()
            .zip(positions)
            .zip(&joints[..n])
            .zip(&weights[..n])
        {
            let pxy = _mm256_set_m128(_mm_set1_ps(p.y), _mm_set1_ps(p.x));
            let pz1 = _mm256_set_m128(_mm_set1_ps(1.0), _mm_set1_ps(p.z));
            let mut acc = _mm256_setzero_ps();
            for k in 0..K {
                // SAFETY: AVX2 + FMA are enabled for this function.
                let (c01, c23) = unsafe { halves(&matrices[j[k] as usize]) };
                let s = _mm256_fmadd_ps(c01, pxy, _mm256_mul_ps(c23, pz1));
                acc = _mm256_fmadd_ps(s, _mm256_set1_ps(w[k]), acc);
            }
            let r = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps::<1>(acc));
            *o = Vec3::from(Vec3A::from(r));
        }
    }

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
    /// for writing) was 30 % faster on a cold mesh and within noise on a warm one.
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

    #[cold]
    #[inline(never)]
    fn joint_out_of_range(count: usize) -> ! {
        panic!("a joint index is out of range of the {count} skinning matrices")
    }

    /// AVX-512 (F and BW): a whole matrix is one register, so blending `K`
    /// matrices is `K` FMAs; `M · p` is one multiply by `(px×4 | py×4 | pz×4 | 1×4)` and
    /// a sum of the four column quarters. Vertices go four at a time: one masked load
    /// brings their 12 position floats, one compare checks their `4·K` joint indices
    /// (instead of a branch per influence), the four sums are reduced together (two
    /// shuffle-and-add levels instead of four horizontal sums) and one masked store
    /// writes 12 floats.
    #[target_feature(enable = "avx512f,avx512bw")]
    pub(super) fn positions_avx512<const K: usize>(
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

    /// Three 8-lane rows `(x, y, z)` to 8 vectors `(x, y, z, 0)`, one per lane.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn to_lanes(v: [__m256; 3]) -> [__m128; 8] {
        let w = _mm256_setzero_ps();
        let t0 = _mm256_unpacklo_ps(v[0], v[1]);
        let t1 = _mm256_unpackhi_ps(v[0], v[1]);
        let t2 = _mm256_unpacklo_ps(v[2], w);
        let t3 = _mm256_unpackhi_ps(v[2], w);
        let v04 = _mm256_shuffle_ps::<0x44>(t0, t2);
        let v15 = _mm256_shuffle_ps::<0xEE>(t0, t2);
        let v26 = _mm256_shuffle_ps::<0x44>(t1, t3);
        let v37 = _mm256_shuffle_ps::<0xEE>(t1, t3);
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

    /// Components `0..3` of 8 consecutive `N`-float records starting at `base`, as
    /// three 8-lane rows.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn gather3<const N: i32>(records: &[f32], base: usize) -> [__m256; 3] {
        let n = N as usize;
        let block = &records[base * n..(base + 8) * n];
        let idx = _mm256_mullo_epi32(
            _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0),
            _mm256_set1_epi32(N),
        );
        let p = block.as_ptr();
        // SAFETY: the largest index is 7 · N + 2 < 8 · N = block.len() (N ≥ 3).
        unsafe {
            [
                _mm256_i32gather_ps::<4>(p, idx),
                _mm256_i32gather_ps::<4>(p.add(1), idx),
                _mm256_i32gather_ps::<4>(p.add(2), idx),
            ]
        }
    }

    /// `v · (1 / |v|)` of 8-lane rows (as glam's `normalize_or_zero`), zero where
    /// `|v|²` is 0 or not finite.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn normalize8(v: [__m256; 3]) -> [__m256; 3] {
        let len2 = _mm256_fmadd_ps(
            v[2],
            v[2],
            _mm256_fmadd_ps(v[1], v[1], _mm256_mul_ps(v[0], v[0])),
        );
        let inv = _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_sqrt_ps(len2));
        let ok = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(len2, _mm256_setzero_ps()),
            _mm256_cmp_ps::<_CMP_LT_OQ>(len2, _mm256_set1_ps(f32::INFINITY)),
        );
        v.map(|c| _mm256_and_ps(_mm256_mul_ps(c, inv), ok))
    }

    /// One frames skinning job: the palette, the influences, the inputs and their outputs
    /// (normals and tangents each optional, with their output). Lengths are checked by
    /// [`super::skin_fixed`].
    pub(super) struct Skin<'a, const K: usize> {
        pub matrices: &'a [Mat4],
        pub joints: &'a [[u16; K]],
        pub weights: &'a [[f32; K]],
        pub positions: &'a [Vec3],
        pub normals: Option<&'a [Vec3]>,
        pub tangents: Option<&'a [Vec4]>,
        pub out_positions: &'a mut [Vec3],
        pub out_normals: Option<&'a mut [Vec3]>,
        pub out_tangents: Option<&'a mut [Vec4]>,
    }

    impl<const K: usize> Skin<'_, K> {
        /// The same job for vertices `from..` (reborrowed).
        fn tail(&mut self, from: usize) -> Skin<'_, K> {
            Skin {
                matrices: self.matrices,
                joints: &self.joints[from..],
                weights: &self.weights[from..],
                positions: &self.positions[from..],
                normals: self.normals.map(|x| &x[from..]),
                tangents: self.tangents.map(|x| &x[from..]),
                out_positions: &mut self.out_positions[from..],
                out_normals: self.out_normals.as_deref_mut().map(|x| &mut x[from..]),
                out_tangents: self.out_tangents.as_deref_mut().map(|x| &mut x[from..]),
            }
        }
    }

    /// Skins vertices `base..base + 8` with their blended matrices transposed to one
    /// vertex per 256-bit lane: the cofactor normals, tangents and positions are then
    /// plain lane-wise arithmetic, with no horizontal operations.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn block8<const K: usize>(base: usize, job: &mut Skin<'_, K>) {
        let (matrices, joints, weights) = (job.matrices, job.joints, job.weights);
        let (positions, normals, tangents) = (job.positions, job.normals, job.tangents);
        let out_positions = &mut *job.out_positions;
        let (out_normals, out_tangents) = (
            job.out_normals.as_deref_mut(),
            job.out_tangents.as_deref_mut(),
        );
        let zero = _mm256_setzero_ps();
        let (mut lo, mut hi) = ([zero; 8], [zero; 8]);
        for l in 0..8 {
            let v = base + l;
            let (mut a01, mut a23) = (zero, zero);
            for k in 0..K {
                // SAFETY: AVX2 + FMA are enabled for this function.
                let (c01, c23) = unsafe { halves(&matrices[joints[v][k] as usize]) };
                let w = _mm256_set1_ps(weights[v][k]);
                a01 = _mm256_fmadd_ps(c01, w, a01);
                a23 = _mm256_fmadd_ps(c23, w, a23);
            }
            (lo[l], hi[l]) = (a01, a23);
        }
        // Rows: c0 xyzw, c1 xyzw (lo); c2 xyzw, c3 xyzw (hi); one vertex per lane.
        let lo = transpose8(&lo);
        let hi = transpose8(&hi);
        let c0 = [lo[0], lo[1], lo[2]];
        let c1 = [lo[4], lo[5], lo[6]];
        let c2 = [hi[0], hi[1], hi[2]];
        let c3 = [hi[4], hi[5], hi[6]];
        // M₃ₓ₃ · v (+ c3 for points).
        let apply = |v: &[__m256; 3], c3: [__m256; 3]| -> [__m256; 3] {
            std::array::from_fn(|i| {
                let r = _mm256_fmadd_ps(c2[i], v[2], c3[i]);
                let r = _mm256_fmadd_ps(c1[i], v[1], r);
                _mm256_fmadd_ps(c0[i], v[0], r)
            })
        };
        let p = gather3::<3>(floats3(positions), base);
        store3(out_positions, base, to_lanes(apply(&p, c3)));
        if let (Some(i), Some(out)) = (normals, out_normals) {
            let n = gather3::<3>(floats3(i), base);
            let cross = |a: &[__m256; 3], b: &[__m256; 3]| -> [__m256; 3] {
                std::array::from_fn(|c| {
                    let (j, k) = ((c + 1) % 3, (c + 2) % 3);
                    _mm256_fmsub_ps(a[j], b[k], _mm256_mul_ps(a[k], b[j]))
                })
            };
            // cof(M) = (c1 × c2 | c2 × c0 | c0 × c1), det = c0 · (c1 × c2).
            let (k0, k1, k2) = (cross(&c1, &c2), cross(&c2, &c0), cross(&c0, &c1));
            let det = _mm256_fmadd_ps(
                c0[2],
                k0[2],
                _mm256_fmadd_ps(c0[1], k0[1], _mm256_mul_ps(c0[0], k0[0])),
            );
            let sign = _mm256_and_ps(det, _mm256_set1_ps(-0.0));
            let m: [__m256; 3] = std::array::from_fn(|c| {
                let r = _mm256_mul_ps(k0[c], n[0]);
                let r = _mm256_fmadd_ps(k1[c], n[1], r);
                _mm256_xor_ps(_mm256_fmadd_ps(k2[c], n[2], r), sign)
            });
            store3(out, base, to_lanes(normalize8(m)));
        }
        if let (Some(i), Some(out)) = (tangents, out_tangents) {
            let t = gather3::<4>(floats4(i), base);
            let o = to_lanes(normalize8(apply(&t, [zero; 3])));
            for ((out, o), t) in out[base..base + 8]
                .iter_mut()
                .zip(o)
                .zip(&i[base..base + 8])
            {
                *out = Vec3::from(Vec3A::from(o)).extend(t.w);
            }
        }
    }

    /// Stores 8 results as vertices `base..base + 8` of `out`: the first 7 as 16
    /// bytes each (the 4th float lands on the next vertex's `x`, stored right after),
    /// the last as 12.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn store3(out: &mut [Vec3], base: usize, v: [__m128; 8]) {
        let out = &mut out[base..base + 8];
        for (l, v) in v.into_iter().enumerate() {
            if l < 7 {
                // SAFETY: vertices l and l + 1 are in `out`, so the 16 bytes from vertex
                // l are too; vertex l + 1 is stored after this one.
                unsafe { _mm_storeu_ps(out.as_mut_ptr().add(l).cast::<f32>(), v) };
            } else {
                out[l] = Vec3::from(Vec3A::from(v));
            }
        }
    }

    /// The floats of a `Vec3` slice.
    fn floats3(v: &[Vec3]) -> &[f32] {
        // SAFETY: `Vec3` is `#[repr(C)]` of three `f32`s with no padding.
        unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<f32>(), v.len() * 3) }
    }

    /// The floats of a mutable `Vec3` slice.
    fn floats3_mut(v: &mut [Vec3]) -> &mut [f32] {
        // SAFETY: `Vec3` is `#[repr(C)]` of three `f32`s with no padding.
        unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<f32>(), v.len() * 3) }
    }

    /// The floats of a mutable `Vec4` slice.
    fn floats4_mut(v: &mut [Vec4]) -> &mut [f32] {
        // SAFETY: `Vec4` is four `f32`s (16 bytes, no padding).
        unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<f32>(), v.len() * 4) }
    }

    /// The floats of a `Vec4` slice.
    fn floats4(v: &[Vec4]) -> &[f32] {
        // SAFETY: `Vec4` is four `f32`s (16 bytes, no padding).
        unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<f32>(), v.len() * 4) }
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
    /// [`normalize8`], to about 1e-7 relative).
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

    /// [`block8`] for 16 vertices in 512-bit registers: each blended matrix is one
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
        // The streams `PREFETCH_AHEAD` vertices on (see `positions_avx512`).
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
            // `positions_avx512`).
            let w =
                &*std::hint::black_box(weights[base..base + 16].as_ptr().cast::<[[f32; K]; 16]>());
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

    /// Blocks of 16 vertices ([`block16`]), then the rest by [`full`].
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx2,fma")]
    pub(super) fn full512<const K: usize>(job: &mut Skin<'_, K>) {
        let n = job.positions.len();
        let blocks = n / 16 * 16;
        for base in (0..blocks).step_by(16) {
            // SAFETY: AVX-512F, BW and DQ are enabled; `base + 16 <= n`, within every slice
            // (the caller checked their lengths).
            unsafe { block16::<K>(base, job) };
        }
        full::<K>(&mut job.tail(blocks));
    }

    /// Blocks of 8 vertices ([`block8`]), then the rest one by one ([`each`]).
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn full<const K: usize>(job: &mut Skin<'_, K>) {
        let n = job.positions.len();
        let blocks = n / 8 * 8;
        for base in (0..blocks).step_by(8) {
            block8::<K>(base, job);
        }
        each::<K>(blocks..n, job);
    }

    /// One vertex at a time, for `range`.
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn each<const K: usize>(range: std::ops::Range<usize>, job: &mut Skin<'_, K>) {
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
}

/// Applies morph targets: `out = base + Σ_i weight_i · delta_i`. Targets shorter than
/// `base` are ignored past their end.
pub fn apply_morph(base: &[Vec3], deltas: &[&[Vec3]], weights: &[f32], out: &mut [Vec3]) {
    out[..base.len()].copy_from_slice(base);
    for (delta, &w) in deltas.iter().zip(weights) {
        if w == 0.0 {
            continue;
        }
        for (o, d) in out.iter_mut().zip(delta.iter()) {
            *o += *d * w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    fn rng(state: &mut u64) -> f32 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 40) as f32) / ((1u64 << 24) as f32)
    }

    /// Random affine matrices: rotations, translations, non-uniform scales, some mirrored.
    fn matrices(s: &mut u64) -> Vec<Mat4> {
        (0..16)
            .map(|i| {
                let axis = Vec3::new(rng(s) - 0.5, rng(s) - 0.5, rng(s) - 0.5).normalize();
                let mut scale = Vec3::new(0.5 + rng(s), 0.5 + rng(s), 0.5 + rng(s));
                if i % 5 == 0 {
                    scale.x = -scale.x;
                }
                Mat4::from_scale_rotation_translation(
                    scale,
                    Quat::from_axis_angle(axis, rng(s) * 6.0),
                    Vec3::new(rng(s), rng(s), rng(s)) * 4.0 - 2.0,
                )
            })
            .collect()
    }

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).abs().max_element() <= tol
    }

    /// Unit normals and tangents (bitangent sign `w`) for `n` vertices.
    fn frames(s: &mut u64, n: usize, w: f32) -> (Vec<Vec3>, Vec<Vec4>) {
        let normals: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(rng(s) - 0.5, rng(s) - 0.5, rng(s) - 0.5).normalize())
            .collect();
        let tangents = normals
            .iter()
            .map(|n| n.any_orthonormal_vector().extend(w))
            .collect();
        (normals, tangents)
    }

    /// Matrices, joints, weights and positions: what every skinning call reads.
    type Inputs<'a, const K: usize> = (&'a [Mat4], &'a [[u16; K]], &'a [[f32; K]], &'a [Vec3]);

    /// `skin_fixed` with normals and tangents, its inputs and outputs grouped.
    fn skin_pnt<const K: usize>(
        (mats, joints, weights, positions): Inputs<'_, K>,
        (normals, tangents): (&[Vec3], &[Vec4]),
        (p, n, t): (&mut [Vec3], &mut [Vec3], &mut [Vec4]),
    ) {
        skin_fixed::<K>(
            mats,
            joints,
            weights,
            positions,
            Some(normals),
            Some(tangents),
            p,
            Some(n),
            Some(t),
        );
    }

    /// Skinned positions, normals and tangents against the reference's: positions to
    /// 2e-5, normals to 1e-3 where the reference normal is well conditioned (blends of
    /// mirrored and plain matrices can be near-singular), tangents to 1e-4 with sign `w`.
    fn assert_frames(
        label: &str,
        got: (&[Vec3], &[Vec3], &[Vec4]),
        want: (&[Vec3], &[Vec3], &[Vec4]),
        w: f32,
    ) {
        for v in 0..want.0.len() {
            assert!(close(got.0[v], want.0[v], 2e-5), "{label} position {v}");
            if want.1[v].length() > 0.5 {
                assert!(
                    close(got.1[v], want.1[v], 1e-3),
                    "{label} normal {v}: {} vs {}",
                    got.1[v],
                    want.1[v]
                );
            }
            assert!(
                close(got.2[v].truncate(), want.2[v].truncate(), 1e-4),
                "{label} tangent {v}"
            );
            assert_eq!(got.2[v].w, w, "{label} tangent sign {v}");
        }
    }

    /// The reference [`skin`] of `K`-influence vertices: positions, normals, tangents.
    fn reference<const K: usize>(
        mats: &[Mat4],
        joints: &[[u16; K]],
        weights: &[[f32; K]],
        positions: &[Vec3],
        normals: &[Vec3],
        tangents: &[Vec4],
    ) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec4>) {
        let n = positions.len();
        let influences = Influences {
            per_vertex: K,
            joints: joints.iter().flatten().copied().collect(),
            weights: weights.iter().flatten().copied().collect(),
        };
        let (mut rp, mut rn, mut rt) = (
            vec![Vec3::ZERO; n],
            vec![Vec3::ZERO; n],
            vec![Vec4::ZERO; n],
        );
        skin(
            mats,
            &influences,
            positions,
            Some(normals),
            Some(tangents),
            &mut rp,
            Some(&mut rn),
            Some(&mut rt),
        );
        (rp, rn, rt)
    }

    /// `n` random vertices with `K` influences over 16 matrices.
    fn vertices<const K: usize>(
        s: &mut u64,
        n: usize,
    ) -> (Vec<[u16; K]>, Vec<[f32; K]>, Vec<Vec3>) {
        let joints = (0..n)
            .map(|_| [0; K].map(|_| (rng(s) * 15.99) as u16))
            .collect();
        let weights = (0..n)
            .map(|_| {
                let w = [0.0; K].map(|_| 0.05 + rng(s));
                let sum: f32 = w.iter().sum();
                w.map(|x| x / sum)
            })
            .collect();
        let positions = (0..n)
            .map(|_| Vec3::new(rng(s), rng(s), rng(s)) * 2.0 - 1.0)
            .collect();
        (joints, weights, positions)
    }

    /// Positions-only skinning against the reference for every vertex count from 0 to
    /// 13 and a longer run, so that blocks of four and every tail length are covered.
    fn positions_match_for<const K: usize>() {
        let mut s = 17u64 + K as u64;
        let mats = matrices(&mut s);
        for n in (0..14).chain([203]) {
            let (joints, weights, positions) = vertices::<K>(&mut s, n);
            let (normals, tangents) = frames(&mut s, n, 1.0);
            let (rp, _, _) = reference(&mats, &joints, &weights, &positions, &normals, &tangents);
            // A trailing vertex the kernel must not touch.
            let mut p = vec![Vec3::splat(7.0); n + 1];
            skin_positions_fixed::<K>(&mats, &joints, &weights, &positions, &mut p[..n]);
            for v in 0..n {
                assert!(
                    close(p[v], rp[v], 2e-5),
                    "K={K} n={n} vertex {v}: {} vs {}",
                    p[v],
                    rp[v]
                );
            }
            assert_eq!(p[n], Vec3::splat(7.0), "K={K} n={n}: wrote past the output");
        }
    }

    #[test]
    fn positions_match_the_reference_for_every_tail() {
        positions_match_for::<1>();
        positions_match_for::<2>();
        positions_match_for::<3>();
        positions_match_for::<4>();
        positions_match_for::<8>();
        positions_match_for::<9>();
    }

    /// Positions, normals and tangents against the reference for every vertex count up to
    /// 40 (blocks of 16, of 8 and single vertices in every mix) and K = 1, 2, 4.
    fn frames_match_for<const K: usize>() {
        let mut s = 29u64 + K as u64;
        let mats = matrices(&mut s);
        for n in 0..41 {
            let (joints, weights, positions) = vertices::<K>(&mut s, n);
            let (normals, tangents) = frames(&mut s, n, -1.0);
            let (rp, rn, rt) = reference(&mats, &joints, &weights, &positions, &normals, &tangents);
            let (mut p, mut nn, mut t) = (
                vec![Vec3::ZERO; n],
                vec![Vec3::ZERO; n],
                vec![Vec4::ZERO; n],
            );
            skin_pnt::<K>(
                (&mats, &joints, &weights, &positions),
                (&normals, &tangents),
                (&mut p, &mut nn, &mut t),
            );
            assert_frames(
                &format!("K={K} n={n}"),
                (&p, &nn, &t),
                (&rp, &rn, &rt),
                -1.0,
            );
        }
    }

    #[test]
    fn vanishing_normals_and_tangents_come_out_zero() {
        let mut s = 41u64;
        let mats = matrices(&mut s);
        // 19 vertices: a block of 16 and a tail, every normal and tangent zero or NaN.
        let (joints, weights, positions) = vertices::<4>(&mut s, 19);
        let normals: Vec<Vec3> = (0..19)
            .map(|v| if v % 2 == 0 { Vec3::ZERO } else { Vec3::NAN })
            .collect();
        let tangents = vec![Vec4::new(0.0, 0.0, 0.0, 1.0); 19];
        let (mut p, mut n, mut t) = (
            vec![Vec3::ONE; 19],
            vec![Vec3::ONE; 19],
            vec![Vec4::ONE; 19],
        );
        skin_pnt::<4>(
            (&mats, &joints, &weights, &positions),
            (&normals, &tangents),
            (&mut p, &mut n, &mut t),
        );
        assert!(n.iter().all(|&x| x == Vec3::ZERO), "{n:?}");
        assert!(
            t.iter().all(|&x| x == Vec4::new(0.0, 0.0, 0.0, 1.0)),
            "{t:?}"
        );
    }

    #[test]
    fn frames_match_the_reference_for_every_tail() {
        frames_match_for::<1>();
        frames_match_for::<2>();
        frames_match_for::<4>();
    }

    #[test]
    fn a_joint_index_out_of_range_panics_in_a_block_and_in_the_tail() {
        let mut s = 5u64;
        let mats = matrices(&mut s);
        for bad in [2, 9] {
            let (mut joints, weights, positions) = vertices::<4>(&mut s, 10);
            joints[bad][3] = 16;
            let mut p = vec![Vec3::ZERO; 10];
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                skin_positions_fixed::<4>(&mats, &joints, &weights, &positions, &mut p);
            }));
            assert!(
                r.is_err(),
                "index 16 of 16 matrices at vertex {bad} was accepted"
            );
        }
        // The frames kernels: in a block of 16, a block of 8 and the single tail.
        for bad in [5, 20, 38] {
            let (mut joints, weights, positions) = vertices::<4>(&mut s, 40);
            let (normals, tangents) = frames(&mut s, 40, 1.0);
            joints[bad][1] = 16;
            let (mut p, mut n, mut t) = (
                vec![Vec3::ZERO; 40],
                vec![Vec3::ZERO; 40],
                vec![Vec4::ZERO; 40],
            );
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                skin_pnt::<4>(
                    (&mats, &joints, &weights, &positions),
                    (&normals, &tangents),
                    (&mut p, &mut n, &mut t),
                );
            }));
            assert!(
                r.is_err(),
                "frames: index 16 of 16 matrices at vertex {bad} was accepted"
            );
        }
    }

    #[test]
    fn misaligned_palettes_give_the_same_positions() {
        let mut s = 9u64;
        let mats = matrices(&mut s);
        let (joints, weights, positions) = vertices::<4>(&mut s, 64);
        let mut aligned = vec![Vec3::ZERO; 64];
        skin_positions_fixed::<4>(&mats, &joints, &weights, &positions, &mut aligned);
        // The same palette at every 16-byte offset of a cache line: columns in a
        // `Vec4` buffer (16-byte aligned, like `Mat4`), viewed as matrices from column
        // `start`.
        for shift in 0..4 {
            let mut storage = vec![Vec4::ZERO; 4 * (mats.len() + 1)];
            let start = (0..4)
                .find(|&i| (storage[i..].as_ptr() as usize / 16) % 4 == shift)
                .expect("one of four consecutive columns starts at each offset");
            for (i, m) in mats.iter().enumerate() {
                storage[start + 4 * i..start + 4 * i + 4]
                    .copy_from_slice(&[m.x_axis, m.y_axis, m.z_axis, m.w_axis]);
            }
            // SAFETY: `Mat4` is four `Vec4` columns with `Vec4`'s alignment; the view
            // covers `4 · mats.len()` columns inside `storage`.
            let view: &[Mat4] = unsafe {
                std::slice::from_raw_parts(storage[start..].as_ptr().cast::<Mat4>(), mats.len())
            };
            assert_eq!(view, &mats[..]);
            let mut p = vec![Vec3::ZERO; 64];
            skin_positions_fixed::<4>(view, &joints, &weights, &positions, &mut p);
            assert_eq!(p, aligned, "palette at 16-byte offset {shift}");
        }
    }

    #[test]
    fn fixed_paths_match_the_reference_skin() {
        let mut s = 3u64;
        let mats = matrices(&mut s);
        let n = 500;
        let mut joints = Vec::new();
        let mut weights = Vec::new();
        for _ in 0..n {
            let j = [0; 4].map(|_| (rng(&mut s) * 15.99) as u16);
            let w = [rng(&mut s), rng(&mut s), rng(&mut s), rng(&mut s)];
            let sum: f32 = w.iter().sum();
            joints.push(j);
            weights.push(w.map(|x| x / sum));
        }
        let positions: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)))
            .collect();
        let (normals, tangents) = frames(&mut s, n, -1.0);
        let (rp, rn, rt) = reference(&mats, &joints, &weights, &positions, &normals, &tangents);

        let mut p = vec![Vec3::ZERO; n];
        skin_positions_fixed::<4>(&mats, &joints, &weights, &positions, &mut p);
        let (mut fp, mut fn_, mut ft) = (
            vec![Vec3::ZERO; n],
            vec![Vec3::ZERO; n],
            vec![Vec4::ZERO; n],
        );
        skin_pnt::<4>(
            (&mats, &joints, &weights, &positions),
            (&normals, &tangents),
            (&mut fp, &mut fn_, &mut ft),
        );
        for v in 0..n {
            assert!(
                close(p[v], rp[v], 2e-5),
                "position {v}: {} vs {}",
                p[v],
                rp[v]
            );
        }
        assert_frames("K=4", (&fp, &fn_, &ft), (&rp, &rn, &rt), -1.0);
        // Each kernel on its own (the dispatcher picks only one of them).
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            let mut q = vec![Vec3::ZERO; n];
            // SAFETY: the features were just detected.
            unsafe { fast::positions::<4>(&mats, &joints, &weights, &positions, &mut q) };
            for v in 0..n {
                assert!(close(q[v], rp[v], 2e-5), "AVX2 position {v}");
            }
            let (mut p2, mut n2, mut t2) = (
                vec![Vec3::ZERO; n],
                vec![Vec3::ZERO; n],
                vec![Vec4::ZERO; n],
            );
            // SAFETY: as above.
            unsafe {
                fast::full::<4>(&mut fast::Skin {
                    matrices: &mats,
                    joints: &joints,
                    weights: &weights,
                    positions: &positions,
                    normals: Some(&normals),
                    tangents: Some(&tangents),
                    out_positions: &mut p2,
                    out_normals: Some(&mut n2),
                    out_tangents: Some(&mut t2),
                });
            }
            assert_frames("AVX2", (&p2, &n2, &t2), (&rp, &rn, &rt), -1.0);
        }
        let mut q = vec![Vec3::ZERO; n];
        for v in 0..n {
            let mut acc = Vec4::ZERO;
            for k in 0..4 {
                acc += (mats[joints[v][k] as usize] * positions[v].extend(1.0)) * weights[v][k];
            }
            q[v] = acc.truncate();
        }
        for v in 0..n {
            assert!(close(q[v], p[v], 2e-5), "portable position {v}");
        }
        // One influence: exactly that matrix.
        let j1: Vec<[u16; 1]> = joints.iter().map(|j| [j[0]]).collect();
        let w1 = vec![[1.0f32]; n];
        skin_positions_fixed::<1>(&mats, &j1, &w1, &positions, &mut p);
        for v in 0..n {
            let want = mats[j1[v][0] as usize].transform_point3(positions[v]);
            assert!(close(p[v], want, 1e-5));
        }
        // Positions only through skin_fixed.
        skin_fixed::<1>(&mats, &j1, &w1, &positions, None, None, &mut fp, None, None);
        for v in 0..n {
            assert!(close(fp[v], p[v], 1e-5));
        }
    }

    #[test]
    fn two_influences_with_normals_and_tangents_match_the_reference() {
        // 509 vertices: blocks of 8 and a tail; outputs longer than the inputs keep
        // what lies past the last vertex.
        let mut s = 17u64;
        let mats = matrices(&mut s);
        let n = 509;
        let joints: Vec<[u16; 2]> = (0..n)
            .map(|_| [0; 2].map(|_| (rng(&mut s) * 15.99) as u16))
            .collect();
        let weights: Vec<[f32; 2]> = (0..n)
            .map(|_| {
                let a = 0.05 + 0.9 * rng(&mut s);
                [a, 1.0 - a]
            })
            .collect();
        let positions: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)) * 2.0 - 1.0)
            .collect();
        let (normals, tangents) = frames(&mut s, n, 1.0);
        let (rp, rn, rt) = reference(&mats, &joints, &weights, &positions, &normals, &tangents);
        let sentinel = Vec3::splat(9.0);
        let (mut p, mut nn, mut t) = (
            vec![sentinel; n + 1],
            vec![sentinel; n + 1],
            vec![Vec4::splat(9.0); n + 1],
        );
        skin_pnt::<2>(
            (&mats, &joints, &weights, &positions),
            (&normals, &tangents),
            (&mut p, &mut nn, &mut t),
        );
        for v in 0..n {
            assert!(
                close(p[v], rp[v], 2e-5),
                "position {v}: {} vs {}",
                p[v],
                rp[v]
            );
            if rn[v].length() > 0.5 {
                assert!(
                    close(nn[v], rn[v], 1e-3),
                    "normal {v}: {} vs {}",
                    nn[v],
                    rn[v]
                );
            }
            assert!(
                close(t[v].truncate(), rt[v].truncate(), 1e-4),
                "tangent {v}"
            );
            assert_eq!(t[v].w, 1.0);
        }
        assert_eq!((p[n], nn[n], t[n]), (sentinel, sentinel, Vec4::splat(9.0)));
    }

    #[test]
    fn mirrored_matrix_keeps_normals_outward() {
        let m = Mat4::from_scale(Vec3::new(-1.0, 2.0, 1.0));
        let n = [Vec3::X];
        let mut out_p = [Vec3::ZERO];
        let mut out_n = [Vec3::ZERO];
        skin_fixed::<1>(
            &[m],
            &[[0]],
            &[[1.0]],
            &[Vec3::X],
            Some(&n),
            None,
            &mut out_p,
            Some(&mut out_n),
            None,
        );
        assert_eq!(out_p[0], Vec3::new(-1.0, 0.0, 0.0));
        // Inverse-transpose of diag(−1, 2, 1) maps x to −x.
        assert!(
            close(out_n[0], Vec3::new(-1.0, 0.0, 0.0), 1e-6),
            "{}",
            out_n[0]
        );
        let n = [Vec3::new(0.0, 1.0, 1.0).normalize()];
        skin_fixed::<1>(
            &[m],
            &[[0]],
            &[[1.0]],
            &[Vec3::X],
            Some(&n),
            None,
            &mut out_p,
            Some(&mut out_n),
            None,
        );
        // M⁻ᵀ (0, 1, 1) = (0, 0.5, 1), normalised.
        assert!(
            close(out_n[0], Vec3::new(0.0, 0.5, 1.0).normalize(), 1e-6),
            "{}",
            out_n[0]
        );
    }
}
