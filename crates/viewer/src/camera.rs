//! The viewer's camera controls on top of [`puppetry_render::Camera`]: turntable orbit
//! about the world +Y axis and the view's right axis, pan in the view plane, dolly zoom,
//! framing the bounds along the current direction (the F key), the keys of the six
//! presets; and the projection of world points to 3-D view pixels and back (for IK target
//! gizmos). The preset and explicit-eye cameras themselves are the session's
//! `RenderSpec::camera_for`, as in `puppetry render`; orbiting starts from there.
//!
//! Pixels are 3-D view pixels: origin at the top-left of the view, +x right, +y down.

use glam::{Quat, Vec2, Vec3};
use puppetry_render::{Aabb, Camera, CameraPreset, Projection};

/// Radians of orbit per pixel of drag.
pub const ORBIT_RADIANS_PER_PIXEL: f32 = 0.008;

/// Dolly factor per wheel step (one notch in lines): distance × 0.9 per step in.
pub const ZOOM_PER_STEP: f32 = 0.9;

/// The camera's right, up (both unit, world space) and forward (unit, eye → target).
#[must_use]
pub fn basis(cam: &Camera) -> (Vec3, Vec3, Vec3) {
    let view = cam.view();
    let inv = view.inverse();
    let right = inv.x_axis.truncate().normalize_or_zero();
    let up = inv.y_axis.truncate().normalize_or_zero();
    let fwd = -inv.z_axis.truncate().normalize_or_zero();
    (right, up, fwd)
}

/// Turntable orbit about the target: `yaw` radians about world +Y (positive carries a
/// camera on +Z towards +X), then `pitch` about the view's right axis
/// (positive lifts the camera). The pitch stops 1° short of the poles.
pub fn orbit(cam: &mut Camera, yaw: f32, pitch: f32) {
    if !(yaw.is_finite() && pitch.is_finite()) {
        return;
    }
    let offset = cam.eye - cam.target;
    let dist = offset.length();
    if dist <= 0.0 {
        return;
    }
    let yaw_q = Quat::from_axis_angle(Vec3::Y, yaw);
    let mut offset = yaw_q * offset;
    let mut up = yaw_q * cam.up;
    let dir = offset / dist;
    // Elevation of the eye above the horizontal plane, radians.
    let elevation = dir.y.clamp(-1.0, 1.0).asin();
    let limit = 89f32.to_radians();
    let new_elevation = (elevation + pitch).clamp(-limit, limit);
    let right = up.cross(dir).try_normalize().unwrap_or(Vec3::X);
    let pitch_q = Quat::from_axis_angle(right, -(new_elevation - elevation));
    offset = pitch_q * offset;
    up = pitch_q * up;
    // Top view's up (-Z) turns back towards +Y as the camera leaves the pole.
    if up.y < 0.5 {
        let fwd = -offset.normalize();
        let r = fwd.cross(Vec3::Y).try_normalize().unwrap_or(right);
        up = r.cross(fwd).normalize();
        if up.y < 0.0 {
            up = -up;
        }
    }
    cam.eye = cam.target + offset;
    cam.up = up;
}

/// World units per pixel at the target's depth, for a view `height` pixels tall.
#[must_use]
pub fn units_per_pixel(cam: &Camera, height: f32) -> f32 {
    let h = height.max(1.0);
    match cam.projection {
        Projection::Perspective { fov_y_degrees } => {
            let d = (cam.target - cam.eye).length();
            2.0 * d * (fov_y_degrees.clamp(1.0, 170.0).to_radians() * 0.5).tan() / h
        }
        Projection::Orthographic { height } => height / h,
    }
}

/// Pans eye and target so the point under the cursor follows a drag of `delta` pixels
/// (+x right, +y down) in a view `height` pixels tall.
pub fn pan(cam: &mut Camera, delta: Vec2, height: f32) {
    if !delta.is_finite() {
        return;
    }
    let (right, up, _) = basis(cam);
    let s = units_per_pixel(cam, height);
    let shift = (-right * delta.x + up * delta.y) * s;
    cam.eye += shift;
    cam.target += shift;
}

