//! Draws `docs/ik-convergence.png`: mean error against iteration budget, one line per
//! solver, on the chain7 and arm7-6d workloads (`../shared/BENCHMARKS.md`), cold starts.
//!
//! `cargo run -p puppetry-ik --example convergence --release [-- OUT.png]`
//!
//! Text is drawn with a TrueType font read at run time (DejaVu Sans from the system font
//! folders, or the file named by `PUPPETRY_FONT`).

#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use plotters::prelude::*;
use plotters::style::FontStyle;
use puppetry_ik::{ChainResult, IkContext, SolveSettings, Solver};

const SOLVERS: [(Solver, RGBColor); 6] = [
    (Solver::Ccd, RGBColor(230, 120, 20)),
    (Solver::Fabrik, RGBColor(40, 150, 60)),
    (Solver::JacobianTranspose, RGBColor(150, 150, 150)),
    (Solver::PseudoInverse, RGBColor(140, 70, 180)),
    (Solver::DampedLeastSquares, RGBColor(30, 90, 200)),
    (Solver::SelectivelyDamped, RGBColor(200, 40, 60)),
];

const MAX_ITER: u32 = 60;

/// Mean over the cases of the error after `k` iterations, for k = 0..=MAX_ITER. The error is
/// the position error plus, for 6-D targets, the orientation error times the chain length.
fn curve(w: &Workload, solver: Solver, settings: &SolveSettings, length: f32) -> Vec<(f32, f32)> {
    let mut ctx = IkContext::new();
    let mut local = w.start.clone();
    let mut model = w.start_model.clone();
    let mut results = vec![ChainResult::default(); w.chains.len()];
    (0..=MAX_ITER)
        .map(|k| {
            let mut sum = 0.0f64;
            for case in 0..w.targets.len() {
                let mut problems = w.problems(case, solver, k);
                for p in &mut problems {
                    // Run every budget to the end: no early stop at the tolerance.
                    p.tolerance = 0.0;
                    p.orientation_tolerance = 0.0;
                }
                local.copy_from_slice(&w.start);
                model.copy_from_slice(&w.start_model);
                ctx.solve_into(
                    &w.skeleton,
                    &w.kinds,
                    &mut local,
                    &mut model,
                    &problems,
                    settings,
                    &mut results,
                )
                .expect("workload solves");
                let r = &results[0];
                sum += f64::from(r.position_error + r.orientation_error.unwrap_or(0.0) * length);
            }
            (k as f32, ((sum / w.targets.len() as f64) as f32).max(1e-7))
        })
        .collect()
}

fn load_font() -> Result<(), String> {
    let candidates = [
        std::env::var("PUPPETRY_FONT").unwrap_or_default(),
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf".to_owned(),
        "/usr/share/fonts/TTF/DejaVuSans.ttf".to_owned(),
        "/usr/share/fonts/dejavu/DejaVuSans.ttf".to_owned(),
    ];
    for path in candidates.iter().filter(|p| !p.is_empty()) {
        if let Ok(bytes) = std::fs::read(path) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            return plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                .map_err(|_| format!("{path}: not a usable TrueType font"));
        }
    }
    Err("no font found: set PUPPETRY_FONT to a .ttf file".to_owned())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    load_font()?;
    let out = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/ik-convergence.png").to_owned()
    });
    if let Some(dir) = std::path::Path::new(&out).parent() {
        std::fs::create_dir_all(dir)?;
    }
    let panels = [
        (
            chain_workload("chain7", 7, 100, 7),
            SolveSettings::default(),
            7.0,
            "chain7: 7 unit links, 3-DOF joints, position targets",
        ),
        (
            arm7_workload(100, 76),
            SolveSettings::default(),
            2.1,
            "arm7-6d: 7 hinges, 6-D targets (error = m + L·rad)",
        ),
    ];
    let root = BitMapBackend::new(&out, (1400, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, 2));
    for (area, (w, settings, length, title)) in areas.iter().zip(&panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0f32..MAX_ITER as f32, (1e-6f32..10f32).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("iteration budget")
            .y_desc("mean error (metres)")
            .label_style(("sans-serif", 14))
            .draw()?;
        for (solver, color) in SOLVERS {
            let points = curve(w, solver, settings, *length);
            println!(
                "{} {}: error after 5 / 20 / 60 iterations = {:.2e} / {:.2e} / {:.2e}",
                w.name, solver, points[5].1, points[20].1, points[60].1
            );
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(2)))?
                .label(solver.name())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    root.present()?;
    println!("wrote {out}");
    Ok(())
}
