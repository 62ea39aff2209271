//! The rig overlay as data: which layers to draw, the IK chains and targets the caller
//! wants shown, and the CPU step that turns a pose into screen-space segments and dots for
//! `shaders/overlay.wgsl`.

use crate::camera::Aabb;
use glam::{Mat4, Vec2, Vec3};
use puppetry_rig::{JointIndex, Skeleton};
use std::str::FromStr;
use thiserror::Error;

/// Which overlay layers are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OverlayLayers {
    /// Bones: a line from each joint to each of its children.
    pub skeleton: bool,
    /// A dot at each joint.
    pub joints: bool,
    /// Each joint's local X/Y/Z axes (red/green/blue) and the DOF axes the caller passes.
    pub axes: bool,
    /// Each joint's name in a small bitmap font, on a dark label beside the joint.
    pub names: bool,
    /// IK chains and their targets.
    pub targets: bool,
    /// The bounds box.
    pub bounds: bool,
    /// Every triangle edge of the skinned mesh (needs an adapter with storage buffers in
    /// the vertex stage: any Vulkan one).
    pub wireframe: bool,
    /// Each skinned vertex's normal as a short line (same requirement as `wireframe`).
    pub normals: bool,
}

impl OverlayLayers {
    /// Nothing drawn.
    pub const NONE: Self = Self {
        skeleton: false,
        joints: false,
        axes: false,
        names: false,
        targets: false,
        bounds: false,
        wireframe: false,
        normals: false,
    };

    /// True when no layer is on.
    #[must_use]
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }
}

/// An unknown overlay layer name.
#[derive(Debug, Error, PartialEq, Eq)]
#[error(
    "unknown overlay layer {0:?} (use skeleton, joints, axes, names, targets, bounds, wireframe, normals, all or none)"
)]
pub struct OverlayParseError(pub String);

impl FromStr for OverlayLayers {
    type Err = OverlayParseError;

    /// A comma-separated list of `skeleton,joints,axes,names,targets,bounds,wireframe,normals`,
    /// or `all`, or `none`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut l = Self::NONE;
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            match part.to_ascii_lowercase().as_str() {
                "none" => {}
                "all" => {
                    l = Self {
                        skeleton: true,
                        joints: true,
                        axes: true,
                        names: true,
                        targets: true,
                        bounds: true,
                        wireframe: true,
                        normals: true,
                    }
                }
                "skeleton" => l.skeleton = true,
                "joints" => l.joints = true,
                "axes" => l.axes = true,
                "names" => l.names = true,
                "targets" => l.targets = true,
                "bounds" => l.bounds = true,
                "wireframe" => l.wireframe = true,
                "normals" => l.normals = true,
                _ => return Err(OverlayParseError(part.to_string())),
            }
        }
        Ok(l)
    }
}

/// An IK chain to show: its joints root to tip, and the world-space target it reaches for.
#[derive(Clone, Debug, PartialEq)]
pub struct IkChainOverlay {
    /// Joints from the chain's root to its tip.
    pub joints: Vec<JointIndex>,
    /// Target position, world space (metres).
    pub target: Vec3,
}

/// What the overlay shows this frame.
#[derive(Clone, Copy, Debug, Default)]
pub struct Overlay<'a> {
    /// Layers to draw.
    pub layers: OverlayLayers,
    /// IK chains and targets (drawn with [`OverlayLayers::targets`]).
    pub chains: &'a [IkChainOverlay],
    /// Extra targets without a chain, world space (drawn with [`OverlayLayers::targets`]).
    pub targets: &'a [Vec3],
    /// Degree-of-freedom axes from the rig file: a joint and a unit axis in that joint's
    /// local space (drawn yellow with [`OverlayLayers::axes`]).
    pub dof_axes: &'a [(JointIndex, Vec3)],
    /// Joints to draw; empty means the joints of every skin (or every node when the model
    /// has no skin).
    pub joints: &'a [JointIndex],
}