/// Dolly: `steps` wheel steps towards the target (negative: away). Orthographic cameras
/// scale their height instead.
pub fn zoom(cam: &mut Camera, steps: f32) {
    if !steps.is_finite() {
        return;
    }
    let f = ZOOM_PER_STEP.powf(steps.clamp(-50.0, 50.0));
    match &mut cam.projection {
        Projection::Perspective { .. } => {
            let offset = (cam.eye - cam.target) * f;
            if offset.length() > 1e-5 {
                cam.eye = cam.target + offset;
            }
        }
        Projection::Orthographic { height } => *height = (*height * f).max(1e-5),
    }
}

/// Frames `bounds` along the camera's current direction and up ([`Camera::framing_along`]:
/// the fit of the presets, every corner inside with a 10 % margin).
#[must_use]
pub fn frame_along(cam: &Camera, bounds: Aabb, aspect: f32) -> Camera {
    Camera::framing_along(bounds, cam.eye - cam.target, cam.up, cam.projection, aspect)
}

/// The preset bound to keys 1–6: front, back, left, right, top, three-quarter.
#[must_use]
pub fn preset_for_key(n: u8) -> Option<CameraPreset> {
    Some(match n {
        1 => CameraPreset::Front,
        2 => CameraPreset::Back,
        3 => CameraPreset::Left,
        4 => CameraPreset::Right,
        5 => CameraPreset::Top,
        6 => CameraPreset::ThreeQuarter,
        _ => return None,
    })
}

