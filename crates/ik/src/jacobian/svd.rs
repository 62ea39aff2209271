//! The thin SVD of the Jacobian from the eigen-decomposition of its smaller Gram matrix
//! (`JJᵀ` or `JᵀJ`): on the stack up to 6 × 6, in `f32` when the last one was well
//! conditioned, on the heap beyond.

use super::Scratch;
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, DimDiff, DimSub, U1};

/// Convergence tolerance of the Gram matrices' eigen-decompositions (nalgebra's QR sweeps
/// stop when an off-diagonal entry is below this times its neighbouring diagonal ones).
/// The Jacobian comes from `f32` poses, good to ~1e-7 relative; 1e-10 is a thousand times
/// finer than that and saves the last sweeps that `f64::EPSILON` would take (arm7-6d SDLS
/// 3.5 % faster, the same solutions).
const EIGEN_TOLERANCE: f64 = 1e-10;

/// A Jacobian whose smallest singular value is at least this share of its largest has
/// the next iteration's Gram matrix decomposed in `f32` (a third cheaper than `f64`, the
/// most expensive part of an SDLS or pinv iteration): its eigenvalues then span at most
/// 1 : 1e5, so `f32`'s rounding (about 1e-7 of the largest) moves the smallest by under
/// 1 % and its singular value by under 0.5 %, and the singular vectors stay orthonormal to
/// about 1e-7. Near a singularity (a stretched arm reaching for an unreachable target) the
/// ratio is smaller and `f64` is used, as for the first iteration of every solve. arm7-6d
/// SDLS: the same iterations and reach, 9 % faster.
pub(super) const SINGLE_PRECISION_CONDITION: f64 = 3e-3;

/// The Gram matrix of the column-major `m × n` Jacobian `jac`, `J Jᵀ` (`wide`, `K = m`)
/// or `Jᵀ J` (`K = n`). Fixed sizes, so the products unroll into registers.
pub(super) fn gram<const K: usize>(jac: &[f64], m: usize, wide: bool) -> [[f64; K]; K] {
    let mut g = [[0.0; K]; K];
    if wide {
        // Σ over the columns of J of col colᵀ.
        for col in jac.as_chunks::<K>().0 {
            for (row, &x) in g.iter_mut().zip(col) {
                for (e, &y) in row.iter_mut().zip(col) {
                    *e += x * y;
                }
            }
        }
    } else {
        for a in 0..K {
            for b in a..K {
                let (ca, cb) = (&jac[a * m..(a + 1) * m], &jac[b * m..(b + 1) * m]);
                g[a][b] = ca.iter().zip(cb).map(|(x, y)| x * y).sum::<f64>();
                g[b][a] = g[a][b];
            }
        }
    }
    g
}

/// The eigen-decomposition of the `K × K` Gram matrix of the column-major `m × n`
/// Jacobian `jac` (see [`gram`]; nalgebra's `SymmetricEigen` on the stack): its
/// eigenvalues into `values`, its eigenvectors into the columns of `u` (wide) or `v`,
/// and the other side's vectors before scaling, `vᵢ = Jᵀ uᵢ` (wide) or `uᵢ = J vᵢ`, into
/// the columns of the other. In `f32` when `single` (see [`SINGLE_PRECISION_CONDITION`]).
/// False when the decomposition does not converge.
pub(super) fn gram_eigen<const K: usize>(
    jac: &[f64],
    (m, n): (usize, usize),
    wide: bool,
    values: &mut [f64],
    u: &mut [f64],
    v: &mut [f64],
    single: bool,
) -> bool
where
    Const<K>: DimSub<U1>,
    DefaultAllocator: Allocator<DimDiff<Const<K>, U1>>,
{
    let g = gram::<K>(jac, m, wide);
    let mut vals = [0.0f64; K];
    let mut vecs = [[0.0f64; K]; K];
    // Symmetric, so row- and column-major storage agree.
    if single {
        let g: [[f32; K]; K] = g.map(|row| row.map(|x| x as f32));
        let g = nalgebra::SMatrix::<f32, K, K>::from_array_storage(nalgebra::ArrayStorage(g));
        let Some(e) = g.try_symmetric_eigen(1e-6, 1000) else {
            return false;
        };
        // Column `i` of the (column-major) eigenvectors is `vecs[i]`.
        let columns = e.eigenvectors.as_slice().chunks_exact(K);
        for ((val, vec), (&ev, col)) in vals
            .iter_mut()
            .zip(&mut vecs)
            .zip(e.eigenvalues.iter().zip(columns))
        {
            *val = f64::from(ev);
            for (x, &y) in vec.iter_mut().zip(col) {
                *x = f64::from(y);
            }
        }
    } else {
        let g = nalgebra::SMatrix::<f64, K, K>::from_array_storage(nalgebra::ArrayStorage(g));
        let Some(e) = g.try_symmetric_eigen(EIGEN_TOLERANCE, 1000) else {
            return false;
        };
        vals.copy_from_slice(e.eigenvalues.as_slice());
        for (vec, col) in vecs
            .iter_mut()
            .zip(e.eigenvectors.as_slice().chunks_exact(K))
        {
            vec.copy_from_slice(col);
        }
    }
    values[..K].copy_from_slice(&vals);
    other_side(jac, (m, n), vecs.as_flattened(), u, v);
    true
}

