//! Closed-form two-bone IK: the lecture's planar two-link solution by the law of cosines,
//! lifted to 3-D.
//!
//! ```text
//!            mid (b)                  l1 = |b − a|, l2 = |c − b|, d = |t − a|
//!           /      \                  cos θ2 = (d² − l1² − l2²) / (2 l1 l2)
//!       l1 /        \ l2              (θ2: the relative elbow angle, 0 = straight;
//!         /          \                 the interior angle at b is π − θ2)
//!   start (a) ------- end (c) → target (t)
//! ```
//!
//! Steps: (1) clamp `d` into `[|l1 − l2|, l1 + l2]` (optionally easing it near full reach);
//! (2) rotate the middle joint about the bend axis so that the interior angle is `π − θ2`;
//! (3) rotate the start joint so that the end points at the target (a shortest arc, or the
//! best angle about its hinge axis for a hinge start); (4) with a pole point and a 3-DOF start,
//! twist the whole arm about the start→target line so that the middle joint lies on the
//! pole's side.
//!
//! The bend axis is the middle joint's hinge axis when it has one, else the normal of the
//! current bend plane, else (a straight arm) the plane through start, target and pole.
//! Of the two elbow solutions (`±θ2`), a pole picks the one whose middle joint ends nearer
//! the pole when the start joint cannot twist (a hinge); otherwise the one that keeps the
//! current bend direction, which [`TwoBoneJob::flip`] reverses.

use crate::group::{Group, arc};
use glam::{Mat3A, Quat, Vec3, Vec3A, Vec4};
use puppetry_rig::JointKind;

/// Inputs of one closed-form two-bone solve, all in model space unless said otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneJob {
    /// Start joint (shoulder, hip) position, model space.
    pub start_position: Vec3,
    /// Start joint rotation, model space (unit).
    pub start_rotation: Quat,
    /// Middle joint (elbow, knee) position, model space.
    pub mid_position: Vec3,
    /// Middle joint rotation, model space (unit).
    pub mid_rotation: Quat,
    /// Effector point (the end joint's origin, or a point fixed to it), model space.
    pub end_position: Vec3,
    /// Where the effector point should go, model space.
    pub target: Vec3,
    /// Model-space point the middle joint should bend towards, if any.
    pub pole: Option<Vec3>,
    /// The middle joint's hinge axis, **middle-joint-local**, if it is a hinge.
    pub mid_axis: Option<Vec3>,
    /// The start joint's hinge axis, **start-joint-local**, if it is a hinge (then the arm
    /// cannot twist about the start→target line).
    pub start_axis: Option<Vec3>,
    /// Soft reach: `Some(s)`, `s` in `(0, 1)`, eases the reach from `s · (l1 + l2)` on.
    pub soft: Option<f32>,
    /// Weight of the correction in `[0, 1]` (slerp from identity).
    pub weight: f32,
    /// Take the other elbow solution than the one the rules above choose.
    pub flip: bool,
}

/// Output of [`TwoBoneJob::run`]: local corrections to post-multiply into the joints' local
/// rotations (`local.rotation = local.rotation * correction`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneSolution {
    /// Correction of the start joint's local rotation.
    pub start_correction: Quat,
    /// Correction of the middle joint's local rotation.
    pub mid_correction: Quat,
    /// Where the effector point ends up, model space.
    pub end_position: Vec3,
    /// True when the target distance was within reach (and not softened), so the effector
    /// lands on the target up to rounding.
    pub reached: bool,
}

/// Cosine and sine of half the angle whose cosine and sine are `c` and `s`
/// (`c² + s² = 1`), by the half-angle formulas: no trigonometric call.
#[inline]
fn half_angle(c: f32, s: f32) -> (f32, f32) {
    // sin δ = 2 sin(δ/2) cos(δ/2): take the better-conditioned half from its square root
    // and the other from the sine, so small angles keep their precision.
    if c >= 0.0 {
        let ch = (0.5 * (1.0 + c)).sqrt();
        (ch, 0.5 * s / ch)
    } else {
        let sh = (0.5 * (1.0 - c)).sqrt().copysign(s);
        (0.5 * s / sh, sh)
    }
}