/// Projects a world point to view pixels of a `size` view; `None` behind the camera.
#[must_use]
pub fn project(cam: &Camera, size: Vec2, p: Vec3) -> Option<Vec2> {
    let aspect = size.x.max(1.0) / size.y.max(1.0);
    // x and y do not depend on near/far; any box that holds the point will do.
    let vp = cam.view_proj(
        aspect,
        Aabb {
            min: p - Vec3::ONE,
            max: p + Vec3::ONE,
        },
    );
    let clip = vp * p.extend(1.0);
    if clip.w <= 1e-6 && matches!(cam.projection, Projection::Perspective { .. }) {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some(Vec2::new(
        (ndc.x + 1.0) * 0.5 * size.x,
        (1.0 - ndc.y) * 0.5 * size.y,
    ))
}

/// The point under view pixel `px` on the plane through `anchor` that faces the camera
/// (normal = view direction): where a dragged gizmo goes.
#[must_use]
pub fn unproject_on_plane(cam: &Camera, size: Vec2, px: Vec2, anchor: Vec3) -> Option<Vec3> {
    let (right, up, fwd) = basis(cam);
    let ndc = Vec2::new(
        px.x / size.x.max(1.0) * 2.0 - 1.0,
        1.0 - px.y / size.y.max(1.0) * 2.0,
    );
    let aspect = size.x.max(1.0) / size.y.max(1.0);
    let (origin, dir) = match cam.projection {
        Projection::Perspective { fov_y_degrees } => {
            let tan_y = (fov_y_degrees.clamp(1.0, 170.0).to_radians() * 0.5).tan();
            let d = fwd + right * ndc.x * tan_y * aspect + up * ndc.y * tan_y;
            (cam.eye, d.normalize())
        }
        Projection::Orthographic { height } => {
            let h = height * 0.5;
            (cam.eye + right * ndc.x * h * aspect + up * ndc.y * h, fwd)
        }
    };
    let denom = dir.dot(fwd);
    if denom.abs() < 1e-6 {
        return None;
    }
    let t = (anchor - origin).dot(fwd) / denom;
    (t > 0.0).then(|| origin + dir * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera {
            eye: Vec3::new(0.0, 1.0, 5.0),
            target: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::Y,
            projection: Projection::default(),
        }
    }

    fn close(a: Vec3, b: Vec3, tol: f32) {
        assert!(
            (a - b).length() <= tol,
            "{a} vs {b} (diff {})",
            (a - b).length()
        );
    }

    #[test]
    fn orbit_keeps_distance_and_turns_about_y() {
        let mut c = cam();
        orbit(&mut c, std::f32::consts::FRAC_PI_2, 0.0);
        // Yaw +90° moves the eye from +Z to +X (the camera goes right around the model).
        close(c.eye, Vec3::new(5.0, 1.0, 0.0), 1e-4);
        orbit(&mut c, 0.0, 30f32.to_radians());
        assert!(((c.eye - c.target).length() - 5.0).abs() < 1e-4);
        let elev = ((c.eye - c.target).normalize().y).asin().to_degrees();
        assert!((elev - 30.0).abs() < 1e-3, "{elev}");
        orbit(&mut c, 0.0, 3.0);
        let elev = ((c.eye - c.target).normalize().y).asin().to_degrees();
        assert!((elev - 89.0).abs() < 1e-3, "{elev}");
    }

    #[test]
    fn pan_moves_the_target_under_the_cursor() {
        let mut c = cam();
        let size = Vec2::new(200.0, 100.0);
        let before = project(&c, size, Vec3::new(0.0, 1.0, 0.0)).unwrap();
        pan(&mut c, Vec2::new(10.0, -4.0), size.y);
        // The old target point follows the cursor.
        let after = project(&c, size, Vec3::new(0.0, 1.0, 0.0)).unwrap();
        assert!(
            (after - before - Vec2::new(10.0, -4.0)).length() < 1e-3,
            "{before} {after}"
        );
    }

    #[test]
    fn zoom_scales_distance() {
        let mut c = cam();
        zoom(&mut c, 2.0);
        assert!(((c.eye - c.target).length() - 5.0 * 0.81).abs() < 1e-4);
        zoom(&mut c, -2.0);
        assert!(((c.eye - c.target).length() - 5.0).abs() < 1e-4);
    }

    #[test]
    fn unproject_inverts_project() {
        let c = cam();
        let size = Vec2::new(320.0, 240.0);
        for p in [
            Vec3::new(0.3, 1.2, 0.0),
            Vec3::new(-1.0, 0.5, 1.0),
            Vec3::new(0.0, 1.0, -2.0),
        ] {
            let px = project(&c, size, p).unwrap();
            let q = unproject_on_plane(&c, size, px, p).unwrap();
            close(q, p, 1e-4);
        }
        // A drag on the camera-facing plane stays at the anchor's depth.
        let anchor = Vec3::new(0.0, 1.0, 0.0);
        let q = unproject_on_plane(&c, size, Vec2::new(200.0, 100.0), anchor).unwrap();
        assert!(q.z.abs() < 1e-5, "{q}");
    }

    #[test]
    fn frame_along_matches_preset_framing_in_the_preset_direction() {
        let b = Aabb {
            min: Vec3::new(-1.0, 0.0, -0.5),
            max: Vec3::new(1.0, 2.0, 0.5),
        };
        for preset in [
            CameraPreset::Front,
            CameraPreset::ThreeQuarter,
            CameraPreset::Left,
        ] {
            let c = Camera::framing(b, preset, Projection::default(), 1.5);
            let mut moved = c;
            zoom(&mut moved, 5.0);
            let f = frame_along(&moved, b, 1.5);
            close(f.eye, c.eye, 1e-3);
            close(f.target, c.target, 1e-5);
        }
    }

    #[test]
    fn top_view_orbit_recovers_y_up() {
        let b = Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        };
        let mut c = Camera::framing(b, CameraPreset::Top, Projection::default(), 1.0);
        orbit(&mut c, 0.0, -1.0);
        assert!(c.up.y > 0.0, "{}", c.up);
        assert!(c.eye.is_finite());
    }
}