/// [`gram_eigen`] for any `k`, on the heap (more than two 6-D effectors).
pub(super) fn gram_eigen_dynamic(s: &mut Scratch, wide: bool) -> bool {
    gram_into(s.jac.as_slice(), (s.rows, s.cols), wide, &mut s.normal);
    let Some(e) = nalgebra::SymmetricEigen::try_new(s.normal.clone(), EIGEN_TOLERANCE, 1000) else {
        return false;
    };
    s.sigma.copy_from(&e.eigenvalues);
    other_side(
        s.jac.as_slice(),
        (s.rows, s.cols),
        e.eigenvectors.as_slice(),
        s.u.as_mut_slice(),
        s.v.as_mut_slice(),
    );
    true
}

/// The Gram matrix of the column-major `m × n` Jacobian `jac` into `out` (resized to
/// `k × k`): `J Jᵀ` (`wide`, `k = m`) or `Jᵀ J` (`k = n`). The heap counterpart of
/// [`gram`], for more than six rows and columns.
pub(super) fn gram_into(jac: &[f64], (m, n): (usize, usize), wide: bool, out: &mut DMatrix<f64>) {
    let k = if wide { m } else { n };
    if out.shape() != (k, k) {
        *out = DMatrix::zeros(k, k);
    }
    let gram = out.as_mut_slice();
    gram.fill(0.0);
    if wide {
        for col in jac.chunks_exact(m) {
            for a in 0..k {
                for b in a..k {
                    gram[b * k + a] += col[a] * col[b];
                }
            }
        }
    } else {
        for a in 0..k {
            for b in a..k {
                let (ca, cb) = (&jac[a * m..(a + 1) * m], &jac[b * m..(b + 1) * m]);
                gram[b * k + a] = ca.iter().zip(cb).map(|(x, y)| x * y).sum::<f64>();
            }
        }
    }
    for a in 0..k {
        for b in a + 1..k {
            gram[a * k + b] = gram[b * k + a];
        }
    }
}

/// The thin SVD's vectors before scaling, from the Gram matrix's eigenvectors `vectors`
/// (`k × k`, column-major, `k = min(m, n)`): for a wide Jacobian they are `u`'s columns and
/// `vᵢ = Jᵀ uᵢ`, else they are `v`'s and `uᵢ = J vᵢ`.
#[inline(always)]
fn other_side(jac: &[f64], (m, n): (usize, usize), vectors: &[f64], u: &mut [f64], v: &mut [f64]) {
    let k = m.min(n);
    if m <= n {
        u[..k * k].copy_from_slice(&vectors[..k * k]);
        for (ui, vi) in vectors.chunks_exact(k).zip(v.chunks_exact_mut(n)) {
            for (o, col) in vi.iter_mut().zip(jac.chunks_exact(m)) {
                *o = col.iter().zip(ui).map(|(x, y)| x * y).sum();
            }
        }
    } else {
        v[..k * k].copy_from_slice(&vectors[..k * k]);
        for (vi, ui) in vectors.chunks_exact(k).zip(u.chunks_exact_mut(m)) {
            ui.fill(0.0);
            for (&c, col) in vi.iter().zip(jac.chunks_exact(m)) {
                for (o, x) in ui.iter_mut().zip(col) {
                    *o += c * x;
                }
            }
        }
    }
}

