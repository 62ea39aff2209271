//! Cameras: explicit (eye, look-at, up, vertical field of view or orthographic height) or
//! framed automatically on world-space bounds from a preset direction; right-handed
//! (glTF: +Y up, the model faces +Z), depth 0..1 as wgpu wants.
//!
//! Near and far planes are not part of a camera: they are chosen per frame from the
//! bounds of everything drawn, so the model is never clipped.

use glam::{Mat4, Vec3};
use std::str::FromStr;
use thiserror::Error;

/// An axis-aligned box in world space (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (`min > max`); [`Self::union`] with it is the identity.
    pub const EMPTY: Self = Self {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// True when no point was added.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// Grows the box to hold `p` (non-finite points are ignored).
    pub fn add_point(&mut self, p: Vec3) {
        if p.is_finite() {
            self.min = self.min.min(p);
            self.max = self.max.max(p);
        }
    }

    /// The smallest box holding both.
    #[must_use]
    pub fn union(self, other: Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Centre point.
    #[must_use]
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Half the diagonal: the radius of the bounding sphere around [`Self::center`].
    #[must_use]
    pub fn radius(&self) -> f32 {
        (self.max - self.min).length() * 0.5
    }

    /// The eight corners.
    #[must_use]
    pub fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            Vec3::new(a.x, a.y, a.z),
            Vec3::new(b.x, a.y, a.z),
            Vec3::new(a.x, b.y, a.z),
            Vec3::new(b.x, b.y, a.z),
            Vec3::new(a.x, a.y, b.z),
            Vec3::new(b.x, a.y, b.z),
            Vec3::new(a.x, b.y, b.z),
            Vec3::new(b.x, b.y, b.z),
        ]
    }

    /// A usable box: the empty box becomes a unit cube at the origin, and a flat box
    /// gets a small thickness so framing never divides by zero.
    #[must_use]
    pub fn or_unit(self) -> Self {
        if self.is_empty() {
            return Self {
                min: Vec3::splat(-0.5),
                max: Vec3::splat(0.5),
            };
        }
        let pad = (self.radius() * 1e-3).max(1e-4);
        Self {
            min: self.min - Vec3::splat(pad),
            max: self.max + Vec3::splat(pad),
        }
    }
}

/// Where an auto-framed camera looks from. glTF models face +Z.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CameraPreset {
    /// From +Z, looking at the model's face.
    Front,
    /// From −Z.
    Back,
    /// From −X (the model's right-hand side, the viewer's left).
    Left,
    /// From +X.
    Right,
    /// From +Y, looking down, the model's front at the bottom of the image.
    Top,
    /// From front-right and a little above.
    #[default]
    ThreeQuarter,
}

/// An unknown preset name.
#[derive(Debug, Error, PartialEq, Eq)]
#[error("unknown camera preset {0:?} (use front, back, left, right, top or three-quarter)")]
pub struct PresetError(pub String);

impl FromStr for CameraPreset {
    type Err = PresetError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().to_ascii_lowercase().as_str() {
            "front" => Self::Front,
            "back" => Self::Back,
            "left" => Self::Left,
            "right" => Self::Right,
            "top" => Self::Top,
            "three-quarter" | "three_quarter" | "threequarter" | "3/4" => Self::ThreeQuarter,
            _ => return Err(PresetError(s.to_string())),
        })
    }
}

impl CameraPreset {
    /// Unit direction from the target towards the eye, and the up vector.
    #[must_use]
    pub fn direction_and_up(self) -> (Vec3, Vec3) {
        match self {
            Self::Front => (Vec3::Z, Vec3::Y),
            Self::Back => (Vec3::NEG_Z, Vec3::Y),
            Self::Left => (Vec3::NEG_X, Vec3::Y),
            Self::Right => (Vec3::X, Vec3::Y),
            Self::Top => (Vec3::Y, Vec3::NEG_Z),
            Self::ThreeQuarter => (Vec3::new(0.7, 0.35, 1.0).normalize(), Vec3::Y),
        }
    }
}

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective with this vertical field of view in degrees (0 < fov < 180).
    Perspective {
        /// Vertical field of view, degrees.
        fov_y_degrees: f32,
    },
    /// Orthographic, showing this many metres from the bottom to the top of the image.
    Orthographic {
        /// Visible height, metres.
        height: f32,
    },
}