/// One overlay primitive, by `style[1]`:
/// - 0: a line from `a` to `b` (world space) `style[0]` pixels wide;
/// - 1: a round dot at `a`, `style[0]` pixels across;
/// - 2: a screen-aligned rectangle anchored at `a`: `b` = (x, y, width) and `style[0]` =
///   height, in pixels from the anchor's pixel (y up, `y` the top edge). Text is made of these.
/// - 3: the same rectangle anchored at the image's top-left corner instead, in front of
///   everything (the skin views' legend; `a` unused).
///
/// Matches `SegmentIn` in overlay.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct OverlaySegment {
    /// Start, world space.
    pub a: [f32; 3],
    /// End, world space.
    pub b: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
    /// Width in pixels; 1 for a dot.
    pub style: [f32; 2],
}

const BONE: [f32; 4] = [1.0, 0.72, 0.1, 1.0];
const JOINT: [f32; 4] = [0.1, 0.6, 1.0, 1.0];
const CHAIN: [f32; 4] = [1.0, 0.25, 0.05, 1.0];
const TARGET: [f32; 4] = [1.0, 0.05, 0.6, 1.0];
const BOUNDS: [f32; 4] = [0.5, 0.5, 0.5, 1.0];
const DOF: [f32; 4] = [1.0, 1.0, 0.0, 1.0];
pub(crate) const LABEL_BG: [f32; 4] = [0.0, 0.0, 0.0, 0.6];
pub(crate) const LABEL_TEXT: [f32; 4] = [1.0, 1.0, 1.0, 1.0];

/// Font glyph size in font pixels (font8x8: 8 × 8, bit 0 the leftmost pixel).
pub(crate) const GLYPH: f32 = 8.0;

pub(crate) fn rect(
    anchor: Vec3,
    x: f32,
    y: f32,
    w: f32,
    h: f32,
    color: [f32; 4],
) -> OverlaySegment {
    OverlaySegment {
        a: anchor.to_array(),
        b: [x, y, w],
        color,
        style: [h, 2.0],
    }
}

/// Pushes `text` as a label anchored at `anchor`: a dark box whose top-left corner is
/// `(left, top)` pixels from the anchor's pixel (y up), then one rectangle per run of lit
/// pixels in each glyph row. `scale` is screen pixels per font pixel. Characters outside
/// printable ASCII are drawn as `?`.
pub fn push_label(
    anchor: Vec3,
    text: &str,
    scale: f32,
    (left, top): (f32, f32),
    out: &mut Vec<OverlaySegment>,
) {
    let count = text.chars().count();
    if count == 0 {
        return;
    }
    let (w, h) = label_size(count, scale);
    out.push(rect(anchor, left, top, w, h, LABEL_BG));
    push_glyphs(
        anchor,
        text,
        scale,
        (left + scale, top - scale),
        LABEL_TEXT,
        out,
    );
}

/// Pushes the glyphs of `text` (no box) as rectangles of `color`, the first glyph's top-left
/// corner `(left, top)` pixels from the anchor's pixel (y up), `scale` screen pixels per
/// font pixel; characters outside printable ASCII are drawn as `?`.
pub(crate) fn push_glyphs(
    anchor: Vec3,
    text: &str,
    scale: f32,
    (x0, y0): (f32, f32),
    color: [f32; 4],
    out: &mut Vec<OverlaySegment>,
) {
    for (i, c) in text.chars().enumerate() {
        let code = if c.is_ascii() && !c.is_ascii_control() {
            c as usize
        } else {
            usize::from(b'?')
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let gx = x0 + i as f32 * GLYPH * scale;
        for (row, &bits) in glyph.iter().enumerate() {
            let y = y0 - row as f32 * scale;
            let mut bit = 0;
            while bit < 8 {
                if bits & (1 << bit) == 0 {
                    bit += 1;
                    continue;
                }
                let start = bit;
                while bit < 8 && bits & (1 << bit) != 0 {
                    bit += 1;
                }
                out.push(rect(
                    anchor,
                    gx + start as f32 * scale,
                    y,
                    (bit - start) as f32 * scale,
                    scale,
                    color,
                ));
            }
        }
    }
}

/// Longest label drawn, in characters; longer names end in `~`.
const LABEL_MAX_CHARS: usize = 40;

/// A joint name as labelled: at most [`LABEL_MAX_CHARS`] characters.
fn label_text(name: &str) -> std::borrow::Cow<'_, str> {
    if name.chars().count() <= LABEL_MAX_CHARS {
        return name.into();
    }
    let mut s: String = name.chars().take(LABEL_MAX_CHARS - 1).collect();
    s.push('~');
    s.into()
}

