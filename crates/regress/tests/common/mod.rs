//! Synthetic "character" images drawn in code for the comparison and runner tests.
#![allow(dead_code)]

use image::{Rgba, RgbaImage};

/// What to draw: a shaded disc (the body) with a thin capsule (a limb) hanging from it.
#[derive(Clone, Copy, Debug)]
pub struct Figure {
    /// Image size in pixels.
    pub size: u32,
    /// Offset of the whole drawing in pixels (x, y): a camera move.
    pub offset: (f32, f32),
    /// Limb angle in degrees from +x, clockwise in image space (y down).
    pub limb_degrees: f32,
    /// Body base colour (sRGB 0..255).
    pub body: [f32; 3],
    /// Limb colour (sRGB 0..255).
    pub limb: [f32; 3],
    /// Background; alpha 0 for a transparent render.
    pub background: [u8; 4],
}

impl Default for Figure {
    fn default() -> Self {
        Self {
            size: 128,
            offset: (0.0, 0.0),
            limb_degrees: 60.0,
            body: [200.0, 120.0, 60.0],
            limb: [60.0, 110.0, 190.0],
            background: [40, 44, 52, 255],
        }
    }
}

fn capsule_distance(p: (f32, f32), a: (f32, f32), b: (f32, f32)) -> f32 {
    let (px, py) = (p.0 - a.0, p.1 - a.1);
    let (bx, by) = (b.0 - a.0, b.1 - a.1);
    let t = ((px * bx + py * by) / (bx * bx + by * by)).clamp(0.0, 1.0);
    let (dx, dy) = (px - bx * t, py - by * t);
    (dx * dx + dy * dy).sqrt()
}

/// Sample colour (straight RGBA, 0..255 floats) at a point, or None for background.
fn sample(f: &Figure, x: f32, y: f32) -> Option<[f32; 3]> {
    let s = f.size as f32;
    let (x, y) = (x - f.offset.0, y - f.offset.1);
    let centre = (s * 0.45, s * 0.4);
    let radius = s * 0.2;
    // The limb: a 3 px wide capsule from the body's edge, 0.35 * size long.
    let a = f.limb_degrees.to_radians();
    let pivot = (centre.0 + radius * 0.8, centre.1 + radius * 0.5);
    let tip = (pivot.0 + a.cos() * s * 0.35, pivot.1 + a.sin() * s * 0.35);
    if capsule_distance((x, y), pivot, tip) <= 1.5 {
        return Some(f.limb);
    }
    let (dx, dy) = ((x - centre.0) / radius, (y - centre.1) / radius);
    let d2 = dx * dx + dy * dy;
    if d2 <= 1.0 {
        // Lambert shading of a sphere lit from the upper left.
        let nz = (1.0 - d2).sqrt();
        let light = (-0.4f32, -0.5f32, 0.77f32);
        let len = (light.0 * light.0 + light.1 * light.1 + light.2 * light.2).sqrt();
        let lambert = ((dx * light.0 + dy * light.1 + nz * light.2) / len).max(0.0);
        let k = 0.25 + 0.75 * lambert;
        return Some([f.body[0] * k, f.body[1] * k, f.body[2] * k]);
    }
    None
}

/// Draws `f` with 4×4 supersampling (anti-aliased edges, coverage in alpha when the
/// background is transparent).
pub fn draw(f: &Figure) -> RgbaImage {
    const N: u32 = 4;
    let bg = f.background;
    RgbaImage::from_fn(f.size, f.size, |px, py| {
        let mut colour = [0.0f32; 3];
        let mut covered = 0.0f32;
        for sy in 0..N {
            for sx in 0..N {
                let x = px as f32 + (sx as f32 + 0.5) / N as f32;
                let y = py as f32 + (sy as f32 + 0.5) / N as f32;
                if let Some(c) = sample(f, x, y) {
                    for i in 0..3 {
                        colour[i] += c[i];
                    }
                    covered += 1.0;
                }
            }
        }
        let total = (N * N) as f32;
        let coverage = covered / total;
        if bg[3] == 0 {
            if covered == 0.0 {
                return Rgba([0, 0, 0, 0]);
            }
            let c = colour.map(|v| (v / covered).round() as u8);
            Rgba([c[0], c[1], c[2], (coverage * 255.0).round() as u8])
        } else {
            let c: Vec<u8> = (0..3)
                .map(|i| ((colour[i] + f32::from(bg[i]) * (total - covered)) / total).round() as u8)
                .collect();
            Rgba([c[0], c[1], c[2], 255])
        }
    })
}

/// A tiny deterministic generator (SplitMix64) for noise with a fixed seed.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// Adds -1, 0 or +1 (out of 255) to every colour channel of every pixel (seeded), the
/// kind of change a different rasteriser rounding gives.
pub fn add_noise(img: &RgbaImage, seed: u64) -> RgbaImage {
    let mut rng = SplitMix(seed);
    let mut out = img.clone();
    for p in out.pixels_mut() {
        for c in 0..3 {
            let d = (rng.next_u64() % 3) as i16 - 1;
            p[c] = (i16::from(p[c]) + d).clamp(0, 255) as u8;
        }
    }
    out
}
