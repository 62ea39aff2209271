//! The selectively damped least squares step (Buss & Kim 2005): a clamp per singular
//! direction, from a new thin SVD.

use super::Scratch;
use super::control::clamp_max_abs;
use super::svd::thin_svd;
use nalgebra::DVector;

/// Selectively damped least squares step (Buss & Kim 2005) from a new thin SVD into
/// `s.step`.
pub(super) fn sdls_step(s: &mut Scratch, gamma_max: f64) {
    let (m, n) = (s.rows, s.cols);
    s.step.fill(0.0);
    if m == 0 || n == 0 {
        return;
    }
    let smax = thin_svd(s);
    if smax <= 0.0 {
        return;
    }
    let k = m.min(n);
    // Buss & Kim: ρ_j = Σ_l ‖J_lj‖ over 3-row blocks. Plain slices (column-major).
    let blocks = m / 3;
    if s.tmp.len() != n {
        s.tmp = DVector::zeros(n);
    }
    let norm3 = |x: &[f64]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let (jac, u, v, err) = (
        s.jac.as_slice(),
        s.u.as_slice(),
        s.v.as_slice(),
        s.err.as_slice(),
    );
    let rho = s.tmp.as_mut_slice();
    for (c, rho) in rho.iter_mut().enumerate() {
        let col = &jac[c * m..(c + 1) * m];
        *rho = (0..blocks).map(|l| norm3(&col[3 * l..3 * l + 3])).sum();
    }
    let step = s.step.as_mut_slice();
    for i in 0..k {
        let sigma = s.sigma[i];
        if sigma <= 1e-7 * smax {
            continue;
        }
        let ui = &u[i * m..(i + 1) * m];
        let vi = &v[i * n..(i + 1) * n];
        let alpha: f64 = ui.iter().zip(err).map(|(a, b)| a * b).sum();
        let big_n: f64 = (0..blocks).map(|l| norm3(&ui[3 * l..3 * l + 3])).sum();
        let big_m = vi
            .iter()
            .zip(rho.iter())
            .map(|(v, r)| v.abs() * r)
            .sum::<f64>()
            / sigma;
        let gamma = if big_m > 0.0 {
            gamma_max * (big_n / big_m).min(1.0)
        } else {
            gamma_max
        };
        // φᵢ = (α / σ) vᵢ, scaled down so that its largest entry is at most γᵢ.
        let scale = alpha / sigma;
        let amax = vi.iter().fold(0.0f64, |a, x| a.max((x * scale).abs()));
        let scale = if amax > gamma && amax > 0.0 {
            scale * (gamma / amax)
        } else {
            scale
        };
        for (st, x) in step.iter_mut().zip(vi) {
            *st += x * scale;
        }
    }
    clamp_max_abs(&mut s.step, gamma_max);
}

#[cfg(test)]
mod tests {
    use super::sdls_step;
    use crate::jacobian::svd::tests::scratch;

    #[test]
    fn single_precision_sdls_step_agrees_with_double() {
        for seed in 0..20 {
            let mut a = scratch(seed, 100.0);
            let mut b = scratch(seed, 100.0);
            b.well_conditioned = true;
            sdls_step(&mut a, 5.0 * std::f64::consts::PI);
            sdls_step(&mut b, 5.0 * std::f64::consts::PI);
            let scale = a.step.amax();
            assert!(scale > 0.0);
            assert!(
                (&a.step - &b.step).amax() <= 1e-3 * scale,
                "seed {seed}: {} vs {}",
                a.step,
                b.step
            );
        }
    }
}
