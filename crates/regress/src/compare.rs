//! Image comparison: byte-identical fast path, then FLIP over the whole image and over the
//! foreground, plus a count of pixels off by more than [`OFF_TOLERANCE`].
//!
//! ```text
//!  expected ─┐                          ┌─▶ whole-image stats  (mean, percentile, max)
//!            ├─ same bytes? ── yes ─▶ pass
//!  actual ───┘        │ no
//!                     ▼
//!        composite over black (and white, if any alpha < 255)
//!                     ▼
//!        nv-flip error map (per pixel, 0..1; max of the two composites)
//!                     ├───────────────────────┴─▶ foreground stats (mask below)
//!                     └─▶ heat map (magma LUT)
//! ```
//!
//! # Foreground
//! A pixel is *foreground* when either image covers it:
//! 1. Each image's background colour is the most frequent of its four corner pixels
//!    (ties broken in the order top-left, top-right, bottom-left, bottom-right).
//! 2. If both background colours have alpha 0 (a transparent render), a pixel is foreground
//!    when its alpha is above 0 in either image.
//! 3. Otherwise a pixel is foreground when, in either image, it differs from that image's own
//!    background colour by more than [`OFF_TOLERANCE`] in any RGBA channel.
//!
//! The FLIP error map is always computed over the whole image (FLIP filters spatially, so a
//! crop would change values at its edge); the foreground statistics are the same error map
//! restricted to the foreground pixels. An empty foreground has all statistics 0. Everything
//! drawn counts as foreground, a floor included: suites judging the character alone render
//! without the floor or on a transparent background.
//!
//! # Pass rule
//! A comparison passes when the images are byte-identical, or when the mean *and* the chosen
//! percentile of the error are at most the thresholds for both the whole image and the
//! foreground. The foreground usually binds: a small character in a large frame dilutes the
//! whole-image mean.

use image::{Rgba, RgbaImage};

/// A pixel counts as "off" when some RGBA channel differs by more than this many 1/255 steps.
pub const OFF_TOLERANCE: u8 = 2;

/// FLIP thresholds: a comparison passes when both statistics are at or below them.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Thresholds {
    /// Largest accepted mean FLIP error (0..1), over the whole image and over the foreground.
    pub mean: f32,
    /// Largest accepted FLIP error at [`Thresholds::percentile`] (0..1). Named after the
    /// default percentile, 0.99.
    pub p99: f32,
    /// The percentile checked against `p99`, as a fraction in (0, 1]; default 0.99.
    pub percentile: f32,
}

impl Default for Thresholds {
    /// `mean = 0.02`, `p99 = 0.05` at the 0.99 percentile. On the synthetic figures of the
    /// tests, dense ±1/255 noise measures at most mean 0.018 / p99 0.037, while a 2° limb
    /// rotation, a 5/255 colour shift or a quarter-pixel move measure at least foreground mean
    /// 0.024 / p99 0.10 (docs/regression-testing.md has the table and the lavapipe calibration).
    fn default() -> Self {
        Self {
            mean: 0.02,
            p99: 0.05,
            percentile: 0.99,
        }
    }
}

impl Thresholds {
    /// Checks that the limits are finite and non-negative and the percentile is in (0, 1].
    pub fn validate(&self) -> Result<(), CompareError> {
        let ok = self.mean.is_finite()
            && self.mean >= 0.0
            && self.p99.is_finite()
            && self.p99 >= 0.0
            && self.percentile.is_finite()
            && self.percentile > 0.0
            && self.percentile <= 1.0;
        if ok {
            Ok(())
        } else {
            Err(CompareError::BadThresholds { thresholds: *self })
        }
    }
}

/// Why two images could not be compared.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// The images have different sizes (in pixels); re-render at the golden's size or update it.
    #[error(
        "size mismatch: actual is {actual_width}x{actual_height}, expected is {expected_width}x{expected_height}"
    )]
    SizeMismatch {
        /// Width of the actual image in pixels.
        actual_width: u32,
        /// Height of the actual image in pixels.
        actual_height: u32,
        /// Width of the expected image in pixels.
        expected_width: u32,
        /// Height of the expected image in pixels.
        expected_height: u32,
    },
    /// A threshold is negative or not finite, or the percentile is outside (0, 1].
    #[error(
        "bad thresholds: mean {}, p99 {}, percentile {} (need finite values >= 0 and a percentile in (0, 1])",
        thresholds.mean, thresholds.p99, thresholds.percentile
    )]
    BadThresholds {
        /// The rejected thresholds.
        thresholds: Thresholds,
    },
}

