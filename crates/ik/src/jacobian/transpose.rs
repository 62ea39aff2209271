//! The Jacobian transpose step, `Δθ = α Jᵀe`, with Buss's optimal `α`.

use super::Scratch;

/// Jacobian transpose step with Buss's optimal length.
pub(super) fn jt_step(s: &mut Scratch) {
    let (m, n) = (s.rows, s.cols);
    for c in 0..n {
        let mut sum = 0.0;
        for r in 0..m {
            sum += s.jac[(r, c)] * s.err[r];
        }
        s.step[c] = sum;
    }
    // JJᵀe = J · (Jᵀe).
    let mut num = 0.0;
    let mut den = 0.0;
    for r in 0..m {
        let mut jjte = 0.0;
        for c in 0..n {
            jjte += s.jac[(r, c)] * s.step[c];
        }
        num += s.err[r] * jjte;
        den += jjte * jjte;
    }
    let alpha = if den > 1e-300 { num / den } else { 0.0 };
    s.step *= alpha;
}