impl Default for Projection {
    fn default() -> Self {
        Self::Perspective {
            fov_y_degrees: 45.0,
        }
    }
}

/// A camera in world space (metres), right-handed look-at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position, world space.
    pub eye: Vec3,
    /// The point looked at, world space.
    pub target: Vec3,
    /// Up direction (need not be orthogonal to the view direction, must not be parallel).
    pub up: Vec3,
    /// Projection.
    pub projection: Projection,
}

impl Camera {
    /// A camera that shows all of `bounds` from `preset`, filling about 90 % of the
    /// image's limiting side at this `aspect` (width / height).
    #[must_use]
    pub fn framing(
        bounds: Aabb,
        preset: CameraPreset,
        projection: Projection,
        aspect: f32,
    ) -> Self {
        let (dir, up) = preset.direction_and_up();
        Self::framing_along(bounds, dir, up, projection, aspect)
    }

    /// A camera that shows all of `bounds` looking from direction `dir` (unit, from the
    /// centre towards the eye) with `up`, every corner inside with a 10 % margin — the fit
    /// of [`Self::framing`] along any direction (the viewer's F key). An `up` parallel to
    /// `dir` is replaced by any perpendicular; a zero or non-finite `dir` by +Z.
    #[must_use]
    pub fn framing_along(
        bounds: Aabb,
        dir: Vec3,
        up: Vec3,
        projection: Projection,
        aspect: f32,
    ) -> Self {
        let bounds = bounds.or_unit();
        // A unit direction is kept as given, so a preset's framing is bit-for-bit the same.
        let dir = if dir.is_normalized() {
            dir
        } else {
            dir.try_normalize().unwrap_or(Vec3::Z)
        };
        let up = if dir.cross(up).length_squared() < 1e-8 {
            dir.any_orthonormal_vector()
        } else {
            up
        };
        let center = bounds.center();
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        // Camera basis: z towards the eye, x right, y up.
        let z = dir;
        let x = up.cross(z).normalize();
        let y = z.cross(x);
        let margin = 1.1;
        match projection {
            Projection::Perspective { fov_y_degrees } => {
                let fov = fov_y_degrees.clamp(1.0, 170.0).to_radians();
                let tan_y = (fov * 0.5).tan();
                let tan_x = tan_y * aspect;
                // Each corner must fit: |x_c| <= (d - z_c) tan_x / margin, likewise y.
                let d = bounds
                    .corners()
                    .iter()
                    .map(|c| {
                        let r = *c - center;
                        let (cx, cy, cz) = (r.dot(x), r.dot(y), r.dot(z));
                        (cz + cx.abs() * margin / tan_x).max(cz + cy.abs() * margin / tan_y)
                    })
                    .fold(0.0f32, f32::max);
                Self {
                    eye: center + dir * d.max(bounds.radius() * 1e-3),
                    target: center,
                    up,
                    projection,
                }
            }
            Projection::Orthographic { .. } => {
                let (mut hx, mut hy) = (0.0f32, 0.0f32);
                for c in bounds.corners() {
                    let r = c - center;
                    hx = hx.max(r.dot(x).abs());
                    hy = hy.max(r.dot(y).abs());
                }
                let height = (2.0 * hy).max(2.0 * hx / aspect) * margin;
                Self {
                    eye: center + dir * (bounds.radius() * 2.0),
                    target: center,
                    up,
                    projection: Projection::Orthographic { height },
                }
            }
        }
    }

    /// World → view matrix (right-handed, camera looks down −Z).
    #[must_use]
    pub fn view(&self) -> Mat4 {
        let fwd = (self.target - self.eye).normalize_or_zero();
        let up = if fwd.cross(self.up).length_squared() < 1e-12 {
            // Up parallel to the view direction: any perpendicular will do.
            fwd.any_orthonormal_vector()
        } else {
            self.up
        };
        let target = if fwd == Vec3::ZERO {
            self.eye + Vec3::NEG_Z
        } else {
            self.target
        };
        Mat4::look_at_rh(self.eye, target, up)
    }

