//! Quaternion interpolation shared by sampling and blending: an accurate, branch-light
//! polynomial slerp (Eberly, "A Fast and Accurate Algorithm for Computing SLERP", 2011).
//!
//! `slerp(q0, q1, t) = c0 · q0 + c1 · q1` with `c0 = f(1 − t, x)`, `c1 = f(t, x)`,
//! `x = cos θ = q0 · q1` and `f(t, x) = sin(tθ) / sin θ`. `f` is a power series in `x − 1`
//! whose coefficients depend only on `t`:
//!
//! ```text
//! f(t, x) = t · (1 + b1 (x−1) (1 + b2 (x−1) (1 + … (1 + b8 (x−1))))),
//! b_i = (t² − i²) / (i (2i + 1)) = U_i t² − V_i
//! ```
//!
//! truncated after 8 terms, the last scaled by `1 + μ` to absorb the tail. For
//! `θ ≤ π/4` (keys up to 90° apart) the error is below 2e-8, under f32 rounding. Wider
//! arcs are first halved through the normalised midpoint, so every call stays in that
//! range.

use glam::Quat;

/// Number of series terms.
pub(crate) const TERMS: usize = 8;
/// `1 + μ` for 8 terms, fitted for the smallest maximum error over `θ ∈ [0, π/2]`.
const ONE_PLUS_MU: f64 = 1.86;

/// `U_i = 1 / (i (2i + 1))` and `V_i = i / (2i + 1)` for `i = 1..=8`, last one scaled.
pub(crate) const fn series_coefficients() -> ([f32; TERMS], [f32; TERMS]) {
    let mut u = [0.0f32; TERMS];
    let mut v = [0.0f32; TERMS];
    let mut i = 0;
    while i < TERMS {
        let n = (i + 1) as f64;
        let mut ui = 1.0 / (n * (2.0 * n + 1.0));
        let mut vi = n / (2.0 * n + 1.0);
        if i == TERMS - 1 {
            ui *= ONE_PLUS_MU;
            vi *= ONE_PLUS_MU;
        }
        u[i] = ui as f32;
        v[i] = vi as f32;
        i += 1;
    }
    (u, v)
}

/// The series coefficients.
pub(crate) const COEFFS: ([f32; TERMS], [f32; TERMS]) = series_coefficients();

/// Below this cosine (θ > π/4) the arc is halved before the series is evaluated.
pub(crate) const COS_FRAC_PI_4: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// The `b_i(t)` of the series for one `t`.
#[inline(always)]
pub(crate) fn series_b(t: f32) -> [f32; TERMS] {
    let (u, v) = COEFFS;
    let t2 = t * t;
    let mut b = [0.0; TERMS];
    for i in 0..TERMS {
        b[i] = u[i] * t2 - v[i];
    }
    b
}

/// The series expanded into a polynomial in `x − 1` for one `t`: `f(t, x) / t =
/// Σ_k a_k (x − 1)^k` with `a_0 = 1`, `a_k = a_{k−1} · b_k`, so each term costs one FMA
/// (Horner) when many quaternion pairs share `t`.
#[inline]
pub(crate) fn series_poly(t: f32) -> [f32; TERMS + 1] {
    let b = series_b(t);
    let mut a = [1.0f32; TERMS + 1];
    let mut acc = 1.0f64;
    for k in 1..=TERMS {
        acc *= f64::from(b[k - 1]);
        a[k] = acc as f32;
    }
    a
}

/// `f(t, x) / t`, from the precomputed `b_i(t)` and `xm1 = x − 1`.
#[inline(always)]
pub(crate) fn series(b: &[f32; TERMS], xm1: f32) -> f32 {
    let mut acc = 1.0f32;
    for i in (0..TERMS).rev() {
        acc = b[i] * xm1 * acc + 1.0;
    }
    acc
}

/// Shortest-path spherical linear interpolation from `q0` (at `t = 0`) to `q1` (at
/// `t = 1`), accurate to about 1e-7 per component for unit inputs. `q1` is negated first
/// when `q0 · q1 < 0`, so the result takes the short arc, as glTF and three.js do.
#[must_use]
pub fn slerp(q0: Quat, q1: Quat, t: f32) -> Quat {
    let mut dot = q0.dot(q1);
    let q1 = if dot < 0.0 {
        dot = -dot;
        -q1
    } else {
        q1
    };
    let (mut a, mut b, mut t) = (q0, q1, t);
    let mut x = dot.min(1.0);
    if x < COS_FRAC_PI_4 {
        // Halve the arc: the midpoint is at θ/2 ≤ π/4 from both ends.
        let mid = (q0 + q1).normalize();
        if t < 0.5 {
            b = mid;
            t *= 2.0;
        } else {
            a = mid;
            t = 2.0 * t - 1.0;
        }
        x = a.dot(b).min(1.0);
    }
    let xm1 = x - 1.0;
    let c1 = t * series(&series_b(t), xm1);
    let d = 1.0 - t;
    let c0 = d * series(&series_b(d), xm1);
    a * c0 + b * c1
}

