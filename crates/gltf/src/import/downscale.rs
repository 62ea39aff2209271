//! Area-averaging image downscaling, one source row at a time, so that an image larger than
//! [`crate::ImportOptions::max_texture_dimension`] never has to be held whole.
//!
//! ```text
//!  source rows (1..4 channels, 8-bit) ─push_row─▶ horizontal sums per output column
//!     ─▶ weighted into the one or two output rows the source row overlaps ─▶ RGBA8 rows
//! ```
//!
//! Each output pixel is the mean of the source area it covers, with source pixels on its
//! edges weighted by the fraction inside (a box filter with exact coverage; for whole
//! ratios such as 16384 → 4096 it is the plain 4×4 mean, as a mip level is). The weights are
//! integers (a source pixel `x` covers `[x·w, (x+1)·w)` in units where an output pixel
//! covers `W`), so the result is exact and deterministic. Channels are averaged as stored
//! (sRGB colour is not linearised; alpha is not premultiplied), as `image::imageops` does.
//! Memory: two accumulator rows of the output width, never the source image. Rows never pushed come out transparent black.

/// Output size for a `width × height` image whose longer side must not exceed `max`:
/// aspect ratio kept, each side at least 1.
pub(super) fn fitted_size(width: u32, height: u32, max: u32) -> (u32, u32) {
    let max = u64::from(max.max(1));
    let (w, h) = (u64::from(width.max(1)), u64::from(height.max(1)));
    if w <= max && h <= max {
        return (w as u32, h as u32);
    }
    let fit = |side: u64, long: u64| ((side * max + long / 2) / long).clamp(1, max) as u32;
    if w >= h {
        (max as u32, fit(h, w))
    } else {
        (fit(w, h), max as u32)
    }
}

/// For each source coordinate: the first output coordinate it overlaps and its weights
/// there and in the next one (they sum to the output size).
fn coverage(src: u32, dst: u32) -> Vec<(u32, u32, u32)> {
    let (s, d) = (u64::from(src), u64::from(dst));
    (0..s)
        .map(|x| {
            let (lo, hi) = (x * d, (x + 1) * d);
            let o = lo / s;
            let end = (o + 1) * s;
            let first = hi.min(end) - lo;
            (o as u32, first as u32, (hi - lo - first) as u32)
        })
        .collect()
}

/// Streams source rows in, RGBA8 output out.
pub(super) struct AreaDownscaler {
    src_w: u32,
    src_h: u32,
    dst_w: u32,
    dst_h: u32,
    cols: Vec<(u32, u32, u32)>,
    rows: Vec<(u32, u32, u32)>,
    /// Horizontal sums of the current source row, 4 per output column.
    line: Vec<u64>,
    /// Accumulators of the output row `row` and the one after it.
    acc: [Vec<u64>; 2],
    /// Output row `acc[0]` collects.
    row: u32,
    /// Source rows pushed so far.
    pushed: u32,
    out: Vec<u8>,
}

impl AreaDownscaler {
    /// A downscaler from `src` to `dst` pixels (`dst` no larger than `src` on either side,
    /// both at least 1). The output buffer (`dst_w · dst_h · 4` bytes) is allocated here.
    pub(super) fn new(src: (u32, u32), dst: (u32, u32)) -> Self {
        let (src_w, src_h) = (src.0.max(1), src.1.max(1));
        let (dst_w, dst_h) = (dst.0.clamp(1, src_w), dst.1.clamp(1, src_h));
        let width = dst_w as usize * 4;
        Self {
            src_w,
            src_h,
            dst_w,
            dst_h,
            cols: coverage(src_w, dst_w),
            rows: coverage(src_h, dst_h),
            line: vec![0; width],
            acc: [vec![0; width], vec![0; width]],
            row: 0,
            pushed: 0,
            out: Vec::with_capacity(width * dst_h as usize),
        }
    }

    /// Adds the next source row: `channels` (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA) 8-bit
    /// samples per pixel. Missing pixels of a short row count as transparent black; rows past
    /// the height are ignored.
    pub(super) fn push_row(&mut self, row: &[u8], channels: usize) {
        let Some(&(oy, wy0, wy1)) = self.rows.get(self.pushed as usize) else {
            return;
        };
        self.pushed += 1;
        self.line.fill(0);
        let channels = channels.clamp(1, 4);
        for (px, &(ox, w0, w1)) in row.chunks_exact(channels).zip(&self.cols) {
            let rgba = match *px {
                [g] => [g, g, g, 255],
                [g, a] => [g, g, g, a],
                [r, g, b] => [r, g, b, 255],
                [r, g, b, a] => [r, g, b, a],
                _ => [0, 0, 0, 255],
            };
            let o = ox as usize * 4;
            for (c, &v) in rgba.iter().enumerate() {
                if let Some(s) = self.line.get_mut(o + c) {
                    *s += u64::from(v) * u64::from(w0);
                }
                if w1 > 0
                    && let Some(s) = self.line.get_mut(o + 4 + c)
                {
                    *s += u64::from(v) * u64::from(w1);
                }
            }
        }
        // Source rows arrive in order, so the output row advances by at most one.
        while oy > self.row {
            self.emit();
        }
        let [a0, a1] = &mut self.acc;
        for ((d0, d1), &s) in a0.iter_mut().zip(a1.iter_mut()).zip(&self.line) {
            *d0 += s * u64::from(wy0);
            *d1 += s * u64::from(wy1);
        }
    }