/// Statistics of the FLIP error (0..1 per pixel) over a set of pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FlipStats {
    /// Mean error over the set.
    pub mean: f32,
    /// Error at the thresholds' percentile (nearest rank: the smallest value with at least that
    /// fraction of the set at or below it).
    pub percentile: f32,
    /// Largest error in the set.
    pub max: f32,
    /// Number of pixels in the set.
    pub pixels: u64,
}

impl FlipStats {
    fn of(values: &mut [f32], percentile: f32) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let sum: f64 = values.iter().map(|&v| f64::from(v)).sum();
        let max = values.iter().copied().fold(0.0, f32::max);
        let n = values.len();
        let rank = ((f64::from(percentile) * n as f64).ceil() as usize).clamp(1, n);
        // Linear-time selection: the rank-th smallest value, without sorting everything.
        let (_, &mut at_rank, _) = values.select_nth_unstable_by(rank - 1, f32::total_cmp);
        Self {
            mean: (sum / n as f64) as f32,
            percentile: at_rank,
            max,
            pixels: n as u64,
        }
    }

    fn within(&self, t: &Thresholds) -> bool {
        self.mean <= t.mean && self.percentile <= t.p99
    }
}

/// The result of comparing an actual image with an expected (golden) one.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    /// Width of both images in pixels.
    pub width: u32,
    /// Height of both images in pixels.
    pub height: u32,
    /// True when the RGBA bytes are identical (FLIP was not run; all statistics are 0).
    pub identical: bool,
    /// FLIP statistics over every pixel.
    pub whole: FlipStats,
    /// FLIP statistics over the foreground pixels (see the module docs).
    pub foreground: FlipStats,
    /// Pixels where some RGBA channel differs by more than [`OFF_TOLERANCE`].
    pub pixels_off: u64,
    /// Largest difference in any channel of any pixel, in 1/255 steps.
    pub max_channel_diff: u8,
    /// The thresholds the comparison was judged against.
    pub thresholds: Thresholds,
    /// Whether the comparison passed (see the module docs).
    pub passed: bool,
    /// Per-pixel FLIP error, row-major from the top left; empty when identical.
    #[serde(skip)]
    pub error_map: Vec<f32>,
}

impl Comparison {
    /// Why the comparison failed, one line per exceeded limit; empty when it passed.
    #[must_use]
    pub fn failure_reasons(&self) -> Vec<String> {
        let t = &self.thresholds;
        let pct = percent_label(t.percentile);
        let mut out = Vec::new();
        for (what, s) in [
            ("whole-image", &self.whole),
            ("foreground", &self.foreground),
        ] {
            if s.mean > t.mean {
                out.push(format!("{what} mean {:.5} > {:.5}", s.mean, t.mean));
            }
            if s.percentile > t.p99 {
                out.push(format!("{what} {pct} {:.5} > {:.5}", s.percentile, t.p99));
            }
        }
        out
    }

    /// How far past its thresholds this comparison is: the largest of statistic / limit over
    /// the four checked statistics (above 1 fails). Used to sort reports worst first.
    #[must_use]
    pub fn badness(&self) -> f32 {
        let t = &self.thresholds;
        let ratio = |v: f32, limit: f32| {
            if limit > 0.0 {
                v / limit
            } else if v > 0.0 {
                f32::MAX
            } else {
                0.0
            }
        };
        [
            ratio(self.whole.mean, t.mean),
            ratio(self.whole.percentile, t.p99),
            ratio(self.foreground.mean, t.mean),
            ratio(self.foreground.percentile, t.p99),
        ]
        .into_iter()
        .fold(0.0, f32::max)
    }

