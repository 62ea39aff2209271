//! What the AVX2 and AVX-512 kernels share: the cache-line-aligned palette, matrix
//! loads, the out-of-range panic and flat views of vertex slices.
//!
//! A column-major matrix is two 256-bit halves, `(c0 | c1)` and `(c2 | c3)`, so
//! `M · p = lo + hi` of `(c0 | c1) ⊙ (px | py) + (c2 | c3) ⊙ (pz | 1)`.

use glam::{Mat4, Vec3, Vec4};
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
pub(super) unsafe fn halves(m: &Mat4) -> (__m256, __m256) {
    let a: &[f32; 16] = m.as_ref();
    // SAFETY: `a` holds 16 floats; AVX per the contract.
    unsafe {
        (
            _mm256_loadu_ps(a.as_ptr()),
            _mm256_loadu_ps(a.as_ptr().add(8)),
        )
    }
}

#[cold]
#[inline(never)]
pub(super) fn joint_out_of_range(count: usize) -> ! {
    panic!("a joint index is out of range of the {count} skinning matrices")
}

/// The floats of a `Vec3` slice.
pub(super) fn floats3(v: &[Vec3]) -> &[f32] {
    // SAFETY: `Vec3` is `#[repr(C)]` of three `f32`s with no padding.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<f32>(), v.len() * 3) }
}

/// The floats of a mutable `Vec3` slice.
pub(super) fn floats3_mut(v: &mut [Vec3]) -> &mut [f32] {
    // SAFETY: `Vec3` is `#[repr(C)]` of three `f32`s with no padding.
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<f32>(), v.len() * 3) }
}

/// The floats of a mutable `Vec4` slice.
pub(super) fn floats4_mut(v: &mut [Vec4]) -> &mut [f32] {
    // SAFETY: `Vec4` is four `f32`s (16 bytes, no padding).
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<f32>(), v.len() * 4) }
}

/// The floats of a `Vec4` slice.
pub(super) fn floats4(v: &[Vec4]) -> &[f32] {
    // SAFETY: `Vec4` is four `f32`s (16 bytes, no padding).
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<f32>(), v.len() * 4) }
}
