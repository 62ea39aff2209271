//! The comparison on synthetic renders: what must pass and what must fail under the default
//! thresholds.

mod common;

use common::{Figure, add_noise, draw};
use image::{Rgba, RgbaImage};
use puppetry_regress::{CompareError, Thresholds, compare, foreground_mask, side_by_side};

const BACKGROUNDS: [(&str, [u8; 4]); 3] = [
    ("dark", [40, 44, 52, 255]),
    ("light", [230, 230, 230, 255]),
    ("transparent", [0, 0, 0, 0]),
];

fn on(background: [u8; 4]) -> Figure {
    Figure {
        background,
        ..Figure::default()
    }
}

#[test]
fn image_against_itself_is_identical_and_passes() {
    for (name, bg) in BACKGROUNDS {
        let img = draw(&on(bg));
        let c = compare(&img, &img.clone(), Thresholds::default()).unwrap();
        assert!(c.identical && c.passed, "{name}");
        assert_eq!(
            (c.whole.mean, c.whole.percentile, c.whole.max),
            (0.0, 0.0, 0.0),
            "{name}"
        );
        assert_eq!(c.whole.pixels, 128 * 128, "{name}");
        // Disc of radius 25.6 px (area 2059) plus a 3 px x 45 px limb, partly inside the disc.
        assert!(
            (2100..2600).contains(&c.foreground.pixels),
            "{name}: {}",
            c.foreground.pixels
        );
        assert_eq!((c.pixels_off, c.max_channel_diff), (0, 0));
        assert!(c.failure_reasons().is_empty());
    }
}

/// Every deliberate change must fail under the defaults, with the foreground percentile at
/// least twice its limit (a real margin, not a near miss).
fn assert_fails(what: &str, changed: &Figure, base: &Figure) {
    let t = Thresholds::default();
    let c = compare(&draw(changed), &draw(base), t).unwrap();
    assert!(!c.identical && !c.passed, "{what}: {}", c.summary());
    assert!(
        c.foreground.percentile > 2.0 * t.p99,
        "{what}: {}",
        c.summary()
    );
    assert!(c.foreground.mean > t.mean, "{what}: {}", c.summary());
    let reasons = c.failure_reasons().join("; ");
    assert!(reasons.contains("foreground p99"), "{what}: {reasons}");
    assert!(c.badness() > 2.0, "{what}: badness {}", c.badness());
}

#[test]
fn limb_rotated_ten_degrees_fails() {
    for (name, bg) in BACKGROUNDS {
        let base = on(bg);
        let rotated = Figure {
            limb_degrees: base.limb_degrees + 10.0,
            ..base
        };
        assert_fails(&format!("{name} limb +10°"), &rotated, &base);
        let rotated = Figure {
            limb_degrees: base.limb_degrees - 10.0,
            ..base
        };
        assert_fails(&format!("{name} limb -10°"), &rotated, &base);
    }
}

#[test]
fn colour_shift_fails() {
    for (name, bg) in BACKGROUNDS {
        let base = on(bg);
        let shifted = Figure {
            body: [base.body[0] + 15.0, base.body[1] - 10.0, base.body[2]],
            ..base
        };
        assert_fails(&format!("{name} body colour"), &shifted, &base);
        let limb = Figure {
            limb: [base.limb[0] + 30.0, base.limb[1], base.limb[2] - 30.0],
            ..base
        };
        let c = compare(&draw(&limb), &draw(&base), Thresholds::default()).unwrap();
        assert!(!c.passed, "{name} limb colour: {}", c.summary());
    }
}

#[test]
fn half_pixel_shift_fails() {
    for (name, bg) in BACKGROUNDS {
        let base = on(bg);
        for offset in [(0.5, 0.0), (0.0, 0.5), (-0.5, 0.5)] {
            let moved = Figure { offset, ..base };
            assert_fails(&format!("{name} shift {offset:?}"), &moved, &base);
        }
    }
}

