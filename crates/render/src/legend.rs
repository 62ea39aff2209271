//! The skin views' legend: a box in the image's top-left corner, drawn by the overlay pass
//! as screen rectangles (overlay segment style 3) in front of everything.
//!
//! ```text
//!  weights:        ┌────────────────┐   influences:  ┌──────────────┐   weight-errors: ┌───────────┐
//!                  │ JointName      │                │ influences   │                  │ [■] bad   │
//!                  │ ▆▆▆▆▆▆▆▆▆▆▆▆▆  │  the 0..1      │ ■ ■ ■ ■ ■    │  0..N            │ [■] ok    │
//!                  │ 0            1 │  scale         │ 0 1 2 3 4    │                  └───────────┘
//!                  └────────────────┘                └──────────────┘
//! ```
//!
//! Colours are the views' own ([`weight_color`], [`influence_color`], ...), converted to the
//! linear values the overlay pass encodes, so a swatch has the bytes of the mesh it explains.

use crate::overlay::{GLYPH, LABEL_BG, LABEL_TEXT, OverlaySegment, push_glyphs, rect};
use crate::shading::{
    ShadingView, WEIGHT_ERROR_COLOR, WEIGHT_OK_COLOR, influence_color, weight_color,
};
use crate::target::RgbaImage;
use glam::Vec3;

/// Overlay segment style of a rectangle anchored at the image's top-left corner.
const SCREEN_RECT: f32 = 3.0;

/// Segments of the weight scale's bar.
const BAR_STEPS: usize = 32;

/// sRGB-encoded 0..=1 to linear.
fn linear(c: [f32; 3]) -> [f32; 4] {
    let f = |v: f32| {
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    [f(c[0]), f(c[1]), f(c[2]), 1.0]
}

/// Collects legend rectangles at pixel positions from the image's top-left corner (x right,
/// y down), with `s` screen pixels per font pixel.
struct Legend<'a> {
    s: f32,
    out: &'a mut Vec<OverlaySegment>,
}

impl Legend<'_> {
    /// A filled box, `x, y` its top-left corner.
    fn fill(&mut self, x: f32, y: f32, w: f32, h: f32, color: [f32; 4]) {
        let mut r = rect(Vec3::ZERO, x, -y, w, h, color);
        r.style[1] = SCREEN_RECT;
        self.out.push(r);
    }

    /// Text in the label colour, its first glyph's top-left corner at `x, y`.
    fn text(&mut self, x: f32, y: f32, text: &str) {
        let start = self.out.len();
        push_glyphs(Vec3::ZERO, text, self.s, (x, -y), LABEL_TEXT, self.out);
        for r in &mut self.out[start..] {
            r.style[1] = SCREEN_RECT;
        }
    }
}

/// Text cut to at most `max` characters (ending in `~` when cut).
fn fit(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_owned();
    }
    let mut s: String = text.chars().take(max.saturating_sub(1)).collect();
    s.push('~');
    s
}

/// Pushes the legend of `view` (nothing for views without one) for an image of `size`
/// pixels: `joint` names the joint the weights view shows, `max_influences` tops the
/// influences scale.
pub(crate) fn push_legend(
    view: ShadingView,
    joint: Option<&str>,
    max_influences: u32,
    size: (u32, u32),
    out: &mut Vec<OverlaySegment>,
) {
    if !view.is_skin_view() {
        return;
    }
    // One font pixel per screen pixel up to 512 px high, then whole multiples (as labels).
    let s = (size.1 as f32 / 512.0).floor().max(1.0);
    let glyph = GLYPH * s;
    let pad = 2.0 * s;
    let (x0, y0) = (pad, pad);
    // Room for text: the image width less margins, at least a few characters.
    let max_chars = ((size.0 as f32 - 4.0 * pad) / glyph).floor().max(3.0) as usize;
    let mut legend = Legend { s, out };
    match view {
        ShadingView::Weights => {
            let title = fit(joint.unwrap_or("(no joint)"), max_chars);
            let bar_w = (glyph * 12.0)
                .min(size.0 as f32 - 4.0 * pad)
                .max(glyph * 2.0);
            let title_w = title.chars().count() as f32 * glyph;
            let w = bar_w.max(title_w) + 2.0 * pad;
            let h = glyph * 2.0 + 6.0 * s + 4.0 * pad;
            legend.fill(x0, y0, w, h, LABEL_BG);
            legend.text(x0 + pad, y0 + pad, &title);
            let bar_y = y0 + 2.0 * pad + glyph;
            let step = bar_w / BAR_STEPS as f32;
            for i in 0..BAR_STEPS {
                let t = i as f32 / (BAR_STEPS - 1) as f32;
                legend.fill(
                    x0 + pad + i as f32 * step,
                    bar_y,
                    step,
                    6.0 * s,
                    linear(weight_color(t)),
                );
            }
            let label_y = bar_y + 6.0 * s + pad;
            legend.text(x0 + pad, label_y, "0");
            legend.text(x0 + pad + bar_w - glyph, label_y, "1");
        }
        ShadingView::Influences => {
            let top = max_influences.clamp(1, 8);
            let title = fit("influences", max_chars);
            let swatches = (top + 1) as f32 * (glyph + s);
            let w = swatches.max(title.chars().count() as f32 * glyph) + 2.0 * pad;
            let h = glyph * 3.0 + 4.0 * pad;
            legend.fill(x0, y0, w, h, LABEL_BG);
            legend.text(x0 + pad, y0 + pad, &title);
            let sw_y = y0 + 2.0 * pad + glyph;
            for n in 0..=top {
                let x = x0 + pad + n as f32 * (glyph + s);
                legend.fill(x, sw_y, glyph, glyph, linear(influence_color(n)));
                let digit = if n == 8 {
                    "+".to_owned()
                } else {
                    n.to_string()
                };
                legend.text(x, sw_y + glyph + pad, &digit);
            }
        }
        ShadingView::WeightErrors => {
            let title = fit("weight errors", max_chars);
            let w = (title.chars().count() as f32 * glyph).max(glyph * 5.0) + 2.0 * pad;
            let h = glyph * 3.0 + 5.0 * pad;
            legend.fill(x0, y0, w, h, LABEL_BG);
            legend.text(x0 + pad, y0 + pad, &title);
            for (row, (color, what)) in [(WEIGHT_ERROR_COLOR, "bad"), (WEIGHT_OK_COLOR, "ok")]
                .into_iter()
                .enumerate()
            {
                let y = y0 + 2.0 * pad + glyph + row as f32 * (glyph + pad);
                legend.fill(x0 + pad, y, glyph, glyph, linear(color));
                legend.text(x0 + pad + glyph + pad, y, what);
            }
        }
        _ => {}
    }
}