/// Rotation about the unit `axis` by the angle whose cosine and sine are `c` and `s`.
#[inline]
fn axis_cos_sin(axis: Vec3, c: f32, s: f32) -> Quat {
    let (ch, sh) = half_angle(c, s);
    Quat::from_xyzw(axis.x * sh, axis.y * sh, axis.z * sh, ch)
}

/// [`axis_cos_sin`] on SIMD vectors.
#[inline]
fn axis_cos_sin_a(axis: Vec3A, c: f32, s: f32) -> Quat {
    let (ch, sh) = half_angle(c, s);
    Quat::from_vec4((axis * sh).extend(ch))
}

/// The rotation taking the orthonormal right-handed frame `from` to `to`, by Shepperd's
/// branches on the matrix `Σ to_k from_kᵀ` (for the turns near a half turn, where the
/// branch-free form loses precision).
#[cold]
fn frame_rotation_matrix(from: [Vec3A; 3], to: [Vec3A; 3]) -> Quat {
    let col = |j: usize| to[0] * from[0][j] + to[1] * from[1][j] + to[2] * from[2][j];
    Quat::from_mat3a(&Mat3A::from_cols(col(0), col(1), col(2)))
}

/// The model-space rotation `d` as a correction in the frame of a joint with model rotation
/// `q` (unit): `q⁻¹ d q`, which keeps `d`'s scalar part and turns its vector part by `q⁻¹`
/// (one vector rotation instead of two quaternion products).
#[inline]
fn to_local(d: Quat, q: Quat) -> Quat {
    let v = q.inverse() * Vec3A::from_vec4(Vec4::from(d));
    Quat::from_vec4(v.extend(d.w))
}

/// Cosine and sine of the signed angle from `u` to `v` about the unit `axis`, both
/// projected onto the plane normal to it; `(1, 0)` when either projection vanishes.
#[inline]
fn cos_sin_about(axis: Vec3, u: Vec3, v: Vec3) -> (f32, f32) {
    let uu = u - axis * u.dot(axis);
    let vv = v - axis * v.dot(axis);
    let len = (uu.length_squared() * vv.length_squared()).sqrt();
    if len <= 1e-24 {
        return (1.0, 0.0);
    }
    let inv = 1.0 / len;
    (uu.dot(vv) * inv, axis.dot(uu.cross(vv)) * inv)
}

/// Four times the area of the triangle with sides `l1`, `l2`, `d` (Heron's formula as a
/// product of four factors): gives the sines of its angles without the
/// cancellation of `√(1 − cos²)`, and exactly 0 for a straight or folded arm.
#[inline]
fn four_area(l1: f32, l2: f32, d: f32) -> f32 {
    // The same expressions for the reach limits as `TwoBoneJob::reach`, so a clamped `d`
    // zeroes its factor exactly.
    let (dmax, dmin) = (l1 + l2, (l1 - l2).abs());
    ((dmax + d) * (dmax - d).max(0.0) * (d - dmin).max(0.0) * (d + dmin)).sqrt()
}

/// Shortest rotation from `u` to `v` (not unit), identity when either is zero.
#[inline]
fn arc_fast(u: Vec3, v: Vec3) -> Quat {
    let lens = (u.length_squared() * v.length_squared()).sqrt();
    if lens <= 1e-24 {
        return Quat::IDENTITY;
    }
    let d = u.dot(v);
    if d < -0.999_999 * lens {
        return arc(u, v);
    }
    let c = u.cross(v);
    let q = Quat::from_xyzw(c.x, c.y, c.z, lens + d);
    q * (1.0 / q.length())
}

