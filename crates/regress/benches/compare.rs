//! Cost of one comparison (FLIP + statistics) at typical golden sizes, for images that are
//! not byte-identical (the identical fast path is a memcmp).

use criterion::{Criterion, criterion_group, criterion_main};
use image::{Rgba, RgbaImage};
use puppetry_regress::{Thresholds, compare};

/// A disc on a dark background; `shift` moves it sideways by that many pixels.
fn disc(size: u32, shift: f32) -> RgbaImage {
    let c = size as f32 * 0.5;
    let r = size as f32 * 0.3;
    RgbaImage::from_fn(size, size, |x, y| {
        let (dx, dy) = (x as f32 + 0.5 - c - shift, y as f32 + 0.5 - c);
        if dx * dx + dy * dy <= r * r {
            let k = (1.0 - (dx * dx + dy * dy) / (r * r)).sqrt();
            Rgba([(60.0 + 180.0 * k) as u8, (40.0 + 100.0 * k) as u8, 30, 255])
        } else {
            Rgba([40, 44, 52, 255])
        }
    })
}

fn bench(c: &mut Criterion) {
    for size in [256u32, 1024] {
        let a = disc(size, 0.0);
        let b = disc(size, 1.0);
        c.bench_function(&format!("compare {size}x{size}"), |bench| {
            bench.iter(|| compare(&b, &a, Thresholds::default()).map(|c| c.passed))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