/// Normalises `q`, or returns `fallback` when `q` has no usable length (zero, or not
/// finite), so a sampler never produces NaN.
#[inline]
#[must_use]
pub fn normalize_or(q: Quat, fallback: Quat) -> Quat {
    let len2 = q.length_squared();
    if len2 > 0.0 && len2.is_finite() {
        q * (1.0 / len2.sqrt())
    } else {
        fallback
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};

    /// True slerp in f64, shortest path.
    fn reference(q0: DQuat, q1: DQuat, t: f64) -> DQuat {
        let mut q1 = q1;
        let mut d = q0.dot(q1);
        if d < 0.0 {
            d = -d;
            q1 = -q1;
        }
        let theta = d.min(1.0).acos();
        if theta < 1e-12 {
            return q0;
        }
        let s = theta.sin();
        q0 * (((1.0 - t) * theta).sin() / s) + q1 * ((t * theta).sin() / s)
    }

    fn rng(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn matches_true_slerp_over_all_angles() {
        let mut s = 7u64;
        let mut worst = 0.0f64;
        for i in 0..20_000 {
            let axis0 =
                DVec3::new(rng(&mut s) - 0.5, rng(&mut s) - 0.5, rng(&mut s) - 0.5).normalize();
            let axis1 =
                DVec3::new(rng(&mut s) - 0.5, rng(&mut s) - 0.5, rng(&mut s) - 0.5).normalize();
            // Sweep the angle between the keys up to a full turn.
            let q0 = DQuat::from_axis_angle(axis0, rng(&mut s) * 6.3);
            let q1 = DQuat::from_axis_angle(axis1, (i as f64 / 20_000.0) * 6.3);
            let t = rng(&mut s);
            let want = reference(q0, q1, t);
            let got = slerp(q0.as_quat(), q1.as_quat(), t as f32).as_dquat();
            let err = (got - want).length();
            worst = worst.max(err);
        }
        assert!(worst < 1e-6, "worst error {worst:e}");
    }

    #[test]
    fn endpoints_and_midpoint_exact() {
        let q0 = Quat::from_rotation_z(0.3);
        let q1 = Quat::from_rotation_z(1.3);
        assert!((slerp(q0, q1, 0.0) - q0).length() < 1e-7);
        assert!((slerp(q0, q1, 1.0) - q1).length() < 1e-7);
        let mid = slerp(q0, q1, 0.5);
        let want = Quat::from_rotation_z(0.8);
        assert!((mid - want).length() < 1e-6, "{mid:?} vs {want:?}");
    }

    #[test]
    fn takes_the_short_arc() {
        let q0 = Quat::from_rotation_y(0.2);
        let q1 = -Quat::from_rotation_y(0.6);
        let got = slerp(q0, q1, 0.5);
        let want = Quat::from_rotation_y(0.4);
        assert!((got - want).length() < 1e-6, "{got:?}");
    }

    #[test]
    fn opposite_rotations_through_half_turn() {
        // Nearly a half turn about x: θ ≈ π/2 in quaternion space, where the arc is
        // halved before the series is used. (Exactly π is ambiguous: both ways are
        // equally short.)
        let q0 = Quat::IDENTITY;
        let q1 = Quat::from_rotation_x(3.1);
        let got = slerp(q0, q1, 0.25);
        let want = Quat::from_rotation_x(3.1 * 0.25);
        assert!((got - want).length() < 1e-6, "{got:?}");
    }

    #[test]
    fn normalize_or_never_nan() {
        assert_eq!(
            normalize_or(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), Quat::IDENTITY),
            Quat::IDENTITY
        );
        assert_eq!(
            normalize_or(Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), Quat::IDENTITY),
            Quat::IDENTITY
        );
        let q = normalize_or(Quat::from_xyzw(0.0, 0.0, 0.0, 2.0), Quat::IDENTITY);
        assert_eq!(q, Quat::IDENTITY);
    }
}