impl TwoBoneJob {
    /// Runs the solve. Never returns NaN: zero-length bones, a target at the start joint and
    /// a straight arm all have defined results (a zero-length bone leaves the elbow as it is).
    /// No trigonometric calls: angles are carried as cosine–sine pairs.
    #[must_use]
    #[inline]
    pub fn run(&self) -> TwoBoneSolution {
        if let (Some(pole), None, None) = (self.pole, self.mid_axis, self.start_axis)
            && let Some(s) = self.run_pole_ball(pole)
        {
            return s;
        }
        self.run_general()
    }

    /// Reach distance after the soft-reach easing and the clamp into `[dmin, dmax]`, and
    /// whether the target itself is reached.
    #[inline]
    fn reach(&self, dist: f32, l1: f32, l2: f32) -> (f32, bool) {
        let dmax = l1 + l2;
        let dmin = (l1 - l2).abs();
        let mut d = dist;
        let mut reached = true;
        if let Some(s) = self.soft {
            let s = s.clamp(0.0, 1.0);
            let da = s * dmax;
            let span = dmax - da;
            if s < 1.0 && d > da && span > 0.0 {
                d = da + span * (1.0 - (-(d - da) / span).exp());
                reached = false;
            }
        }
        if d > dmax {
            d = dmax;
            reached = false;
        }
        if d < dmin {
            d = dmin;
            reached = false;
        }
        (d, reached)
    }