    /// Near and far distances (metres, along the view direction) that keep every point
    /// of `visible` inside the frustum. The near plane is never closer than 1/10000 of
    /// the far one, so depth precision stays usable even when the eye is inside the box.
    #[must_use]
    pub fn near_far(&self, visible: Aabb) -> (f32, f32) {
        let view = self.view();
        let (mut near, mut far) = (f32::INFINITY, 0.0f32);
        for c in visible.or_unit().corners() {
            let depth = -view.transform_point3(c).z;
            near = near.min(depth);
            far = far.max(depth);
        }
        let far = (far * 1.05).max(1e-3);
        let floor = far * 1e-4;
        let near = match self.projection {
            Projection::Perspective { .. } => (near * 0.95).max(floor),
            // Orthographic depth is linear: the near plane may sit behind the eye.
            Projection::Orthographic { .. } => near - (far - near) * 0.05,
        };
        (near, far.max(near + 1e-3))
    }

    /// Clip ← world for a target of this `aspect` (width / height), with near and far
    /// from `visible` (see [`Self::near_far`]).
    #[must_use]
    pub fn view_proj(&self, aspect: f32, visible: Aabb) -> Mat4 {
        let (near, far) = self.near_far(visible);
        let proj = match self.projection {
            Projection::Perspective { fov_y_degrees } => Mat4::perspective_rh(
                fov_y_degrees.clamp(1.0, 170.0).to_radians(),
                aspect,
                near,
                far,
            ),
            Projection::Orthographic { height } => {
                let h = height.max(1e-6) * 0.5;
                let w = h * aspect;
                Mat4::orthographic_rh(-w, w, -h, h, near, far)
            }
        };
        proj * self.view()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb {
            min: Vec3::new(-1.0, 0.0, -0.5),
            max: Vec3::new(1.0, 2.0, 0.5),
        }
    }

    /// Every corner of the framed box projects inside the image, and the box fills it.
    #[test]
    fn framing_keeps_every_corner_inside() {
        for preset in [
            CameraPreset::Front,
            CameraPreset::Back,
            CameraPreset::Left,
            CameraPreset::Right,
            CameraPreset::Top,
            CameraPreset::ThreeQuarter,
        ] {
            for projection in [
                Projection::default(),
                Projection::Orthographic { height: 1.0 },
            ] {
                for aspect in [0.5, 1.0, 2.0] {
                    let b = unit_box();
                    let cam = Camera::framing(b, preset, projection, aspect);
                    let vp = cam.view_proj(aspect, b);
                    let mut extent = 0.0f32;
                    for c in b.corners() {
                        let p = vp.project_point3(c);
                        assert!(p.x.abs() <= 1.0 && p.y.abs() <= 1.0, "{preset:?} {p}");
                        assert!((0.0..=1.0).contains(&p.z), "{preset:?} depth {p}");
                        extent = extent.max(p.x.abs()).max(p.y.abs());
                    }
                    assert!(
                        extent > 0.8,
                        "{preset:?} {projection:?} {aspect} fills only {extent}"
                    );
                }
            }
        }
    }

    #[test]
    fn front_looks_down_negative_z() {
        let cam = Camera::framing(unit_box(), CameraPreset::Front, Projection::default(), 1.0);
        assert!((cam.target - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-5);
        assert!(cam.eye.z > 1.0 && cam.eye.x.abs() < 1e-5);
    }

    #[test]
    fn near_far_bracket_the_box() {
        let cam = Camera {
            eye: Vec3::new(0.0, 0.0, 10.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::default(),
        };
        let (n, f) = cam.near_far(Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        });
        assert!(n <= 9.0 && n > 8.0, "{n}");
        assert!((11.0..12.0).contains(&f), "{f}");
    }

    #[test]
    fn presets_parse() {
        assert_eq!(
            "three-quarter".parse::<CameraPreset>(),
            Ok(CameraPreset::ThreeQuarter)
        );
        assert_eq!("Top".parse::<CameraPreset>(), Ok(CameraPreset::Top));
        assert!("diagonal".parse::<CameraPreset>().is_err());
    }
}
