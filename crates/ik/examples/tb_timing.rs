use glam::{Quat, Vec3};
use puppetry_ik::TwoBoneJob;
use std::hint::black_box;
fn main() {
    let job = TwoBoneJob { start_position: Vec3::ZERO, start_rotation: Quat::IDENTITY, mid_position: Vec3::X, mid_rotation: Quat::IDENTITY, end_position: Vec3::new(1.0, 1.0, 0.0), target: Vec3::ZERO, pole: Some(Vec3::Z), mid_axis: None, start_axis: None, soft: None, weight: 1.0, flip: false };
    let targets: Vec<Vec3> = (0..1024).map(|i| Vec3::new((i as f32 * 0.37).sin() * 1.5, (i as f32 * 0.91).cos() * 1.5, (i as f32 * 1.3).sin())).collect();
    for _ in 0..3 {
        let t0 = std::time::Instant::now();
        let mut acc = Quat::IDENTITY;
        for k in 0..4_000_000usize {
            let s = black_box(TwoBoneJob { target: targets[k & 1023], ..job }).run();
            acc = acc + s.start_correction;
        }
        black_box(acc);
        println!("{:.1} ns", t0.elapsed().as_nanos() as f64 / 4e6);
    }
}