/// Writes `text` into `image` in the overlay's 8 × 8 font (`scale` pixels per font pixel,
/// at least 1) on a dark box with a one-font-pixel margin, the box's top-left corner at
/// `(x, y)` pixels; what falls outside the image is cut off. For labels on finished images
/// (`render --compare`'s panels). Characters outside printable ASCII are drawn as `?`.
pub fn stamp_label(image: &mut RgbaImage, x: u32, y: u32, text: &str, scale: u32) {
    let s = scale.max(1);
    let count = text.chars().count() as u32;
    let (w, h) = ((count * 8 + 2) * s, 10 * s);
    let (iw, ih) = (image.width, image.height);
    let mut put = |px: u32, py: u32, rgb: [u8; 3], alpha: u16| {
        if px >= iw || py >= ih {
            return;
        }
        let i = ((py * iw + px) * 4) as usize;
        let Some(p) = image.rgba8.get_mut(i..i + 4) else {
            return;
        };
        for (c, v) in p.iter_mut().zip(rgb) {
            *c = ((u16::from(*c) * (255 - alpha) + u16::from(v) * alpha) / 255) as u8;
        }
        p[3] = 255;
    };
    for py in y..y.saturating_add(h) {
        for px in x..x.saturating_add(w) {
            put(px, py, [0, 0, 0], 160);
        }
    }
    for (i, c) in text.chars().enumerate() {
        let code = if c.is_ascii() && !c.is_ascii_control() {
            c as usize
        } else {
            usize::from(b'?')
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        for (row, &bits) in glyph.iter().enumerate() {
            for bit in 0..8u32 {
                if bits & (1 << bit) == 0 {
                    continue;
                }
                let gx = x + (1 + i as u32 * 8 + bit) * s;
                let gy = y + (1 + row as u32) * s;
                for dy in 0..s {
                    for dx in 0..s {
                        put(gx + dx, gy + dy, [255, 255, 255], 255);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamped_labels_are_white_glyphs_on_a_dark_box_cut_at_the_edge() {
        let mut img = RgbaImage {
            width: 12,
            height: 12,
            rgba8: vec![200; 12 * 12 * 4],
        };
        // font8x8 'I': row 0 is 0x1E (bits 1..=4 lit).
        stamp_label(&mut img, 1, 1, "II", 1);
        let px = |x: u32, y: u32| {
            let i = ((y * 12 + x) * 4) as usize;
            [
                img.rgba8[i],
                img.rgba8[i + 1],
                img.rgba8[i + 2],
                img.rgba8[i + 3],
            ]
        };
        assert_eq!(px(0, 0), [200, 200, 200, 200], "outside the box");
        assert_eq!(
            px(1, 1),
            [74, 74, 74, 255],
            "box margin: 200 darkened by 160/255"
        );
        assert_eq!(px(3, 2), [255, 255, 255, 255], "glyph pixel");
        assert_eq!(px(2, 2), [74, 74, 74, 255], "unlit glyph pixel");
    }

    #[test]
    fn only_skin_views_have_a_legend_and_it_stays_in_the_corner() {
        let mut out = Vec::new();
        push_legend(ShadingView::Normals, None, 4, (128, 128), &mut out);
        assert!(out.is_empty());
        for view in [
            ShadingView::Weights,
            ShadingView::Influences,
            ShadingView::WeightErrors,
        ] {
            out.clear();
            push_legend(
                view,
                Some("a very long joint name indeed"),
                4,
                (128, 128),
                &mut out,
            );
            assert!(!out.is_empty(), "{view:?}");
            for r in &out {
                assert_eq!(r.style[1], SCREEN_RECT);
                // x, -y (top), width, height: inside the image's top-left 128 × 64.
                let (x, top, w, h) = (r.b[0], -r.b[1], r.b[2], r.style[0]);
                assert!(x >= 0.0 && x + w <= 128.0, "{view:?} {r:?}");
                assert!(top >= 0.0 && top + h <= 64.0, "{view:?} {r:?}");
            }
        }
    }

    #[test]
    fn the_weight_bar_runs_from_the_bottom_to_the_top_colour() {
        let mut out = Vec::new();
        push_legend(ShadingView::Weights, Some("J"), 0, (128, 128), &mut out);
        let bar: Vec<&OverlaySegment> = out.iter().filter(|r| r.style[0] == 6.0).collect();
        assert_eq!(bar.len(), BAR_STEPS);
        assert_eq!(bar[0].color, linear(weight_color(0.0)));
        assert_eq!(bar[BAR_STEPS - 1].color, linear(weight_color(1.0)));
    }
}