    /// Writes output row `self.row` and moves to the next.
    fn emit(&mut self) {
        if self.row >= self.dst_h {
            return;
        }
        let total = u64::from(self.src_w) * u64::from(self.src_h);
        self.out.extend(
            self.acc[0]
                .iter()
                .map(|&s| ((s + total / 2) / total).min(255) as u8),
        );
        self.acc.swap(0, 1);
        self.acc[1].fill(0);
        self.row += 1;
    }

    /// The RGBA8 output, `dst_w × dst_h`, rows top to bottom.
    pub(super) fn finish(mut self) -> (u32, u32, Vec<u8>) {
        while self.row < self.dst_h {
            self.emit();
        }
        (self.dst_w, self.dst_h, self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(src: (u32, u32), dst: (u32, u32), channels: usize, pixels: &[u8]) -> Vec<u8> {
        let mut d = AreaDownscaler::new(src, dst);
        for row in pixels.chunks(src.0 as usize * channels) {
            d.push_row(row, channels);
        }
        let (w, h, out) = d.finish();
        assert_eq!((w, h), dst);
        assert_eq!(out.len(), (w * h * 4) as usize);
        out
    }

    #[test]
    fn fitted_size_keeps_the_aspect_and_the_limit() {
        assert_eq!(fitted_size(16384, 16384, 4096), (4096, 4096));
        assert_eq!(fitted_size(16384, 8192, 4096), (4096, 2048));
        assert_eq!(fitted_size(1000, 3000, 300), (100, 300));
        assert_eq!(fitted_size(5000, 1, 4096), (4096, 1));
        assert_eq!(fitted_size(100, 50, 4096), (100, 50));
        assert_eq!(fitted_size(7, 7, 0), (1, 1));
    }

    #[test]
    fn coverage_weights_sum_to_the_output_size() {
        for (s, d) in [(3u32, 2u32), (16, 4), (5, 3), (4096, 4096), (17, 1)] {
            let c = coverage(s, d);
            let mut per = vec![0u64; d as usize];
            for &(o, w0, w1) in &c {
                assert_eq!(w0 + w1, d, "{s}->{d}");
                per[o as usize] += u64::from(w0);
                if w1 > 0 {
                    per[o as usize + 1] += u64::from(w1);
                }
            }
            assert!(per.iter().all(|&p| p == u64::from(s)), "{s}->{d}: {per:?}");
        }
    }

    #[test]
    fn whole_ratios_average_blocks() {
        // 4×2 grey to 2×1: the means of the 2×2 blocks.
        let out = run((4, 2), (2, 1), 1, &[0, 100, 200, 200, 100, 200, 0, 0]);
        assert_eq!(out, vec![100, 100, 100, 255, 100, 100, 100, 255]);
    }

    #[test]
    fn fractional_ratios_weight_the_edges() {
        // 3 → 2: output 0 = (a + b/2) / 1.5, output 1 = (b/2 + c) / 1.5.
        let out = run((3, 1), (2, 1), 3, &[90, 0, 0, 30, 0, 0, 0, 0, 0]);
        assert_eq!(out[0], 70);
        assert_eq!(out[4], 10);
        assert_eq!(out[3], 255);
    }

    #[test]
    fn a_constant_image_stays_constant_in_every_channel_layout() {
        for (src, dst) in [((37, 23), (5, 3)), ((100, 1), (7, 1)), ((9, 9), (9, 9))] {
            for channels in 1..=4 {
                let px: Vec<u8> = [200u8, 60, 10, 128][..channels].to_vec();
                let pixels: Vec<u8> = px
                    .iter()
                    .copied()
                    .cycle()
                    .take((src.0 * src.1) as usize * channels)
                    .collect();
                let out = run(src, dst, channels, &pixels);
                let want: [u8; 4] = match channels {
                    1 => [200, 200, 200, 255],
                    2 => [200, 200, 200, 60],
                    3 => [200, 60, 10, 255],
                    _ => [200, 60, 10, 128],
                };
                for p in out.chunks_exact(4) {
                    assert_eq!(p, want, "{src:?}->{dst:?} with {channels} channels");
                }
            }
        }
    }

    #[test]
    fn missing_rows_are_black_and_extra_rows_ignored() {
        let mut d = AreaDownscaler::new((2, 4), (1, 2));
        d.push_row(&[255, 255], 1);
        d.push_row(&[255, 255], 1);
        let (_, _, out) = d.finish();
        assert_eq!(out, vec![255, 255, 255, 255, 0, 0, 0, 0]);
        let mut d = AreaDownscaler::new((1, 1), (1, 1));
        d.push_row(&[7], 1);
        d.push_row(&[9], 1);
        assert_eq!(d.finish().2, vec![7, 7, 7, 255]);
    }
}
