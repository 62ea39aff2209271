//! Criterion benchmarks on the workloads of `../shared/BENCHMARKS.md`: twobone, chain7,
//! chain30, arm7-6d and fullbody4, per solver. Besides criterion's timings each workload
//! prints the share of targets reached and the mean iterations, and appends them to
//! `target/ik-bench-stats.txt`.

#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Quat, Vec3};
use puppetry_ik::{ChainResult, IkContext, SolveSettings, Solver, TwoBoneJob};
use std::hint::black_box;
use std::io::Write;

const CASES: usize = 1000;

fn record(line: &str) {
    if std::env::var_os("IK_BENCH_NO_STATS").is_some() {
        return;
    }
    println!("{line}");
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../target/ik-bench-stats.txt"
    );
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
    {
        let _ = writeln!(f, "{line}");
    }
}

fn twobone(c: &mut Criterion) {
    // Two unit bones; random targets uniform in [−1.5, 1.5]³; a pole vector as in ozz.
    let mut rng = Rng(1);
    let targets: Vec<Vec3> = (0..CASES).map(|_| rng.vec3(-1.5, 1.5)).collect();
    let job = TwoBoneJob {
        start_position: Vec3::ZERO,
        start_rotation: Quat::IDENTITY,
        mid_position: Vec3::X,
        mid_rotation: Quat::IDENTITY,
        end_position: Vec3::new(1.0, 1.0, 0.0),
        target: Vec3::ZERO,
        pole: Some(Vec3::new(0.0, 0.0, 1.0)),
        mid_axis: None,
        start_axis: None,
        soft: None,
        weight: 1.0,
        flip: false,
    };
    let reached = targets
        .iter()
        .filter(|&&t| TwoBoneJob { target: t, ..job }.run().reached)
        .count();
    record(&format!(
        "twobone job: reached {:.1} % (targets outside reach count as not reached)",
        100.0 * reached as f64 / CASES as f64
    ));
    let mut i = 0;
    c.bench_function("twobone/job", |b| {
        b.iter(|| {
            // A wrapping index, not `i % CASES`: a 64-bit division would cost a fair share
            // of the solve it is measuring.
            let t = targets[i];
            i = if i + 1 == CASES { 0 } else { i + 1 };
            black_box(
                TwoBoneJob {
                    target: t,
                    ..*black_box(&job)
                }
                .run(),
            )
        })
    });
    // The same through the full solve (validation, clamping, write-back, local→model).
    let skeleton = serial("t", Vec3::ZERO, &[Vec3::X, Vec3::new(0.0, 1.0, 0.0)]);
    let kinds = vec![puppetry_rig::JointKind::Free; 3];
    let start = skeleton.rest_pose().to_vec();
    let start_model = model_of(&skeleton, &start);
    let chain = puppetry_ik::Chain::from_names(&skeleton, "t0", "t2").unwrap();
    let problems: Vec<_> = targets
        .iter()
        .map(|&t| {
            [puppetry_ik::IkProblem::new(
                chain.clone(),
                puppetry_ik::Target::position(t).with_pole(Vec3::Z),
                Solver::TwoBone,
            )]
        })
        .collect();
    let mut ctx = IkContext::new();
    let (mut local, mut model) = (start.clone(), start_model.clone());
    let mut results = [ChainResult::default()];
    let settings = SolveSettings::default();
    let mut i = 0;
    c.bench_function("twobone/solve", |b| {
        b.iter(|| {
            local.copy_from_slice(&start);
            model.copy_from_slice(&start_model);
            ctx.solve_into(
                &skeleton,
                &kinds,
                &mut local,
                &mut model,
                &problems[i % CASES],
                &settings,
                &mut results,
            )
            .unwrap();
            i += 1;
            black_box(results[0])
        })
    });
}

fn bench_workload(
    c: &mut Criterion,
    w: &Workload,
    solvers: &[Solver],
    budget: u32,
    settings: &SolveSettings,
) {
    let mut group = c.benchmark_group(w.name);
    for &solver in solvers {
        // IK_BENCH_NO_STATS=1 skips the reach statistics (for profiling one benchmark).
        let (share, iterations, error) = if std::env::var_os("IK_BENCH_NO_STATS").is_some() {
            (f64::NAN, f64::NAN, f64::NAN)
        } else {
            run_workload(w, solver, budget, settings)
        };
        record(&format!(
            "{} {}: reached {:.1} %, mean iterations {:.1}, mean position error {:.2e} (budget {budget}, restarts {})",
            w.name,
            solver,
            share * 100.0,
            iterations,
            error,
            settings.restarts
        ));
        let problems: Vec<_> = (0..w.targets.len())
            .map(|case| w.problems(case, solver, budget))
            .collect();
        let mut ctx = IkContext::new();
        let (mut local, mut model) = (w.start.clone(), w.start_model.clone());
        let mut results = vec![ChainResult::default(); w.chains.len()];
        let mut i = 0;
        group.bench_function(solver.name(), |b| {
            b.iter(|| {
                local.copy_from_slice(&w.start);
                model.copy_from_slice(&w.start_model);
                ctx.solve_into(
                    &w.skeleton,
                    &w.kinds,
                    &mut local,
                    &mut model,
                    &problems[i % problems.len()],
                    settings,
                    &mut results,
                )
                .unwrap();
                i += 1;
                black_box(results[0])
            })
        });
    }
    group.finish();
}

const ITERATIVE: [Solver; 6] = [
    Solver::Ccd,
    Solver::Fabrik,
    Solver::JacobianTranspose,
    Solver::PseudoInverse,
    Solver::DampedLeastSquares,
    Solver::SelectivelyDamped,
];

fn chains(c: &mut Criterion) {
    let settings = SolveSettings::default();
    bench_workload(
        c,
        &chain_workload("chain7", 7, CASES, 7),
        &ITERATIVE,
        100,
        &settings,
    );
    bench_workload(
        c,
        &chain_workload("chain30", 30, CASES, 30),
        &ITERATIVE,
        100,
        &settings,
    );
}

fn arm(c: &mut Criterion) {
    // Cold start from the home pose, no restarts.
    let settings = SolveSettings::default();
    bench_workload(c, &arm7_workload(CASES, 76), &ITERATIVE, 200, &settings);
}

fn fullbody(c: &mut Criterion) {
    let settings = SolveSettings::default();
    bench_workload(
        c,
        &fullbody_workload(CASES, 4, false),
        &ITERATIVE,
        100,
        &settings,
    );
    bench_workload(
        c,
        &fullbody_workload(CASES, 4, true),
        &[Solver::TwoBone],
        1,
        &settings,
    );
}

criterion_group!(benches, twobone, chains, arm, fullbody);
criterion_main!(benches);