    /// The FLIP error as an opaque heat map with nv-flip's magma colour map (black = no error).
    #[must_use]
    pub fn heat_map(&self) -> RgbaImage {
        let lut = nv_flip::magma_lut().to_vec();
        let colour = |v: f32| {
            let i = (v.clamp(0.0, 1.0) * 255.0).round() as usize * 3;
            Rgba([lut[i], lut[i + 1], lut[i + 2], 255])
        };
        let mut out = RgbaImage::from_pixel(self.width, self.height, colour(0.0));
        for (p, &v) in out.pixels_mut().zip(&self.error_map) {
            *p = colour(v);
        }
        out
    }

    /// One-paragraph human-readable statistics, as `puppetry diff` and `puppetry test` print.
    #[must_use]
    pub fn summary(&self) -> String {
        let pct = percent_label(self.thresholds.percentile);
        if self.identical {
            return format!("{}x{}: identical bytes", self.width, self.height);
        }
        format!(
            "{}x{}: whole mean {:.5} {pct} {:.5} max {:.5}; foreground ({} px) mean {:.5} {pct} {:.5} max {:.5}; \
             {} px off by > {}/255 (max {}/255); limits mean {:.5} {pct} {:.5}",
            self.width,
            self.height,
            self.whole.mean,
            self.whole.percentile,
            self.whole.max,
            self.foreground.pixels,
            self.foreground.mean,
            self.foreground.percentile,
            self.foreground.max,
            self.pixels_off,
            OFF_TOLERANCE,
            self.max_channel_diff,
            self.thresholds.mean,
            self.thresholds.p99,
        )
    }
}

/// `0.99` → `p99`, `0.995` → `p99.5`.
#[must_use]
pub fn percent_label(percentile: f32) -> String {
    format!("p{}", (f64::from(percentile) * 1000.0).round() / 10.0)
}

/// Compares `actual` with `expected` (the reference) under `thresholds`.
///
/// Byte-identical images pass without running FLIP. Otherwise see the module docs for the
/// foreground mask and the pass rule.
pub fn compare(
    actual: &RgbaImage,
    expected: &RgbaImage,
    thresholds: Thresholds,
) -> Result<Comparison, CompareError> {
    thresholds.validate()?;
    if actual.dimensions() != expected.dimensions() {
        return Err(CompareError::SizeMismatch {
            actual_width: actual.width(),
            actual_height: actual.height(),
            expected_width: expected.width(),
            expected_height: expected.height(),
        });
    }
    let (width, height) = actual.dimensions();
    if actual.as_raw() == expected.as_raw() {
        let n = u64::from(width) * u64::from(height);
        let fg = foreground_mask(actual, expected)
            .iter()
            .filter(|&&f| f)
            .count() as u64;
        return Ok(Comparison {
            width,
            height,
            identical: true,
            whole: FlipStats {
                pixels: n,
                ..FlipStats::default()
            },
            foreground: FlipStats {
                pixels: fg,
                ..FlipStats::default()
            },
            pixels_off: 0,
            max_channel_diff: 0,
            thresholds,
            passed: true,
            error_map: Vec::new(),
        });
    }

    let error_map = flip_error_map(actual, expected);
    let mask = foreground_mask(actual, expected);
    let mut all = error_map.clone();
    let mut fg: Vec<f32> = error_map
        .iter()
        .zip(&mask)
        .filter_map(|(&e, &m)| m.then_some(e))
        .collect();
    let whole = FlipStats::of(&mut all, thresholds.percentile);
    let foreground = FlipStats::of(&mut fg, thresholds.percentile);

    let mut pixels_off = 0;
    let mut max_channel_diff = 0;
    for (a, e) in actual.pixels().zip(expected.pixels()) {
        let d =
            a.0.iter()
                .zip(e.0)
                .map(|(&x, y)| x.abs_diff(y))
                .max()
                .unwrap_or(0);
        max_channel_diff = max_channel_diff.max(d);
        if d > OFF_TOLERANCE {
            pixels_off += 1;
        }
    }
    let passed = whole.within(&thresholds) && foreground.within(&thresholds);
    Ok(Comparison {
        width,
        height,
        identical: false,
        whole,
        foreground,
        pixels_off,
        max_channel_diff,
        thresholds,
        passed,
        error_map,
    })
}