    /// The common case, a pole and no hinge axes, as one frame-to-frame rotation: the final
    /// elbow direction `ê′ = cos α t̂ + sin α p̂` (`t̂` towards the target, `p̂` the pole's
    /// direction normal to it, `cos α` by the law of cosines in the triangle start, elbow,
    /// end) and the final bend normal `±t̂ × p̂` fix the start joint's rotation as the one
    /// taking the current frame (bone `ab̂`, bend normal `n`) to that one, so the aim and the
    /// twist towards the pole come out of one frame-to-frame quaternion (no trigonometry,
    /// no branch but the rare turn near a half turn). Gives the
    /// same rotations as [`Self::run_general`] (which aims by a shortest arc, then twists),
    /// and where that one is ill-conditioned (a target out of reach: the arm ends straight)
    /// the bend plane still follows the pole. `None` for the degenerate inputs the general
    /// path handles: a zero-length bone, a straight arm, a target at the start joint, a
    /// pole on the start→target line.
    #[inline]
    fn run_pole_ball(&self, pole: Vec3) -> Option<TwoBoneSolution> {
        // SIMD vectors throughout, and the work ordered for a short critical path: what
        // does not depend on the reach `d` (the frames' vectors and their cross and dot
        // products) is formed while `d`, `cos α` and `sin α` are still being computed.
        let a = Vec3A::from(self.start_position);
        let ab = Vec3A::from(self.mid_position) - a;
        let v = Vec3A::from(self.end_position) - Vec3A::from(self.mid_position);
        let at = Vec3A::from(self.target) - a;
        let pa = Vec3A::from(pole) - a;
        let l1s = ab.length_squared();
        let l2s = v.length_squared();
        let dist2 = at.length_squared();
        let pa_at = pa.dot(at);
        // Current bend normal and signed elbow angle σ (its sine is positive about n).
        let u = -ab;
        let cross = u.cross(v);
        let cross_len = cross.length();
        // Normal of the new bend plane, `|at × pa| = dist · |pole offset normal to at|`.
        let bx = at.cross(pa);
        let bx2 = bx.length_squared();
        let l1 = l1s.sqrt();
        let l2 = l2s.sqrt();
        let dist = dist2.sqrt();
        let l12 = l1 * l2;
        if !(l1 > 1e-9
            && l2 > 1e-9
            && cross_len > 1e-7 * l12
            && dist > 1e-6 * (l1 + l2)
            && bx2 > 1e-12 * dist2 * pa.length_squared()
            && bx2 > 1e-30)
        {
            return None;
        }
        let inv_dist = 1.0 / dist;
        let inv_bx = 1.0 / bx2.sqrt();
        let t_hat = at * inv_dist;
        let p_hat = (pa - at * (pa_at * inv_dist * inv_dist)) * (dist * inv_bx);
        let sign = if self.flip { -1.0 } else { 1.0 };
        let b_hat = bx * (sign * inv_bx);
        // Old frame (ab̂, n, ab̂ × n); the new one is (c t̂ + s p̂, ±b̂, ±(s t̂ − c p̂)) with
        // c, s = cos α, sin α. The rotation between them, (Σ old × new, 1 + Σ old · new),
        // is linear in (c, s): its coefficients need no α.
        let x0 = ab * (1.0 / l1);
        let n = cross * (1.0 / cross_len);
        let z0 = x0.cross(n);
        let zs = z0 * sign;
        let axial_c = x0.cross(t_hat) - zs.cross(p_hat);
        let axial_s = x0.cross(p_hat) + zs.cross(t_hat);
        let axial_1 = n.cross(b_hat);
        let dot_c = x0.dot(t_hat) - zs.dot(p_hat);
        let dot_s = x0.dot(p_hat) + zs.dot(t_hat);
        let dot_1 = 1.0 + n.dot(b_hat);

        let (d, reached) = self.reach(dist, l1, l2);
        let four_area = four_area(l1, l2, d);
        let inv_l1d = 1.0 / (l1 * d);
        let cos_a = ((l1s + d * d - l2s) * (0.5 * inv_l1d)).clamp(-1.0, 1.0);
        let sin_a = four_area * (0.5 * inv_l1d);
        let w4 = dot_1 + cos_a * dot_c + sin_a * dot_s;
        let ds = if w4 > 0.04 {
            let axial = axial_1 + axial_c * cos_a + axial_s * sin_a;
            let q = axial.extend(w4);
            Quat::from_vec4(q * (1.0 / q.length()))
        } else {
            let x1 = t_hat * cos_a + p_hat * sin_a;
            let y1 = b_hat;
            let z1 = (t_hat * sin_a - p_hat * cos_a) * sign;
            frame_rotation_matrix([x0, n, z0], [x1, y1, z1])
        };

        // Elbow: rotate about n from σ to sign·ψ*, ψ* the interior angle for reach d.
        let inv_l12 = 1.0 / l12;
        let cos_s = u.dot(v) * inv_l12;
        let sin_s = cross_len * inv_l12;
        let cos_i = ((l1s + l2s - d * d) * (0.5 * inv_l12)).clamp(-1.0, 1.0);
        let sin_i = sign * four_area * (0.5 * inv_l12);
        let dm = axis_cos_sin_a(
            n,
            cos_i * cos_s + sin_i * sin_s,
            sin_i * cos_s - cos_i * sin_s,
        );

        let w = self.weight;
        let (ds, dm, end) = if w >= 1.0 {
            (ds, dm, Vec3::from(a + t_hat * d))
        } else {
            let w = w.max(0.0);
            let ds = Quat::IDENTITY.slerp(ds, w);
            let dm = Quat::IDENTITY.slerp(dm, w);
            (ds, dm, Vec3::from(a + ds * (dm * v + ab)))
        };
        Some(TwoBoneSolution {
            start_correction: to_local(ds, self.start_rotation),
            mid_correction: to_local(dm, self.mid_rotation),
            end_position: end,
            reached: reached && w >= 1.0,
        })
    }