#[test]
fn one_level_noise_passes() {
    let t = Thresholds::default();
    for (name, bg) in BACKGROUNDS {
        let base = draw(&on(bg));
        for seed in [1, 7, 42] {
            let noisy = add_noise(&base, seed);
            let c = compare(&noisy, &base, t).unwrap();
            assert!(!c.identical, "{name} seed {seed}");
            assert!(c.passed, "{name} seed {seed}: {}", c.summary());
            assert_eq!(c.pixels_off, 0, "{name} seed {seed}");
            assert_eq!(c.max_channel_diff, 1, "{name} seed {seed}");
            // Margins measured when the defaults were chosen: mean <= 0.018, p99 <= 0.037.
            assert!(
                c.whole.mean < 0.9 * t.mean && c.foreground.mean < 0.9 * t.mean,
                "{}",
                c.summary()
            );
            assert!(c.whole.percentile < 0.8 * t.p99, "{}", c.summary());
            assert!(c.foreground.percentile < 0.8 * t.p99, "{}", c.summary());
        }
    }
}

#[test]
fn coverage_change_of_a_black_figure_on_transparent_is_seen() {
    // Black on transparent: composited over black alone the change would be invisible.
    let base = Figure {
        body: [0.0; 3],
        limb: [0.0; 3],
        background: [0, 0, 0, 0],
        ..Figure::default()
    };
    let moved = Figure {
        limb_degrees: base.limb_degrees + 10.0,
        ..base
    };
    let c = compare(&draw(&moved), &draw(&base), Thresholds::default()).unwrap();
    assert!(!c.passed, "{}", c.summary());
    assert!(c.foreground.max > 0.5, "{}", c.summary());
}

#[test]
fn different_sizes_are_a_typed_error() {
    let a = RgbaImage::new(8, 6);
    let b = RgbaImage::new(6, 8);
    assert_eq!(
        compare(&a, &b, Thresholds::default()).unwrap_err(),
        CompareError::SizeMismatch {
            actual_width: 8,
            actual_height: 6,
            expected_width: 6,
            expected_height: 8
        }
    );
}

#[test]
fn bad_thresholds_are_rejected() {
    let img = RgbaImage::new(4, 4);
    for t in [
        Thresholds {
            mean: -0.1,
            ..Thresholds::default()
        },
        Thresholds {
            p99: f32::NAN,
            ..Thresholds::default()
        },
        Thresholds {
            percentile: 0.0,
            ..Thresholds::default()
        },
        Thresholds {
            percentile: 1.5,
            ..Thresholds::default()
        },
    ] {
        assert!(
            matches!(
                compare(&img, &img, t),
                Err(CompareError::BadThresholds { .. })
            ),
            "{t:?}"
        );
    }
}

#[test]
fn pixels_off_counts_channels_beyond_two_levels() {
    let expected = RgbaImage::from_pixel(10, 10, Rgba([100, 100, 100, 255]));
    let mut actual = expected.clone();
    // Three pixels off by 3 (counted), two off by exactly 2 (not counted), one off by 40.
    for (x, d) in [(0u32, 3i16), (1, -3), (2, 3), (3, 2), (4, -2), (5, 40)] {
        let p = actual.get_pixel_mut(x, 5);
        p[1] = (i16::from(p[1]) + d) as u8;
    }
    let c = compare(&actual, &expected, Thresholds::default()).unwrap();
    assert_eq!(c.pixels_off, 4);
    assert_eq!(c.max_channel_diff, 40);
}

#[test]
fn foreground_is_coverage_on_transparent_backgrounds() {
    let mut a = RgbaImage::new(5, 5);
    let mut b = RgbaImage::new(5, 5);
    a.put_pixel(1, 1, Rgba([255, 0, 0, 1]));
    b.put_pixel(3, 2, Rgba([0, 0, 0, 255]));
    b.put_pixel(1, 1, Rgba([9, 9, 9, 9]));
    // Colour under alpha 0 is not coverage.
    a.put_pixel(4, 3, Rgba([200, 200, 200, 0]));
    let mask = foreground_mask(&a, &b);
    let set: Vec<usize> = (0..25).filter(|&i| mask[i]).collect();
    assert_eq!(set, vec![6, 13]);
}

