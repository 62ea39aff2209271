//! Skinned "capsule-ish boxes": a chamfered box swept along a bone, as rings of vertices,
//! with weights that blend into the neighbouring bones near the ends.
//!
//! ```text
//!        start                                   end
//!   cap ─┤ ring ring ring ─ … ─ ring ring ring ├─ cap        rings every `step` metres,
//!        └── blend ──┘             └── blend ──┘             denser inside the blend zones
//!   w(bone) = ½ at the ends, rising smoothly to 1 over `blend` metres;
//!   the rest of the weight goes to `start_blend` / `end_blend`.
//! ```
//!
//! Two segments that meet at a joint with each other as blend partners get the same
//! ½ / ½ weights at the joint, so the surface stays closed when the joint bends.

use glam::{Mat4, Vec2, Vec3};
use puppetry_gltf::{Primitive, Topology};
use puppetry_rig::skinning::Influences;

/// One box swept from `start` to `end`, in the space the builder's transform maps to
/// model space (model space itself for the demo character).
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    /// Skin joint the box follows.
    pub bone: u16,
    /// Where the box starts (metres).
    pub start: Vec3,
    /// Where it ends (metres).
    pub end: Vec3,
    /// Half extents across the box: along `side` and along `axis × side`.
    pub half: Vec2,
    /// A direction not parallel to the box's axis; its part across the axis is the
    /// "width" direction of `half.x`.
    pub side: Vec3,
    /// Skin joint whose weight rises to ½ at `start`, if any.
    pub start_blend: Option<u16>,
    /// Skin joint whose weight rises to ½ at `end`, if any.
    pub end_blend: Option<u16>,
    /// Length of the blend zones (metres); clamped to half the box's length.
    pub blend: f32,
}

impl Segment {
    /// A rigid box (no blending) on `bone`.
    #[must_use]
    pub fn rigid(bone: u16, start: Vec3, end: Vec3, half: Vec2, side: Vec3) -> Self {
        Self {
            bone,
            start,
            end,
            half,
            side,
            start_blend: None,
            end_blend: None,
            blend: 0.0,
        }
    }
}

/// Collects the segments of one primitive (one material).
#[derive(Clone, Debug, Default)]
pub struct MeshBuilder {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    joints: Vec<u16>,
    weights: Vec<f32>,
    indices: Vec<u32>,
}

/// Points of the chamfered cross-section, counter-clockwise about the axis, and their
/// smooth normals, in (side, axis × side) coordinates.
fn cross_section(half: Vec2) -> ([Vec2; 8], [Vec2; 8]) {
    let c = 0.35 * half.x.min(half.y);
    let (w, h) = (half.x, half.y);
    let p = [
        Vec2::new(w, -h + c),
        Vec2::new(w, h - c),
        Vec2::new(w - c, h),
        Vec2::new(-w + c, h),
        Vec2::new(-w, h - c),
        Vec2::new(-w, -h + c),
        Vec2::new(-w + c, -h),
        Vec2::new(w - c, -h),
    ];
    // Face k joins p[k] and p[k+1]; its outward normal is the edge turned clockwise.
    let face: Vec<Vec2> = (0..8)
        .map(|k| {
            let e = p[(k + 1) % 8] - p[k];
            Vec2::new(e.y, -e.x).normalize_or_zero()
        })
        .collect();
    let mut n = [Vec2::ZERO; 8];
    for k in 0..8 {
        n[k] = (face[k] + face[(k + 7) % 8]).normalize_or_zero();
    }
    (p, n)
}

/// Smooth 0 → 1 on `[0, 1]`.
fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