    /// Every case: hinge axes, no pole, straight arms, zero-length bones.
    fn run_general(&self) -> TwoBoneSolution {
        let a = self.start_position;
        let b = self.mid_position;
        let c = self.end_position;
        let t = self.target;
        let ab = b - a;
        let v = c - b;
        let at = t - a;
        let l1s = ab.length_squared();
        let l2s = v.length_squared();
        let l1 = l1s.sqrt();
        let l2 = l2s.sqrt();
        let dist = at.length();
        let (d, reached) = self.reach(dist, l1, l2);

        let u = -ab;
        // Bend axis and the current signed elbow angle σ (cosine, sine) about it.
        let (n, cos_s, sin_s) = match self.mid_axis {
            Some(axis) => {
                let n = (self.mid_rotation * axis).normalize_or(Vec3::Z);
                let (cs, sn) = cos_sin_about(n, u, v);
                (n, cs, sn)
            }
            None => {
                let cross = u.cross(v);
                let len = cross.length();
                let l12 = l1 * l2;
                if len > 1e-7 * l12 && l12 > 0.0 {
                    let inv_len = 1.0 / len;
                    let inv_l12 = 1.0 / l12;
                    (cross * inv_len, u.dot(v) * inv_l12, len * inv_l12)
                } else {
                    // Straight (or folded) arm: the plane through start, target and pole.
                    let pole_dir = self.pole.map_or(Vec3::ZERO, |p| p - a);
                    let lever = if l1s > 0.0 { ab } else { at };
                    let n = match pole_dir.cross(lever).try_normalize() {
                        Some(n) => n,
                        None => lever.normalize_or(Vec3::X).any_orthonormal_vector(),
                    };
                    let (cs, sn) = cos_sin_about(n, u, v);
                    (n, cs, sn)
                }
            }
        };
        let elbow_ok = l1 > 1e-9 && l2 > 1e-9;
        // Interior angle ψ* from the law of cosines (cos ψ* = (l1² + l2² − d²) / (2 l1 l2)).
        let cos_i = if elbow_ok {
            ((l1s + l2s - d * d) / (2.0 * l1 * l2)).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        let sin_i = if elbow_ok {
            four_area(l1, l2, d) / (2.0 * l1 * l2)
        } else {
            0.0
        };
        let start_hinge = self
            .start_axis
            .map(|ax| (self.start_rotation * ax).normalize_or(Vec3::Z));

        let candidate = |sign: f32| -> (Quat, Quat, Vec3) {
            // δ = sign·ψ* − σ.
            let dm = if elbow_ok {
                let si = sign * sin_i;
                axis_cos_sin(n, cos_i * cos_s + si * sin_s, si * cos_s - cos_i * sin_s)
            } else {
                Quat::IDENTITY
            };
            let c1 = dm * v + ab;
            let ds = match start_hinge {
                Some(ns) => {
                    let (cs, sn) = cos_sin_about(ns, c1, at);
                    axis_cos_sin(ns, cs, sn)
                }
                None => {
                    let ds1 = arc_fast(c1, at);
                    match self.pole {
                        Some(pole) if dist > 0.0 => {
                            let axis = at * (1.0 / dist);
                            let (cs, sn) = cos_sin_about(axis, ds1 * ab, pole - a);
                            axis_cos_sin(axis, cs, sn) * ds1
                        }
                        _ => ds1,
                    }
                }
            };
            (ds, dm, c1)
        };
        let keep = if sin_s < 0.0 { -1.0 } else { 1.0 };
        let keep = if self.flip { -keep } else { keep };
        let (ds, dm, c1) = match (self.pole, start_hinge) {
            (Some(pole), Some(_)) => {
                let first = candidate(1.0);
                let second = candidate(-1.0);
                let near = |q: Quat| (a + q * ab - pole).length_squared();
                let pick_first = near(first.0) <= near(second.0);
                if pick_first != self.flip {
                    first
                } else {
                    second
                }
            }
            _ => candidate(keep),
        };
        let w = self.weight;
        let (ds, dm, end) = if w >= 1.0 {
            (ds, dm, a + ds * c1)
        } else {
            let w = w.max(0.0);
            let ds = Quat::IDENTITY.slerp(ds, w);
            let dm = Quat::IDENTITY.slerp(dm, w);
            (ds, dm, a + ds * (dm * v + ab))
        };
        TwoBoneSolution {
            start_correction: to_local(ds, self.start_rotation),
            mid_correction: to_local(dm, self.mid_rotation),
            end_position: end,
            reached: reached && w >= 1.0,
        }
    }
}

/// Solves a three-joint group (start, middle, end) in place. Returns the iteration count (1).
pub(crate) fn solve(g: &mut Group, soft: Option<f32>) -> u32 {
    debug_assert_eq!(g.len(), 3);
    let mut best: Option<(f32, [puppetry_rig::Transform; 3])> = None;
    let original = [g.local[0], g.local[1], g.local[2]];
    for flip in [false, true] {
        g.local[..3].copy_from_slice(&original);
        g.fk();
        solve_once(g, soft, flip);
        let err = g.cost();
        let better = best.as_ref().is_none_or(|(e, _)| err < *e - 1e-12);
        if better {
            best = Some((err, [g.local[0], g.local[1], g.local[2]]));
        }
        // The second elbow solution is only worth trying when limits may have cut the first.
        let limited = matches!(
            g.kinds[1],
            JointKind::Hinge { .. } | JointKind::Universal { .. } | JointKind::Ball { .. }
        ) || matches!(
            g.kinds[0],
            JointKind::Hinge { .. } | JointKind::Universal { .. } | JointKind::Ball { .. }
        );
        if g.all_reached() || !limited {
            break;
        }
    }
    if let Some((_, locals)) = best {
        g.local[..3].copy_from_slice(&locals);
        g.fk();
    }
    1
}

fn solve_once(g: &mut Group, soft: Option<f32>, flip: bool) {
    let e = g.effs[0];
    let offset_world = match e.orientation {
        // With an orientation target the end joint will be turned to it: aim its effector
        // point as it will sit then.
        Some(q) => q * (e.offset * g.scl[2]),
        None => g.rot[2] * (e.offset * g.scl[2]),
    };
    let end_position = g.pos[2] + offset_world;
    if let Some(target) = e.position {
        let target = end_position + e.position_weight * (target - end_position);
        let axis_of = |kind: &JointKind| match *kind {
            JointKind::Hinge { axis, .. } => Some(axis),
            _ => None,
        };
        let job = TwoBoneJob {
            start_position: g.pos[0],
            start_rotation: g.rot[0],
            mid_position: g.pos[1],
            mid_rotation: g.rot[1],
            end_position,
            target,
            pole: e.pole,
            mid_axis: axis_of(&g.kinds[1]),
            start_axis: axis_of(&g.kinds[0]),
            soft,
            weight: 1.0,
            flip,
        };
        let s = job.run();
        for (k, corr) in [(0, s.start_correction), (1, s.mid_correction)] {
            if !matches!(g.kinds[k], JointKind::Fixed | JointKind::Prismatic { .. }) {
                g.local[k].rotation = (g.local[k].rotation * corr).normalize();
                g.clamp(k);
            }
        }
        g.fk();
    }
    if let Some(q) = e.orientation
        && !matches!(g.kinds[2], JointKind::Fixed | JointKind::Prismatic { .. })
    {
        let want = g.rot[2].slerp(q, e.orientation_weight.clamp(0.0, 1.0));
        g.rotate_world(2, want * g.rot[2].inverse());
        g.clamp(2);
        g.fk();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// splitmix64 in [-1, 1).
    fn rand(state: &mut u64) -> f32 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 40) as f32 / (1u64 << 23) as f32 - 1.0
    }