/// Per-pixel FLIP error of `actual` against `expected`, row-major.
///
/// FLIP compares RGB, so RGBA is composited over opaque black; if any pixel of either image is
/// not opaque, it is also composited over white and the per-pixel maximum of the two maps is
/// taken, so a change in coverage shows whatever the colour.
fn flip_error_map(actual: &RgbaImage, expected: &RgbaImage) -> Vec<f32> {
    let (w, h) = actual.dimensions();
    let run = |backdrop: u8| {
        let reference = nv_flip::FlipImageRgb8::with_data(w, h, &composite(expected, backdrop));
        let test = nv_flip::FlipImageRgb8::with_data(w, h, &composite(actual, backdrop));
        nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec()
    };
    let mut map = run(0);
    let translucent = actual.pixels().chain(expected.pixels()).any(|p| p[3] < 255);
    if translucent {
        for (m, v) in map.iter_mut().zip(run(255)) {
            *m = m.max(v);
        }
    }
    // FLIP's values are in 0..1; guard against a NaN from the C++ side anyway.
    for m in &mut map {
        if !m.is_finite() {
            *m = 1.0;
        }
    }
    map
}

/// RGB8 bytes of `image` composited (straight alpha, in sRGB values) over a grey `backdrop`.
fn composite(image: &RgbaImage, backdrop: u8) -> Vec<u8> {
    let mut out = Vec::with_capacity(image.as_raw().len() / 4 * 3);
    for p in image.pixels() {
        let a = u32::from(p[3]);
        for c in 0..3 {
            let v = (u32::from(p[c]) * a + u32::from(backdrop) * (255 - a) + 127) / 255;
            out.push(v as u8);
        }
    }
    out
}

/// The background colour of `image`: the most frequent of its four corners (ties in the order
/// top-left, top-right, bottom-left, bottom-right).
#[must_use]
pub fn background_colour(image: &RgbaImage) -> Rgba<u8> {
    let (w, h) = image.dimensions();
    let corners = [
        *image.get_pixel(0, 0),
        *image.get_pixel(w - 1, 0),
        *image.get_pixel(0, h - 1),
        *image.get_pixel(w - 1, h - 1),
    ];
    let count = |c: &Rgba<u8>| corners.iter().filter(|&x| x == c).count();
    let mut best = corners[0];
    for c in &corners[1..] {
        if count(c) > count(&best) {
            best = *c;
        }
    }
    best
}

/// The foreground mask (row-major, true = foreground) of two same-sized images, as defined in
/// the module docs.
///
/// # Panics
/// If the images differ in size ([`compare`] checks this first).
#[must_use]
pub fn foreground_mask(actual: &RgbaImage, expected: &RgbaImage) -> Vec<bool> {
    assert_eq!(actual.dimensions(), expected.dimensions());
    let bg_a = background_colour(actual);
    let bg_e = background_colour(expected);
    let transparent = bg_a[3] == 0 && bg_e[3] == 0;
    let differs = |p: &Rgba<u8>, bg: &Rgba<u8>| {
        p.0.iter()
            .zip(bg.0)
            .any(|(&x, y)| x.abs_diff(y) > OFF_TOLERANCE)
    };
    actual
        .pixels()
        .zip(expected.pixels())
        .map(|(a, e)| {
            if transparent {
                a[3] > 0 || e[3] > 0
            } else {
                differs(a, &bg_a) || differs(e, &bg_e)
            }
        })
        .collect()
}

/// Expected | actual | heat map, side by side (width 3W + 2 gaps of 4 px, height H). The gaps
/// are transparent.
#[must_use]
pub fn side_by_side(expected: &RgbaImage, actual: &RgbaImage, heat_map: &RgbaImage) -> RgbaImage {
    const GAP: u32 = 4;
    let w = expected.width().max(actual.width()).max(heat_map.width());
    let h = expected
        .height()
        .max(actual.height())
        .max(heat_map.height());
    let mut out = RgbaImage::new(3 * w + 2 * GAP, h);
    for (i, img) in [expected, actual, heat_map].into_iter().enumerate() {
        let x0 = i as u32 * (w + GAP);
        for (x, y, p) in img.enumerate_pixels() {
            out.put_pixel(x0 + x, y, *p);
        }
    }
    out
}