/// Thin SVD of the Jacobian, `J = Σᵢ σᵢ uᵢ vᵢᵀ` over `k = min(m, n)` terms, into `s.u`
/// (`m × k`), `s.sigma` and `s.v` (`n × k`): the eigen-decomposition of the smaller Gram
/// matrix (`JJᵀ` or `JᵀJ`, `k × k`) gives the singular values as square roots of its
/// eigenvalues and one side's singular vectors; the other side's are `Jᵀuᵢ / σᵢ` (or
/// `J vᵢ / σᵢ`). The Gram matrix squares the condition number, so singular values below
/// `1e-7 σ_max` are returned as 0 (with zero vectors on the derived side); both steps skip
/// those anyway. Returns `σ_max`, or 0 when the decomposition fails.
pub(super) fn thin_svd(s: &mut Scratch) -> f64 {
    let (m, n) = (s.rows, s.cols);
    let k = m.min(n);
    let wide = m <= n;
    if s.sigma.len() != k {
        s.sigma = DVector::zeros(k);
    }
    if s.u.shape() != (m, k) {
        s.u = DMatrix::zeros(m, k);
    }
    if s.v.shape() != (n, k) {
        s.v = DMatrix::zeros(n, k);
    }
    let shape = (m, n);
    let single = s.well_conditioned;
    let (jac, sigma, u, v) = (
        s.jac.as_slice(),
        s.sigma.as_mut_slice(),
        s.u.as_mut_slice(),
        s.v.as_mut_slice(),
    );
    let converged = match k {
        1 => gram_eigen::<1>(jac, shape, wide, sigma, u, v, single),
        2 => gram_eigen::<2>(jac, shape, wide, sigma, u, v, single),
        3 => gram_eigen::<3>(jac, shape, wide, sigma, u, v, single),
        4 => gram_eigen::<4>(jac, shape, wide, sigma, u, v, single),
        5 => gram_eigen::<5>(jac, shape, wide, sigma, u, v, single),
        6 => gram_eigen::<6>(jac, shape, wide, sigma, u, v, single),
        _ => gram_eigen_dynamic(s, wide),
    };
    if !converged {
        return 0.0;
    }
    let lmax = s.sigma.iter().copied().fold(0.0f64, f64::max);
    if lmax.is_nan() || lmax <= 0.0 {
        return 0.0;
    }
    let derived = if wide { &mut s.v } else { &mut s.u };
    for i in 0..k {
        let lambda = s.sigma[i];
        let sigma = if lambda > 1e-14 * lmax {
            lambda.sqrt()
        } else {
            0.0
        };
        s.sigma[i] = sigma;
        let inv = if sigma > 0.0 { 1.0 / sigma } else { 0.0 };
        derived.column_mut(i).scale_mut(inv);
    }
    let smin = s.sigma.iter().copied().fold(f64::INFINITY, f64::min);
    s.well_conditioned = smin > SINGLE_PRECISION_CONDITION * lmax.sqrt();
    lmax.sqrt()
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::jacobian::control::unit_random;

    /// A seeded 6 × 7 Jacobian scaled so that its condition number is about `spread`,
    /// and an error vector.
    pub(in crate::jacobian) fn scratch(seed: u64, spread: f64) -> Scratch {
        let mut s = Scratch::default();
        let (m, n) = (6, 7);
        let r = |i: u64| f64::from(unit_random(seed.wrapping_mul(1000).wrapping_add(i)));
        // Row scales from 1 down to 1/spread make the singular values spread out.
        s.jac = DMatrix::from_fn(m, n, |i, j| {
            r((i * n + j) as u64) * spread.powf(-(i as f64) / (m - 1) as f64)
        });
        s.err = DVector::from_fn(m, |i, _| r(100 + i as u64));
        s.step = DVector::zeros(n);
        s.rows = m;
        s.cols = n;
        s
    }

    #[test]
    fn thin_svd_matches_nalgebras_svd_in_both_precisions() {
        for seed in 0..20 {
            for single in [false, true] {
                let mut s = scratch(seed, 20.0);
                let svd = s.jac.clone().svd(false, false);
                s.well_conditioned = single;
                let smax = thin_svd(&mut s);
                let mut ours: Vec<f64> = s.sigma.iter().copied().collect();
                ours.sort_by(|a, b| b.total_cmp(a));
                let tolerance = if single { 1e-5 } else { 1e-12 };
                assert!((smax - svd.singular_values[0]).abs() <= tolerance * smax);
                for (a, b) in ours.iter().zip(svd.singular_values.iter()) {
                    assert!(
                        (a - b).abs() <= tolerance * smax,
                        "seed {seed}, single {single}: {ours:?} vs {}",
                        svd.singular_values
                    );
                }
                // J = Σ σᵢ uᵢ vᵢᵀ.
                let k = 6;
                let mut rebuilt = DMatrix::<f64>::zeros(6, 7);
                for i in 0..k {
                    rebuilt += s.u.column(i) * s.v.column(i).transpose() * s.sigma[i];
                }
                assert!((rebuilt - &s.jac).amax() <= 10.0 * tolerance * smax);
            }
        }
    }
}