    fn vec(state: &mut u64, r: f32) -> Vec3 {
        Vec3::new(rand(state), rand(state), rand(state)) * r
    }

    fn rotation(state: &mut u64) -> Quat {
        Quat::from_xyzw(rand(state), rand(state), rand(state), rand(state) + 1.5).normalize()
    }

    /// Where the elbow and the end go under a solution's corrections, model space.
    fn placed(job: &TwoBoneJob, s: &TwoBoneSolution) -> (Vec3, Vec3) {
        let ds = job.start_rotation * s.start_correction * job.start_rotation.inverse();
        let dm = job.mid_rotation * s.mid_correction * job.mid_rotation.inverse();
        let a = job.start_position;
        let ab = job.mid_position - a;
        let v = job.end_position - job.mid_position;
        (a + ds * ab, a + ds * (dm * v + ab))
    }

    /// Within 1e-4 rad of each other.
    fn same_rotation(p: Quat, q: Quat) -> bool {
        let r = p * q.conjugate();
        2.0 * Vec3::new(r.x, r.y, r.z).length() < 1e-4
    }

    #[test]
    fn pole_fast_path_matches_the_general_solve() {
        let mut state = 7;
        let mut fast = 0;
        for case in 0..20_000 {
            let a = vec(&mut state, 1.0);
            let job = TwoBoneJob {
                start_position: a,
                start_rotation: rotation(&mut state),
                mid_position: a + vec(&mut state, 1.0),
                mid_rotation: rotation(&mut state),
                end_position: a + vec(&mut state, 2.0),
                target: a + vec(&mut state, 1.5),
                pole: Some(a + vec(&mut state, 2.0)),
                mid_axis: None,
                start_axis: None,
                soft: (case % 5 == 0).then_some(0.8),
                weight: if case % 7 == 0 { 0.5 } else { 1.0 },
                flip: case % 3 == 0,
            };
            let Some(s) = job.run_pole_ball(job.pole.unwrap()) else {
                continue;
            };
            fast += 1;
            let g = job.run_general();
            assert_eq!(s.reached, g.reached, "{job:?}");
            let (elbow, end) = placed(&job, &s);
            let (l1, l2) = (
                (job.mid_position - a).length(),
                (job.end_position - job.mid_position).length(),
            );
            let tol = 2e-5 * (l1 + l2).max(1.0);
            assert!((s.end_position - end).length() < tol, "{job:?}: {s:?}");
            let to_target = job.target - a;
            let d = to_target.length();
            if job.weight >= 1.0 {
                // The end lies on the start→target line at the (eased, clamped) reach, the
                // elbow in the plane of that line and the pole, on the pole's side.
                let t_hat = to_target / d;
                let reach = (end - a).dot(t_hat);
                assert!((end - a - t_hat * reach).length() < tol, "{job:?}: {s:?}");
                if job.soft.is_none() {
                    let expected = d.clamp((l1 - l2).abs(), l1 + l2);
                    assert!(
                        (reach - expected).abs() < tol,
                        "{job:?}: {reach} vs {expected}"
                    );
                }
                let pa = job.pole.unwrap() - a;
                let p_hat = (pa - t_hat * pa.dot(t_hat)).normalize();
                let normal = t_hat.cross(p_hat);
                assert!((elbow - a).dot(normal).abs() < tol, "{job:?}: {s:?}");
                assert!((elbow - a).dot(p_hat) > -tol, "{job:?}: {s:?}");
            }
            // Where the general path is well-conditioned (the arm ends bent, the pole is off
            // the start→target line) the rotations agree, the bones' twist included.
            let eased = job.soft.is_some() && d > 0.8 * (l1 + l2);
            let pa = job.pole.unwrap() - a;
            let pole_off_line = to_target.cross(pa).length() > 0.05 * d * pa.length();
            if pole_off_line && !eased && d < 0.99 * (l1 + l2) && d > 1.01 * (l1 - l2).abs() {
                assert!(
                    same_rotation(s.start_correction, g.start_correction)
                        && same_rotation(s.mid_correction, g.mid_correction),
                    "{job:?}: {s:?} vs {g:?}"
                );
                let (elbow_g, end_g) = placed(&job, &g);
                assert!(
                    (elbow - elbow_g).length() < tol && (end - end_g).length() < tol,
                    "{job:?}: elbow {elbow} vs {elbow_g}, end {end} vs {end_g}"
                );
            }
            if s.reached {
                assert!((end - job.target).length() < tol, "{job:?}: {s:?}");
            }
        }
        assert!(fast > 19_000, "fast path taken {fast} times");
    }
}
