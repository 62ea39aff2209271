//! The damped least squares step, `Δθ = Jᵀ (JJᵀ + λ²I)⁻¹ e` (or `(JᵀJ + λ²I)⁻¹ Jᵀe`), by
//! Cholesky: on the stack up to 6 × 6, on the heap beyond.

use super::Scratch;
use super::svd::{gram, gram_into};
use nalgebra::{DMatrix, DVector};

/// [`dls_step`] for a `K × K` normal matrix (`K = min(m, n) ≤ 6`), on the stack: the
/// Gram matrix by [`gram`] and nalgebra's fixed-size Cholesky. `Some(false)` when the
/// damped matrix is not positive definite.
fn dls_fixed<const K: usize>(s: &mut Scratch, l2: f64) -> Option<bool> {
    let (m, n) = (s.rows, s.cols);
    let wide = m <= n;
    let jac = s.jac.as_slice();
    let mut g = gram::<K>(jac, m, wide);
    for (i, row) in g.iter_mut().enumerate() {
        row[i] += l2;
    }
    // Symmetric, so row- and column-major storage agree.
    let g = nalgebra::SMatrix::<f64, K, K>::from_array_storage(nalgebra::ArrayStorage(g));
    let Some(ch) = nalgebra::Cholesky::new(g) else {
        return Some(false);
    };
    let err = s.err.as_slice();
    let step = s.step.as_mut_slice();
    if wide {
        // (J Jᵀ + λ²I) y = e, Δθ = Jᵀ y.
        let y = ch.solve(&nalgebra::SVector::<f64, K>::from_column_slice(&err[..K]));
        for (st, col) in step.iter_mut().zip(jac.as_chunks::<K>().0) {
            *st = col.iter().zip(y.iter()).map(|(a, b)| a * b).sum();
        }
    } else {
        // (JᵀJ + λ²I) Δθ = Jᵀe.
        let rhs = nalgebra::SVector::<f64, K>::from_fn(|c, _| {
            jac[c * m..(c + 1) * m]
                .iter()
                .zip(err)
                .map(|(a, b)| a * b)
                .sum()
        });
        step[..K].copy_from_slice(ch.solve(&rhs).as_slice());
    }
    Some(true)
}

/// Damped least squares step with damping `lambda` into `s.step`.
pub(super) fn dls_step(s: &mut Scratch, lambda: f64) {
    let (m, n) = (s.rows, s.cols);
    let l2 = lambda * lambda;
    let small = m.min(n);
    let fixed = match small {
        1 => dls_fixed::<1>(s, l2),
        2 => dls_fixed::<2>(s, l2),
        3 => dls_fixed::<3>(s, l2),
        4 => dls_fixed::<4>(s, l2),
        5 => dls_fixed::<5>(s, l2),
        6 => dls_fixed::<6>(s, l2),
        _ => None,
    };
    if let Some(solved) = fixed {
        if !solved {
            s.step.fill(0.0);
        }
        return;
    }
    if s.tmp.len() != small {
        s.tmp = DVector::zeros(small);
    }
    let wide = m <= n;
    gram_into(s.jac.as_slice(), (m, n), wide, &mut s.normal);
    for a in 0..small {
        s.normal[(a, a)] += l2;
    }
    if wide {
        // (J Jᵀ + λ²I) y = e, Δθ = Jᵀ y.
        s.tmp.copy_from(&s.err);
    } else {
        // (JᵀJ + λ²I) Δθ = Jᵀe.
        s.tmp.gemv_tr(1.0, &s.jac, &s.err, 0.0);
    }
    let a = std::mem::replace(&mut s.normal, DMatrix::zeros(0, 0));
    match nalgebra::Cholesky::new(a) {
        Some(ch) => {
            ch.solve_mut(&mut s.tmp);
            s.normal = ch.unpack_dirty();
        }
        None => {
            s.step.fill(0.0);
            return;
        }
    }
    if wide {
        for c in 0..n {
            let mut sum = 0.0;
            for r in 0..m {
                sum += s.jac[(r, c)] * s.tmp[r];
            }
            s.step[c] = sum;
        }
    } else {
        s.step.copy_from(&s.tmp);
    }
}