/// Width and height in pixels of the label box for `chars` characters: the glyphs and one
/// font pixel of padding all round.
fn label_size(chars: usize, scale: f32) -> (f32, f32) {
    ((chars as f32 * GLYPH + 2.0) * scale, (GLYPH + 2.0) * scale)
}

/// Greedy label placement in screen pixels: each label takes the first of four spots
/// around its joint (right-above, right-below, left-above, left-below) that overlaps no
/// label placed before, or else the spot that overlaps least.
#[derive(Default)]
struct LabelPlacer {
    /// Placed boxes: min x, min y, max x, max y (pixels, y up).
    boxes: Vec<[f32; 4]>,
}

impl LabelPlacer {
    fn place(&mut self, at: Vec2, (w, h): (f32, f32), gap: f32) -> (f32, f32) {
        let spots = [
            (gap, gap + h),
            (gap, -gap),
            (-gap - w, gap + h),
            (-gap - w, -gap),
        ];
        let overlap = |(left, top): (f32, f32)| -> f32 {
            let b = [at.x + left, at.y + top - h, at.x + left + w, at.y + top];
            self.boxes
                .iter()
                .map(|o| {
                    let dx = (b[2].min(o[2]) - b[0].max(o[0])).max(0.0);
                    let dy = (b[3].min(o[3]) - b[1].max(o[1])).max(0.0);
                    dx * dy
                })
                .sum()
        };
        let mut best = (spots[0], f32::INFINITY);
        for spot in spots {
            let o = overlap(spot);
            if o < best.1 {
                best = (spot, o);
            }
            if o == 0.0 {
                break;
            }
        }
        let (left, top) = best.0;
        self.boxes
            .push([at.x + left, at.y + top - h, at.x + left + w, at.y + top]);
        best.0
    }
}

fn line(a: Vec3, b: Vec3, color: [f32; 4], width: f32) -> OverlaySegment {
    OverlaySegment {
        a: a.to_array(),
        b: b.to_array(),
        color,
        style: [width, 0.0],
    }
}

fn dot(p: Vec3, color: [f32; 4], size: f32) -> OverlaySegment {
    OverlaySegment {
        a: p.to_array(),
        b: p.to_array(),
        color,
        style: [size, 1.0],
    }
}