#[test]
fn foreground_is_difference_from_each_images_own_background() {
    let bg_a = Rgba([10, 20, 30, 255]);
    let bg_b = Rgba([200, 200, 200, 255]);
    let mut a = RgbaImage::from_pixel(6, 4, bg_a);
    let mut b = RgbaImage::from_pixel(6, 4, bg_b);
    a.put_pixel(2, 1, Rgba([12, 22, 32, 255])); // within 2 levels: background
    a.put_pixel(3, 1, Rgba([13, 20, 30, 255])); // 3 levels: foreground
    b.put_pixel(4, 2, Rgba([0, 0, 0, 255]));
    // The top-left corner is covered in b, but three corners agree on the background.
    b.put_pixel(0, 0, Rgba([1, 2, 3, 255]));
    let mask = foreground_mask(&a, &b);
    let set: Vec<usize> = (0..24).filter(|&i| mask[i]).collect();
    assert_eq!(set, vec![0, 9, 16]);
    assert_eq!(puppetry_regress::compare::background_colour(&b), bg_b);
}

#[test]
fn empty_foreground_has_zero_foreground_statistics() {
    let a = RgbaImage::from_pixel(16, 16, Rgba([50, 50, 50, 255]));
    let b = RgbaImage::from_pixel(16, 16, Rgba([90, 50, 50, 255]));
    let c = compare(&a, &b, Thresholds::default()).unwrap();
    assert_eq!(c.foreground.pixels, 0);
    assert_eq!(c.foreground.mean, 0.0);
    // The whole image still sees the changed background.
    assert!(!c.passed && c.whole.mean > 0.05, "{}", c.summary());
}

#[test]
fn percentile_is_configurable() {
    let base = draw(&Figure::default());
    let moved = draw(&Figure {
        offset: (0.5, 0.0),
        ..Figure::default()
    });
    let p99 = compare(&moved, &base, Thresholds::default()).unwrap();
    let p50 = compare(
        &moved,
        &base,
        Thresholds {
            percentile: 0.5,
            ..Thresholds::default()
        },
    )
    .unwrap();
    let p100 = compare(
        &moved,
        &base,
        Thresholds {
            percentile: 1.0,
            ..Thresholds::default()
        },
    )
    .unwrap();
    assert!(p50.foreground.percentile < p99.foreground.percentile);
    assert_eq!(p100.foreground.percentile, p100.foreground.max);
    assert_eq!(p100.whole.percentile, p100.whole.max);
    assert_eq!(p50.whole.mean, p99.whole.mean);
    assert!(p50.failure_reasons().iter().all(|r| !r.contains("p99")));
    assert_eq!(puppetry_regress::compare::percent_label(0.995), "p99.5");
}

#[test]
fn heat_map_is_magma_black_where_equal_and_bright_where_changed() {
    let base = draw(&Figure::default());
    let moved = draw(&Figure {
        limb_degrees: 70.0,
        ..Figure::default()
    });
    let c = compare(&moved, &base, Thresholds::default()).unwrap();
    let heat = c.heat_map();
    assert_eq!(heat.dimensions(), (128, 128));
    let lut = nv_flip::magma_lut().to_vec();
    // Far from the figure nothing changed: magma's first entry.
    assert_eq!(heat.get_pixel(2, 125).0, [lut[0], lut[1], lut[2], 255]);
    // The pixel with the largest error is far up the colour map.
    let (i, &max) = c
        .error_map
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    assert_eq!(max, c.whole.max);
    let p = heat.get_pixel(i as u32 % 128, i as u32 / 128);
    let k = (max * 255.0).round() as usize * 3;
    assert_eq!(p.0, [lut[k], lut[k + 1], lut[k + 2], 255]);
    assert!(u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2]) > 200);
    // An identical comparison maps to the first entry everywhere.
    let same = compare(&base, &base, Thresholds::default())
        .unwrap()
        .heat_map();
    assert!(same.pixels().all(|p| p.0 == [lut[0], lut[1], lut[2], 255]));
}

#[test]
fn side_by_side_places_expected_actual_heat_map() {
    let e = RgbaImage::from_pixel(3, 2, Rgba([1, 1, 1, 255]));
    let a = RgbaImage::from_pixel(3, 2, Rgba([2, 2, 2, 255]));
    let h = RgbaImage::from_pixel(3, 2, Rgba([3, 3, 3, 255]));
    let s = side_by_side(&e, &a, &h);
    assert_eq!(s.dimensions(), (3 * 3 + 2 * 4, 2));
    assert_eq!(s.get_pixel(2, 1)[0], 1);
    assert_eq!(s.get_pixel(3, 1)[3], 0); // gap
    assert_eq!(s.get_pixel(7, 0)[0], 2);
    assert_eq!(s.get_pixel(14, 1)[0], 3);
}
