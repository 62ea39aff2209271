//! The pseudo-inverse on the lecture's planar arm (issue 18): from straight (singular),
//! bent and folded starts it reaches every reachable target within the default budget and
//! tolerance, ends within 1 mm of the nearest reachable point for every unreachable one
//! (stretched towards it, or folded towards one inside the inner reach), and never gives
//! NaN.

mod common;

use common::*;
use glam::Vec3;
use puppetry_ik::{Chain, IkProblem, SolveReport, SolveSettings, Solver, Target, solve};
use puppetry_rig::Transform;
use std::f32::consts::PI;

/// Inner and outer reach of the planar arm, metres.
const INNER: f32 = L1 - L2;
const OUTER: f32 = L1 + L2;

/// Solves one pinv problem from the hinge angles `start` (shoulder, elbow) with the
/// defaults of [`IkProblem::new`] (100 iterations, 1e-4 m) and [`SolveSettings`]; returns
/// the report and the solved pose.
fn pinv(start: [f32; 2], target: Vec3) -> (SolveReport, Vec<Transform>) {
    let (skeleton, kinds) = planar_arm();
    let mut local = angles_pose(&skeleton, &kinds, &start);
    let mut model = model_of(&skeleton, &local);
    let chain = Chain::from_names(&skeleton, "p0", "p2").expect("planar chain");
    let problem = IkProblem::new(chain, Target::position(target), Solver::PseudoInverse);
    let reports = solve(
        &skeleton,
        &kinds,
        &mut local,
        &mut model,
        &[problem],
        &SolveSettings::default(),
    )
    .expect("solve runs");
    (reports[0].clone(), local)
}

/// Start poses (shoulder, elbow angles): straight (the singular rest pose and rotated),
/// bent either way, folded (the elbow at its limit π) and nearly folded.
fn starts() -> Vec<[f32; 2]> {
    let mut starts = Vec::new();
    for shoulder in [0.0, 2.1, -2.4] {
        for elbow in [0.0, 0.6, -1.5, 2.7, PI, -3.1] {
            starts.push([shoulder, elbow]);
        }
    }
    starts
}

/// `count` points on the circle of radius `r` in the arm's plane, the first on +X.
fn circle(r: f32, count: usize) -> impl Iterator<Item = Vec3> {
    (0..count).map(move |i| {
        let a = 2.0 * PI * i as f32 / count as f32;
        Vec3::new(r * a.cos(), r * a.sin(), 0.0)
    })
}

/// Reachable targets: radii from the inner to the outer reach (both included), 16 angles
/// each (0: along the straight start, π: behind the shoulder), and the issue's target.
fn reachable() -> Vec<Vec3> {
    let mut targets: Vec<Vec3> = (0..8)
        .flat_map(|i| circle(INNER + (OUTER - INNER) * i as f32 / 7.0, 16))
        .collect();
    targets.push(Vec3::new(-0.8, -0.08, 0.0));
    targets
}

/// Unreachable targets beyond the outer reach, with the issue's, and inside the inner
/// reach (the arm folded towards them is nearest).
fn unreachable() -> Vec<Vec3> {
    let mut targets: Vec<Vec3> = [0.15, 1.75, 2.0, 3.0]
        .into_iter()
        .flat_map(|r| circle(r, 8))
        .collect();
    targets.push(Vec3::new(2.4, 1.1, 0.0));
    targets
}

/// The distance from `t` to the nearest point the arm reaches.
fn stretched_distance(t: Vec3) -> f32 {
    let r = t.length();
    (r - OUTER).max(INNER - r).max(0.0)
}

/// Every failure, one line each, so that a regression shows its whole extent.
fn check_all(failures: &[String], what: &str) {
    assert!(
        failures.is_empty(),
        "{} {what} failed:\n{}",
        failures.len(),
        failures[..failures.len().min(30)].join("\n")
    );
}

fn finite(r: &SolveReport, local: &[Transform]) -> bool {
    r.position_error.is_finite() && local.iter().all(Transform::is_finite)
}

#[test]
fn pinv_reaches_every_reachable_target_from_every_start() {
    let (mut failures, mut iterations, mut worst, mut solves) = (Vec::new(), 0u64, 0, 0u32);
    for start in starts() {
        for t in reachable() {
            let (r, local) = pinv(start, t);
            solves += 1;
            iterations += u64::from(r.iterations);
            worst = worst.max(r.iterations);
            if !finite(&r, &local) || !r.reached || r.position_error > 1e-4 {
                failures.push(format!(
                    "start {start:?} target {t}: error {} after {} iterations",
                    r.position_error, r.iterations
                ));
            }
        }
    }
    eprintln!(
        "pinv planar grid: {} of {solves} reached, mean iterations {:.1}, most {worst}",
        solves as usize - failures.len(),
        iterations as f64 / f64::from(solves)
    );
    check_all(&failures, "reachable targets");
}

#[test]
fn pinv_stretches_or_folds_towards_every_unreachable_target_from_every_start() {
    let (mut failures, mut iterations, mut solves) = (Vec::new(), 0u64, 0u32);
    for start in starts() {
        for t in unreachable() {
            let (r, local) = pinv(start, t);
            let stretched = stretched_distance(t);
            iterations += u64::from(r.iterations);
            solves += 1;
            if !finite(&r, &local) || r.reached || (r.position_error - stretched).abs() > 1e-3 {
                failures.push(format!(
                    "start {start:?} target {t}: error {} (stretched {stretched}) after {} iterations",
                    r.position_error, r.iterations
                ));
            }
        }
    }
    eprintln!(
        "pinv planar grid, unreachable: {} of {solves} within 1 mm, mean iterations {:.1}",
        solves as usize - failures.len(),
        iterations as f64 / f64::from(solves)
    );
    check_all(&failures, "unreachable targets");
}

#[test]
fn pinv_solves_the_issues_two_cases_from_the_straight_start() {
    // Reachable: it used to fold the elbow and stall 1.04 m away.
    let (r, local) = pinv([0.0, 0.0], Vec3::new(-0.8, -0.08, 0.0));
    assert!(finite(&r, &local), "{r:?}");
    assert!(r.reached && r.position_error <= 1e-4, "{r:?}");
    // Unreachable: it used to stop 0.986 m away instead of the stretched 0.940.
    let t = Vec3::new(2.4, 1.1, 0.0);
    let (r, local) = pinv([0.0, 0.0], t);
    let stretched = t.length() - OUTER;
    assert!(finite(&r, &local), "{r:?}");
    assert!(
        !r.reached && (r.position_error - stretched).abs() <= 1e-4,
        "{r:?}, stretched {stretched}"
    );
}