/// Builds the overlay primitives into `out` (cleared first). `skin_joints[j]` says whether
/// joint `j` belongs to a skin; `scale` is the model's size in metres (axis length is
/// 6 % of it); `view_proj` and `size` (pixels) are the frame's, for line widths and for
/// placing name labels so they overlap as little as they can.
#[allow(clippy::too_many_arguments)]
pub fn build_segments(
    overlay: &Overlay<'_>,
    skeleton: &Skeleton,
    joint_world: &[Mat4],
    skin_joints: &[bool],
    bounds: Aabb,
    scale: f32,
    view_proj: Mat4,
    size: (u32, u32),
    out: &mut Vec<OverlaySegment>,
) {
    out.clear();
    let pixels = size.1;
    let l = overlay.layers;
    let n = skeleton.len().min(joint_world.len());
    let width = (pixels as f32 / 256.0).max(1.0) * 1.5;
    let dot_size = width * 3.5;
    let any_skin = skin_joints.iter().any(|&b| b);
    let shown = |j: usize| -> bool {
        if overlay.joints.is_empty() {
            !any_skin || skin_joints.get(j).copied().unwrap_or(false)
        } else {
            overlay.joints.iter().any(|k| k.get() == j)
        }
    };
    let pos = |j: usize| joint_world[j].w_axis.truncate();
    if l.skeleton {
        for j in 0..n {
            if let Some(p) = skeleton.parents()[j]
                && shown(j)
                && shown(p.get())
            {
                out.push(line(pos(p.get()), pos(j), BONE, width));
            }
        }
    }
    if l.axes {
        let len = scale * 0.06;
        for j in (0..n).filter(|&j| shown(j)) {
            let m = joint_world[j];
            for (axis, color) in [
                (m.x_axis, [1.0, 0.1, 0.1, 1.0]),
                (m.y_axis, [0.1, 1.0, 0.1, 1.0]),
                (m.z_axis, [0.15, 0.3, 1.0, 1.0]),
            ] {
                let d = axis.truncate().normalize_or_zero();
                out.push(line(pos(j), pos(j) + d * len, color, width));
            }
        }
        for &(j, axis) in overlay.dof_axes {
            if j.get() < n {
                let d = joint_world[j.get()]
                    .transform_vector3(axis)
                    .normalize_or_zero();
                out.push(line(
                    pos(j.get()),
                    pos(j.get()) + d * len * 1.6,
                    DOF,
                    width * 1.5,
                ));
            }
        }
    }
    if l.bounds && !bounds.is_empty() {
        let c = bounds.corners();
        for (a, b) in [
            (0, 1),
            (2, 3),
            (4, 5),
            (6, 7),
            (0, 2),
            (1, 3),
            (4, 6),
            (5, 7),
            (0, 4),
            (1, 5),
            (2, 6),
            (3, 7),
        ] {
            out.push(line(c[a], c[b], BOUNDS, width));
        }
    }
    if l.targets {
        for chain in overlay.chains {
            let joints: Vec<usize> = chain
                .joints
                .iter()
                .map(|j| j.get())
                .filter(|&j| j < n)
                .collect();
            for w in joints.windows(2) {
                out.push(line(pos(w[0]), pos(w[1]), CHAIN, width * 2.0));
            }
            if let Some(&tip) = joints.last() {
                out.push(line(
                    pos(tip),
                    chain.target,
                    [TARGET[0], TARGET[1], TARGET[2], 0.6],
                    width,
                ));
            }
            out.push(dot(chain.target, TARGET, dot_size * 1.6));
        }
        for &t in overlay.targets {
            out.push(dot(t, TARGET, dot_size * 1.6));
        }
    }
    if l.joints {
        for j in (0..n).filter(|&j| shown(j)) {
            out.push(dot(pos(j), JOINT, dot_size));
        }
    }
    if l.names {
        // One font pixel per screen pixel up to 512 px high, then whole multiples.
        let scale = (pixels as f32 / 512.0).floor().max(1.0);
        let half = Vec2::new(size.0 as f32, size.1 as f32) * 0.5;
        let mut placer = LabelPlacer::default();
        for j in (0..n).filter(|&j| shown(j)) {
            let clip = view_proj * pos(j).extend(1.0);
            if clip.w <= 0.0 {
                continue;
            }
            // The anchor pixel exactly as overlay.wgsl computes it.
            let at = (clip.truncate().truncate() / clip.w * half).floor();
            let name = label_text(&skeleton.names()[j]);
            let dims = label_size(name.chars().count(), scale);
            let spot = placer.place(at, dims, 3.0 * scale);
            push_label(pos(j), &name, scale, spot, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use puppetry_rig::{RawJoint, RawSkeleton, Transform};

    #[test]
    fn layers_parse() {
        let l: OverlayLayers = "skeleton, joints".parse().unwrap();
        assert!(l.skeleton && l.joints && !l.axes && !l.bounds);
        assert!("none".parse::<OverlayLayers>().unwrap().is_none());
        let m: OverlayLayers = "wireframe,normals".parse().unwrap();
        assert!(m.wireframe && m.normals && !m.skeleton);
        let all: OverlayLayers = "all".parse().unwrap();
        assert!(all.names && all.wireframe && all.normals && all.bounds);
        assert_eq!(
            "bogus".parse::<OverlayLayers>(),
            Err(OverlayParseError("bogus".into()))
        );
    }

    #[test]
    fn bones_join_parents_to_children() {
        let raw = RawSkeleton {
            joints: vec![
                RawJoint {
                    name: "a".into(),
                    parent: None,
                    rest: Transform::IDENTITY,
                },
                RawJoint {
                    name: "b".into(),
                    parent: Some(0),
                    rest: Transform::from_translation(Vec3::Y),
                },
                RawJoint {
                    name: "c".into(),
                    parent: Some(0),
                    rest: Transform::from_translation(Vec3::X),
                },
            ],
        };
        let (sk, _) = Skeleton::build(&raw).unwrap();
        let world: Vec<Mat4> = sk.rest_pose().iter().map(|t| t.to_mat4()).collect();
        let mut out = Vec::new();
        let overlay = Overlay {
            layers: "skeleton,joints".parse().unwrap(),
            ..Default::default()
        };
        build_segments(
            &overlay,
            &sk,
            &world,
            &[],
            Aabb::EMPTY,
            1.0,
            Mat4::IDENTITY,
            (256, 256),
            &mut out,
        );
        let lines: Vec<_> = out.iter().filter(|s| s.style[1] == 0.0).collect();
        let dots = out.iter().filter(|s| s.style[1] == 1.0).count();
        assert_eq!(lines.len(), 2);
        assert_eq!(dots, 3);
        assert_eq!(lines[0].a, [0.0; 3]);
        assert!(lines.iter().any(|s| s.b == [0.0, 1.0, 0.0]));
        assert!(lines.iter().any(|s| s.b == [1.0, 0.0, 0.0]));
    }

    #[test]
    fn labels_are_the_glyph_runs_on_a_box() {
        let mut out = Vec::new();
        // font8x8 'I': rows 0x1E, 0x0C ×5, 0x1E, 0x00 → runs of 4, 2×5, 4, none.
        push_label(Vec3::ONE, "I", 2.0, (6.0, 26.0), &mut out);
        assert_eq!(out.len(), 1 + 7);
        assert!(out.iter().all(|s| s.style[1] == 2.0 && s.a == [1.0; 3]));
        // The box: 8 font pixels + 1 font pixel of padding each side, at scale 2.
        assert_eq!(out[0].b, [6.0, 26.0, 20.0]);
        assert_eq!(out[0].style[0], 20.0);
        // First row 0x1E = bits 1..=4: x = 6 + 2 (padding) + 1·2, width 4·2, top 26 − 2.
        assert_eq!(out[1].b, [10.0, 24.0, 8.0]);
        assert_eq!(out[1].style[0], 2.0);
        // Second row 0x0C = bits 2..=3, one font pixel lower.
        assert_eq!(out[2].b, [12.0, 22.0, 4.0]);
        // A non-ASCII name still gets one glyph per character.
        let mut other = Vec::new();
        push_label(Vec3::ZERO, "é", 1.0, (0.0, 0.0), &mut other);
        assert_eq!(other[0].b[2], 10.0);
    }

    #[test]
    fn long_names_are_cut() {
        assert_eq!(label_text("Hips"), "Hips");
        let long = "x".repeat(1000);
        let cut = label_text(&long);
        assert_eq!(cut.chars().count(), LABEL_MAX_CHARS);
        assert!(cut.ends_with('~'));
    }

    #[test]
    fn labels_avoid_each_other() {
        let mut p = LabelPlacer::default();
        let dims = (50.0, 10.0);
        // Three joints on one pixel: right-above, right-below, left-above.
        assert_eq!(p.place(Vec2::ZERO, dims, 3.0), (3.0, 13.0));
        assert_eq!(p.place(Vec2::ZERO, dims, 3.0), (3.0, -3.0));
        assert_eq!(p.place(Vec2::ZERO, dims, 3.0), (-53.0, 13.0));
        // Far away: the first spot again.
        assert_eq!(p.place(Vec2::new(500.0, 0.0), dims, 3.0), (3.0, 13.0));
    }
}