impl MeshBuilder {
    /// An empty builder.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of vertices so far.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    fn vertex(&mut self, p: Vec3, n: Vec3, influences: [(u16, f32); 2]) {
        self.positions.push(p);
        self.normals.push(n);
        // Heavier influence first; unused slots are joint 0 with weight 0.
        let [mut a, mut b] = influences;
        if b.1 > a.1 {
            std::mem::swap(&mut a, &mut b);
        }
        if b.1 <= 0.0 {
            b = (0, 0.0);
        }
        self.joints.extend([a.0, b.0, 0, 0]);
        self.weights.extend([a.1, b.1, 0.0, 0.0]);
    }

    /// Adds one segment, mapping its points through `to_model` (an affine, rigid or
    /// uniformly scaled transform). A segment shorter than 1 µm is skipped.
    pub fn add(&mut self, seg: &Segment, to_model: Mat4) {
        let along = seg.end - seg.start;
        let length = along.length();
        if length < 1e-6 {
            return;
        }
        let u = along / length;
        let s = (seg.side - u * seg.side.dot(u)).normalize_or_zero();
        let s = if s == Vec3::ZERO {
            u.any_orthonormal_vector()
        } else {
            s
        };
        let t = u.cross(s);
        let (section, section_normals) = cross_section(seg.half);

        // Ring positions along the axis: dense inside the blend zones, ~5 cm apart between.
        let blend = seg.blend.clamp(0.0, 0.5 * length);
        let mut stations = vec![0.0f32];
        let zone = |stations: &mut Vec<f32>, from: f32, to: f32, n: usize| {
            for i in 1..=n {
                stations.push(from + (to - from) * i as f32 / n as f32);
            }
        };
        let has_start = seg.start_blend.is_some() && blend > 0.0;
        let has_end = seg.end_blend.is_some() && blend > 0.0;
        let a = if has_start { blend } else { 0.0 };
        let b = if has_end { length - blend } else { length };
        if has_start {
            zone(&mut stations, 0.0, a, 3);
        }
        let middle = ((b - a) / 0.05).ceil().max(1.0) as usize;
        if b - a > 1e-6 {
            zone(&mut stations, a, b, middle);
        }
        if has_end {
            zone(&mut stations, b, length, 3);
        }

        let weight_at = |x: f32| -> [(u16, f32); 2] {
            if let (Some(p), true) = (seg.start_blend, has_start && x < blend) {
                let w = 0.5 + 0.5 * smoothstep(x / blend);
                return [(seg.bone, w), (p, 1.0 - w)];
            }
            if let (Some(c), true) = (seg.end_blend, has_end && x > length - blend) {
                let w = 0.5 + 0.5 * smoothstep((length - x) / blend);
                return [(seg.bone, w), (c, 1.0 - w)];
            }
            [(seg.bone, 1.0), (seg.bone, 0.0)]
        };
        let normal_matrix = Mat4::from_mat3(glam::Mat3::from_mat4(to_model).inverse().transpose());
        let point =
            |x: f32, q: Vec2| to_model.transform_point3(seg.start + u * x + s * q.x + t * q.y);
        let dir = |v: Vec3| normal_matrix.transform_vector3(v).normalize_or_zero();

        // Side rings.
        let first = self.positions.len() as u32;
        for &x in &stations {
            let w = weight_at(x);
            for (q, n) in section.iter().zip(&section_normals) {
                self.vertex(point(x, *q), dir(s * n.x + t * n.y), w);
            }
        }
        for r in 0..stations.len() as u32 - 1 {
            for k in 0..8u32 {
                let k1 = (k + 1) % 8;
                let i0 = first + r * 8 + k;
                let i1 = first + r * 8 + k1;
                let j0 = i0 + 8;
                let j1 = i1 + 8;
                self.indices.extend([i0, i1, j1, i0, j1, j0]);
            }
        }
        // Caps, with their own flat normals.
        for (x, normal, flip) in [(0.0, -u, true), (length, u, false)] {
            let w = weight_at(x);
            let centre = self.positions.len() as u32;
            self.vertex(point(x, Vec2::ZERO), dir(normal), w);
            for q in &section {
                self.vertex(point(x, *q), dir(normal), w);
            }
            for k in 0..8u32 {
                let (a, b) = (centre + 1 + k, centre + 1 + (k + 1) % 8);
                if flip {
                    self.indices.extend([centre, b, a]);
                } else {
                    self.indices.extend([centre, a, b]);
                }
            }
        }
    }

    /// The finished primitive: triangles with POSITION, NORMAL, JOINTS_0/WEIGHTS_0 and
    /// indices, using `material`.
    #[must_use]
    pub fn build(self, material: usize) -> Primitive {
        Primitive {
            topology: Topology::Triangles,
            positions: self.positions,
            normals: Some(self.normals),
            tangents: None,
            uvs: [None, None],
            colors: None,
            influences: Some(Influences {
                per_vertex: 4,
                joints: self.joints,
                weights: self.weights,
            }),
            indices: Some(self.indices),
            material: Some(material),
            targets: Vec::new(),
        }
    }
}
