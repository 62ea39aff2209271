//! The Jacobian family: transpose, pseudo-inverse, damped least squares and selectively
//! damped least squares, on a stacked Jacobian of every effector solved together.
//!
//! # The Jacobian
//! Columns, one per degree of freedom, as the lecture derives them: a revolute degree of
//! freedom about the unit model-space axis `n` through the joint's position `p` moves effector
//! point `E` by `n × (E − p)` and turns the effector by `n` per radian; a prismatic one with
//! model-space direction `n` moves it by `n` and does not turn it. A free or ball joint has
//! three revolute columns about the model axes X, Y, Z (its step is applied as one
//! model-space rotation vector); a hinge one about its axis; a universal joint two. A column
//! is zero in an effector's rows when the joint is not above that effector.
//!
//! Rows come in blocks of three: for each effector with a position target its (per-axis
//! weighted) position, for each with an orientation target its orientation, scaled by the
//! chain length `L` so metres and radians weigh alike; each block is multiplied by the
//! target's weight. The error vector `e` stacks the same blocks, each clamped to
//! `max_error_step · L` (Buss's D_max) so one linearised step never aims too far.
//!
//! # Steps
//! - `jt`: `Δθ = α Jᵀe` with Buss's optimal `α = ⟨e, JJᵀe⟩ / ⟨JJᵀe, JJᵀe⟩`; backtracking.
//! - `pinv`: `Δθ = Σ_{σᵢ > c·σ_max} vᵢ (uᵢ·e) / σᵢ` from the SVD, backtracking, with two
//!   ways out of singular poses. When the step needs halving, the steps truncated further
//!   (without the smallest singular value, then the next, …) are tried too, and the best
//!   taken: near a singularity the small singular value's direction asks for a huge step
//!   that the arm cannot follow (a stretched arm lengthening), and clamping it shrinks the
//!   useful directions with it, so the truncated step wins. At a stationary point that is
//!   not the target (a straight arm whose target lies along it, one folded or pointing
//!   away from it) the first order sees no way on: after the transpose direction, joint
//!   directions that leave the effector still to first order are tried, then turns of the
//!   root, and the curvature decides.
//! - `dls`: `Δθ = Jᵀ (JJᵀ + λ²I)⁻¹ e` (or `(JᵀJ + λ²I)⁻¹ Jᵀe` when there are fewer
//!   columns than rows), by Cholesky; the damping adapts Levenberg–Marquardt style: a step
//!   that lowers the error is kept and λ halves; one that does not is undone and λ grows
//!   fourfold. Near a singularity or out of reach the undamped step fails, so λ grows exactly
//!   there; far from one it shrinks towards plain Gauss–Newton.
//! - `sdls`: Buss & Kim 2005: each singular direction `i` gets its own clamp
//!   `γᵢ = γ_max · min(1, Nᵢ / Mᵢ)`, `Nᵢ = Σ_l ‖uᵢ,l‖`, `Mᵢ = σᵢ⁻¹ Σⱼ |vⱼᵢ| Σ_l ‖J_lj‖`
//!   (`l` over the 3-row blocks), and the sum is clamped to `γ_max` again
//!   (`SolveSettings::sdls_gamma_max`, default 5π: see there why not Buss and Kim's π/4).
//!   Unlike Buss and Kim, a step that does not lower the error is halved (backtracking),
//!   and the solve ends when none helps, so an unreachable target leaves the chain
//!   stretched and still instead of oscillating.
//!
//! `pinv` and `sdls` take the thin SVD from the eigen-decomposition of the smaller Gram
//! matrix (nalgebra's `SymmetricEigen`, on the stack up to 6 × 6), which for the usual
//! 6 × n or 3 × n Jacobian costs a fraction of a full SVD of the dynamic matrix; `dls`
//! solves with nalgebra's Cholesky, also on the stack up to 6 × 6. That decomposition is
//! most of an SDLS iteration on a 6-D target (about 55 % of arm7-6d's time).
//!
//! Every step is clamped into the joint limits before the next Jacobian; the best pose seen
//! is the one kept, so an unreachable target never ends on an oscillation. A hinge is
//! stepped as its one parameter: its angle (measured once per solve, then carried) moves by
//! the step and is clamped as a number, and its rotation is set from it, so no rotation is
//! composed and projected back onto the axis.

use crate::constraints;
use crate::group::{Group, from_rotation_vector};
use crate::problem::{SolveSettings, Solver};
use glam::{Quat, Vec3, Vec3A};
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, DimDiff, DimSub, U1};
use puppetry_rig::{JointKind, Transform};

/// Convergence tolerance of the Gram matrices' eigen-decompositions (nalgebra's QR sweeps
/// stop when an off-diagonal entry is below this times its neighbouring diagonal ones).
/// The Jacobian comes from `f32` poses, good to ~1e-7 relative; 1e-10 is a thousand times
/// finer than that and saves the last sweeps that `f64::EPSILON` would take (arm7-6d SDLS
/// 3.5 % faster, the same solutions).
const EIGEN_TOLERANCE: f64 = 1e-10;

/// A Jacobian whose smallest singular value is at least this share of its largest has
/// the next iteration's Gram matrix decomposed in `f32` (a third cheaper than `f64`, the
/// most expensive part of an SDLS or pinv iteration): its eigenvalues then span at most
/// 1 : 1e5, so `f32`'s rounding (about 1e-7 of the largest) moves the smallest by under
/// 1 % and its singular value by under 0.5 %, and the singular vectors stay orthonormal to
/// about 1e-7. Near a singularity (a stretched arm reaching for an unreachable target) the
/// ratio is smaller and `f64` is used, as for the first iteration of every solve. arm7-6d
/// SDLS: the same iterations and reach, 9 % faster.
const SINGLE_PRECISION_CONDITION: f64 = 3e-3;

/// `jt` and `pinv`: the largest joint change one step may try, radians (before the line
/// search halves it).
const LINE_SEARCH_MAX_STEP: f64 = std::f32::consts::FRAC_PI_4 as f64;

/// Lengths a line search tries: the step, then halved, at most this many in all.
const LINE_SEARCH_TRIES: u32 = 10;

/// `pinv`: pseudo-random escape directions tried (each both ways, see [`escape_step`])
/// when no step lowers the cost at a singular pose.
const PINV_ESCAPES: u64 = 2;

/// `pinv`: lengths an escape direction is tried at (π/4, π/8, π/16). The derivative is
/// zero along it, so what decides is the curvature, the same at every small length.
const PINV_ESCAPE_TRIES: u32 = 3;

/// Scratch buffers, kept in the context between solves.
#[derive(Default)]
pub(crate) struct Scratch {
    jac: DMatrix<f64>,
    err: DVector<f64>,
    step: DVector<f64>,
    tmp: DVector<f64>,
    normal: DMatrix<f64>,
    /// Thin SVD of `jac`: `u` (m × k), `sigma` (k), `v` (n × k).
    u: DMatrix<f64>,
    sigma: DVector<f64>,
    v: DMatrix<f64>,
    /// The pose each step starts from (restored when a step is rejected), and the
    /// angles of its hinges (0 for other joints): the Jacobian solvers step a hinge's
    /// angle and set its rotation from it, instead of composing rotations and
    /// projecting the result back onto the axis and into the limits.
    saved: Vec<Transform>,
    saved_angles: Vec<f32>,
    /// The model-space positions, rotations and scales of `saved`: a free or ball joint's
    /// step is a model-space rotation turned into a local one through its parent's model
    /// rotation, which must be the saved pose's, not that of the last step tried.
    saved_pos: Vec<Vec3>,
    saved_rot: Vec<Quat>,
    saved_scl: Vec<f32>,
    /// The hinge angles of the pose the last `apply` made.
    angles: Vec<f32>,
    best: Vec<Transform>,
    start: Vec<Transform>,
    rows: usize,
    cols: usize,
    /// Whether the last thin SVD's condition allows the next one in `f32` (see
    /// [`SINGLE_PRECISION_CONDITION`]).
    well_conditioned: bool,
}

fn clamp_mag(v: Vec3, max: f32) -> Vec3 {
    let l = v.length();
    if l > max && l > 0.0 { v * (max / l) } else { v }
}

/// Fills `s.jac` and `s.err` for the group's current pose.
fn build(g: &Group, s: &mut Scratch, dmax: f32) {
    let l = g.length;
    let mut rows = 0;
    for e in &g.effs {
        if e.position.is_some() {
            rows += 3;
        }
        if e.orientation.is_some() && e.orientation_weight > 0.0 {
            rows += 3;
        }
    }
    let cols: usize = (0..g.len()).map(|k| g.dof(k)).sum();
    if s.jac.nrows() != rows || s.jac.ncols() != cols {
        s.jac.resize_mut(rows, cols, 0.0);
        s.err.resize_vertically_mut(rows, 0.0);
        s.step.resize_vertically_mut(cols, 0.0);
    }
    s.rows = rows;
    s.cols = cols;
    s.jac.fill(0.0);
    // Error vector.
    let mut r = 0;
    for c in 0..g.effs.len() {
        let e = &g.effs[c];
        if e.position.is_some() {
            let v = clamp_mag(g.position_error(c), dmax) * e.weight;
            s.err[r] = f64::from(v.x);
            s.err[r + 1] = f64::from(v.y);
            s.err[r + 2] = f64::from(v.z);
            r += 3;
        }
        if e.orientation.is_some() && e.orientation_weight > 0.0 {
            let v = clamp_mag(g.orientation_error(c) * (l * e.orientation_weight), dmax) * e.weight;
            s.err[r] = f64::from(v.x);
            s.err[r + 1] = f64::from(v.y);
            s.err[r + 2] = f64::from(v.z);
            r += 3;
        }
    }
    // Columns.
    let mut col = 0;
    for k in 0..g.len() {
        // 16-byte vectors: stored and reloaded whole (a Vec3 is written as 8 + 4 bytes
        // and read back by loads that straddle the two, which defeats store forwarding).
        let mut axes = [Vec3A::ZERO; 3];
        let (count, slide) = match g.kinds[k] {
            JointKind::Fixed => (0, false),
            JointKind::Free | JointKind::Ball { .. } => {
                axes = [Vec3A::X, Vec3A::Y, Vec3A::Z];
                (3, false)
            }
            JointKind::Hinge { axis, .. } => {
                axes[0] = g.hinge_axis_world(k, axis).into();
                (1, false)
            }
            JointKind::Universal { axes: a, .. } => {
                let [n0, n1] = g.universal_axes_world(k, a);
                axes[0] = n0.into();
                axes[1] = n1.into();
                (2, false)
            }
            JointKind::Prismatic { axis, .. } => {
                axes[0] = g.prismatic_dir_world(k, axis).into();
                (1, true)
            }
        };
        let p = g.pos[k];
        for n in axes[..count].iter().map(|&n| Vec3::from(n)) {
            let mut r = 0;
            for c in 0..g.effs.len() {
                let e = &g.effs[c];
                let moves = g.affects[k] & (1u64 << c) != 0;
                if e.position.is_some() {
                    if moves {
                        let v = if slide {
                            n
                        } else {
                            n.cross(g.effector_point(c) - p)
                        } * e.position_weight
                            * e.weight;
                        s.jac[(r, col)] = f64::from(v.x);
                        s.jac[(r + 1, col)] = f64::from(v.y);
                        s.jac[(r + 2, col)] = f64::from(v.z);
                    }
                    r += 3;
                }
                if e.orientation.is_some() && e.orientation_weight > 0.0 {
                    if moves && !slide {
                        let v = n * (l * e.orientation_weight * e.weight);
                        s.jac[(r, col)] = f64::from(v.x);
                        s.jac[(r + 1, col)] = f64::from(v.y);
                        s.jac[(r + 2, col)] = f64::from(v.z);
                    }
                    r += 3;
                }
            }
            col += 1;
        }
    }
}

/// Applies `scale · s.step` to the pose `s.saved` (which `g.local` holds on entry),
/// clamped into the limits, and redoes FK.
fn apply(g: &mut Group, s: &mut Scratch, scale: f64) {
    let mut i = 0;
    let step = &s.step;
    let d = |i: usize| (step[i] * scale) as f32;
    for k in 0..g.len() {
        match g.kinds[k] {
            JointKind::Fixed => continue,
            JointKind::Free | JointKind::Ball { .. } => {
                let v = Vec3::new(d(i), d(i + 1), d(i + 2));
                i += 3;
                g.rotate_world(k, from_rotation_vector(v));
            }
            JointKind::Hinge { axis, min, max } => {
                // Within the limits by construction: no clamp to run.
                let angle = constraints::step_hinge_angle(s.saved_angles[k], d(i), min, max);
                s.angles[k] = angle;
                g.local[k].rotation = constraints::hinge_rotation(&g.rest[k], axis, angle);
                i += 1;
                continue;
            }
            JointKind::Universal { axes, .. } => {
                g.add_universal(k, axes, d(i), d(i + 1));
                i += 2;
            }
            JointKind::Prismatic { axis, .. } => {
                let dir = g.rest[k].rotation * axis.normalize_or(Vec3::X);
                g.local[k].translation += dir * d(i);
                i += 1;
            }
        }
        g.clamp(k);
    }
    g.fk();
}

/// Remembers the group's pose, hinge angles and FK as the one each step starts from.
fn save(g: &Group, s: &mut Scratch) {
    s.saved.clone_from(&g.local);
    s.saved_angles.clone_from(&s.angles);
    s.saved_pos.clone_from(&g.pos);
    s.saved_rot.clone_from(&g.rot);
    s.saved_scl.clone_from(&g.scl);
}

/// Puts the group back at `s.saved`, FK included.
fn restore(g: &mut Group, s: &mut Scratch) {
    g.local.copy_from_slice(&s.saved);
    s.angles.copy_from_slice(&s.saved_angles);
    g.pos.copy_from_slice(&s.saved_pos);
    g.rot.copy_from_slice(&s.saved_rot);
    g.scl.copy_from_slice(&s.saved_scl);
}

fn clamp_max_abs(v: &mut DVector<f64>, max: f64) {
    let m = v.amax();
    if m > max && m > 0.0 {
        *v *= max / m;
    }
}

/// [`dls_step`] for a `K × K` normal matrix (`K = min(m, n) ≤ 6`), on the stack: the
/// Gram matrix by [`gram`] and nalgebra's fixed-size Cholesky. `Some(false)` when the
/// damped matrix is not positive definite.
fn dls_fixed<const K: usize>(s: &mut Scratch, l2: f64) -> Option<bool> {
    let (m, n) = (s.rows, s.cols);
    let wide = m <= n;
    let jac = s.jac.as_slice();
    let mut g = gram::<K>(jac, m, wide);
    for (i, row) in g.iter_mut().enumerate() {
        row[i] += l2;
    }
    // Symmetric, so row- and column-major storage agree.
    let g = nalgebra::SMatrix::<f64, K, K>::from_array_storage(nalgebra::ArrayStorage(g));
    let Some(ch) = nalgebra::Cholesky::new(g) else {
        return Some(false);
    };
    let err = s.err.as_slice();
    let step = s.step.as_mut_slice();
    if wide {
        // (J Jᵀ + λ²I) y = e, Δθ = Jᵀ y.
        let y = ch.solve(&nalgebra::SVector::<f64, K>::from_column_slice(&err[..K]));
        for (st, col) in step.iter_mut().zip(jac.as_chunks::<K>().0) {
            *st = col.iter().zip(y.iter()).map(|(a, b)| a * b).sum();
        }
    } else {
        // (JᵀJ + λ²I) Δθ = Jᵀe.
        let rhs = nalgebra::SVector::<f64, K>::from_fn(|c, _| {
            jac[c * m..(c + 1) * m]
                .iter()
                .zip(err)
                .map(|(a, b)| a * b)
                .sum()
        });
        step[..K].copy_from_slice(ch.solve(&rhs).as_slice());
    }
    Some(true)
}

/// Damped least squares step with damping `lambda` into `s.step`.
fn dls_step(s: &mut Scratch, lambda: f64) {
    let (m, n) = (s.rows, s.cols);
    let l2 = lambda * lambda;
    let small = m.min(n);
    let fixed = match small {
        1 => dls_fixed::<1>(s, l2),
        2 => dls_fixed::<2>(s, l2),
        3 => dls_fixed::<3>(s, l2),
        4 => dls_fixed::<4>(s, l2),
        5 => dls_fixed::<5>(s, l2),
        6 => dls_fixed::<6>(s, l2),
        _ => None,
    };
    if let Some(solved) = fixed {
        if !solved {
            s.step.fill(0.0);
        }
        return;
    }
    if s.tmp.len() != small {
        s.tmp = DVector::zeros(small);
    }
    let wide = m <= n;
    gram_into(s.jac.as_slice(), (m, n), wide, &mut s.normal);
    for a in 0..small {
        s.normal[(a, a)] += l2;
    }
    if wide {
        // (J Jᵀ + λ²I) y = e, Δθ = Jᵀ y.
        s.tmp.copy_from(&s.err);
    } else {
        // (JᵀJ + λ²I) Δθ = Jᵀe.
        s.tmp.gemv_tr(1.0, &s.jac, &s.err, 0.0);
    }
    let a = std::mem::replace(&mut s.normal, DMatrix::zeros(0, 0));
    match nalgebra::Cholesky::new(a) {
        Some(ch) => {
            ch.solve_mut(&mut s.tmp);
            s.normal = ch.unpack_dirty();
        }
        None => {
            s.step.fill(0.0);
            return;
        }
    }
    if wide {
        for c in 0..n {
            let mut sum = 0.0;
            for r in 0..m {
                sum += s.jac[(r, c)] * s.tmp[r];
            }
            s.step[c] = sum;
        }
    } else {
        s.step.copy_from(&s.tmp);
    }
}

/// Jacobian transpose step with Buss's optimal length.
fn jt_step(s: &mut Scratch) {
    let (m, n) = (s.rows, s.cols);
    for c in 0..n {
        let mut sum = 0.0;
        for r in 0..m {
            sum += s.jac[(r, c)] * s.err[r];
        }
        s.step[c] = sum;
    }
    // JJᵀe = J · (Jᵀe).
    let mut num = 0.0;
    let mut den = 0.0;
    for r in 0..m {
        let mut jjte = 0.0;
        for c in 0..n {
            jjte += s.jac[(r, c)] * s.step[c];
        }
        num += s.err[r] * jjte;
        den += jjte * jjte;
    }
    let alpha = if den > 1e-300 { num / den } else { 0.0 };
    s.step *= alpha;
}

/// The Gram matrix of the column-major `m × n` Jacobian `jac`, `J Jᵀ` (`wide`, `K = m`)
/// or `Jᵀ J` (`K = n`). Fixed sizes, so the products unroll into registers.
fn gram<const K: usize>(jac: &[f64], m: usize, wide: bool) -> [[f64; K]; K] {
    let mut g = [[0.0; K]; K];
    if wide {
        // Σ over the columns of J of col colᵀ.
        for col in jac.as_chunks::<K>().0 {
            for (row, &x) in g.iter_mut().zip(col) {
                for (e, &y) in row.iter_mut().zip(col) {
                    *e += x * y;
                }
            }
        }
    } else {
        for a in 0..K {
            for b in a..K {
                let (ca, cb) = (&jac[a * m..(a + 1) * m], &jac[b * m..(b + 1) * m]);
                g[a][b] = ca.iter().zip(cb).map(|(x, y)| x * y).sum::<f64>();
                g[b][a] = g[a][b];
            }
        }
    }
    g
}

/// The eigen-decomposition of the `K × K` Gram matrix of the column-major `m × n`
/// Jacobian `jac` (see [`gram`]; nalgebra's `SymmetricEigen` on the stack): its
/// eigenvalues into `values`, its eigenvectors into the columns of `u` (wide) or `v`,
/// and the other side's vectors before scaling, `vᵢ = Jᵀ uᵢ` (wide) or `uᵢ = J vᵢ`, into
/// the columns of the other. In `f32` when `single` (see [`SINGLE_PRECISION_CONDITION`]).
/// False when the decomposition does not converge.
fn gram_eigen<const K: usize>(
    jac: &[f64],
    (m, n): (usize, usize),
    wide: bool,
    values: &mut [f64],
    u: &mut [f64],
    v: &mut [f64],
    single: bool,
) -> bool
where
    Const<K>: DimSub<U1>,
    DefaultAllocator: Allocator<DimDiff<Const<K>, U1>>,
{
    let g = gram::<K>(jac, m, wide);
    let mut vals = [0.0f64; K];
    let mut vecs = [[0.0f64; K]; K];
    // Symmetric, so row- and column-major storage agree.
    if single {
        let g: [[f32; K]; K] = g.map(|row| row.map(|x| x as f32));
        let g = nalgebra::SMatrix::<f32, K, K>::from_array_storage(nalgebra::ArrayStorage(g));
        let Some(e) = g.try_symmetric_eigen(1e-6, 1000) else {
            return false;
        };
        // Column `i` of the (column-major) eigenvectors is `vecs[i]`.
        let columns = e.eigenvectors.as_slice().chunks_exact(K);
        for ((val, vec), (&ev, col)) in vals
            .iter_mut()
            .zip(&mut vecs)
            .zip(e.eigenvalues.iter().zip(columns))
        {
            *val = f64::from(ev);
            for (x, &y) in vec.iter_mut().zip(col) {
                *x = f64::from(y);
            }
        }
    } else {
        let g = nalgebra::SMatrix::<f64, K, K>::from_array_storage(nalgebra::ArrayStorage(g));
        let Some(e) = g.try_symmetric_eigen(EIGEN_TOLERANCE, 1000) else {
            return false;
        };
        vals.copy_from_slice(e.eigenvalues.as_slice());
        for (vec, col) in vecs
            .iter_mut()
            .zip(e.eigenvectors.as_slice().chunks_exact(K))
        {
            vec.copy_from_slice(col);
        }
    }
    values[..K].copy_from_slice(&vals);
    other_side(jac, (m, n), vecs.as_flattened(), u, v);
    true
}

/// [`gram_eigen`] for any `k`, on the heap (more than two 6-D effectors).
fn gram_eigen_dynamic(s: &mut Scratch, wide: bool) -> bool {
    gram_into(s.jac.as_slice(), (s.rows, s.cols), wide, &mut s.normal);
    let Some(e) = nalgebra::SymmetricEigen::try_new(s.normal.clone(), EIGEN_TOLERANCE, 1000) else {
        return false;
    };
    s.sigma.copy_from(&e.eigenvalues);
    other_side(
        s.jac.as_slice(),
        (s.rows, s.cols),
        e.eigenvectors.as_slice(),
        s.u.as_mut_slice(),
        s.v.as_mut_slice(),
    );
    true
}

/// The Gram matrix of the column-major `m × n` Jacobian `jac` into `out` (resized to
/// `k × k`): `J Jᵀ` (`wide`, `k = m`) or `Jᵀ J` (`k = n`). The heap counterpart of
/// [`gram`], for more than six rows and columns.
fn gram_into(jac: &[f64], (m, n): (usize, usize), wide: bool, out: &mut DMatrix<f64>) {
    let k = if wide { m } else { n };
    if out.shape() != (k, k) {
        *out = DMatrix::zeros(k, k);
    }
    let gram = out.as_mut_slice();
    gram.fill(0.0);
    if wide {
        for col in jac.chunks_exact(m) {
            for a in 0..k {
                for b in a..k {
                    gram[b * k + a] += col[a] * col[b];
                }
            }
        }
    } else {
        for a in 0..k {
            for b in a..k {
                let (ca, cb) = (&jac[a * m..(a + 1) * m], &jac[b * m..(b + 1) * m]);
                gram[b * k + a] = ca.iter().zip(cb).map(|(x, y)| x * y).sum::<f64>();
            }
        }
    }
    for a in 0..k {
        for b in a + 1..k {
            gram[a * k + b] = gram[b * k + a];
        }
    }
}

/// The thin SVD's vectors before scaling, from the Gram matrix's eigenvectors `vectors`
/// (`k × k`, column-major, `k = min(m, n)`): for a wide Jacobian they are `u`'s columns and
/// `vᵢ = Jᵀ uᵢ`, else they are `v`'s and `uᵢ = J vᵢ`.
#[inline(always)]
fn other_side(jac: &[f64], (m, n): (usize, usize), vectors: &[f64], u: &mut [f64], v: &mut [f64]) {
    let k = m.min(n);
    if m <= n {
        u[..k * k].copy_from_slice(&vectors[..k * k]);
        for (ui, vi) in vectors.chunks_exact(k).zip(v.chunks_exact_mut(n)) {
            for (o, col) in vi.iter_mut().zip(jac.chunks_exact(m)) {
                *o = col.iter().zip(ui).map(|(x, y)| x * y).sum();
            }
        }
    } else {
        v[..k * k].copy_from_slice(&vectors[..k * k]);
        for (vi, ui) in vectors.chunks_exact(k).zip(u.chunks_exact_mut(m)) {
            ui.fill(0.0);
            for (&c, col) in vi.iter().zip(jac.chunks_exact(m)) {
                for (o, x) in ui.iter_mut().zip(col) {
                    *o += c * x;
                }
            }
        }
    }
}

/// Thin SVD of the Jacobian, `J = Σᵢ σᵢ uᵢ vᵢᵀ` over `k = min(m, n)` terms, into `s.u`
/// (`m × k`), `s.sigma` and `s.v` (`n × k`): the eigen-decomposition of the smaller Gram
/// matrix (`JJᵀ` or `JᵀJ`, `k × k`) gives the singular values as square roots of its
/// eigenvalues and one side's singular vectors; the other side's are `Jᵀuᵢ / σᵢ` (or
/// `J vᵢ / σᵢ`). The Gram matrix squares the condition number, so singular values below
/// `1e-7 σ_max` are returned as 0 (with zero vectors on the derived side); both steps skip
/// those anyway. Returns `σ_max`, or 0 when the decomposition fails.
fn thin_svd(s: &mut Scratch) -> f64 {
    let (m, n) = (s.rows, s.cols);
    let k = m.min(n);
    let wide = m <= n;
    if s.sigma.len() != k {
        s.sigma = DVector::zeros(k);
    }
    if s.u.shape() != (m, k) {
        s.u = DMatrix::zeros(m, k);
    }
    if s.v.shape() != (n, k) {
        s.v = DMatrix::zeros(n, k);
    }
    let shape = (m, n);
    let single = s.well_conditioned;
    let (jac, sigma, u, v) = (
        s.jac.as_slice(),
        s.sigma.as_mut_slice(),
        s.u.as_mut_slice(),
        s.v.as_mut_slice(),
    );
    let converged = match k {
        1 => gram_eigen::<1>(jac, shape, wide, sigma, u, v, single),
        2 => gram_eigen::<2>(jac, shape, wide, sigma, u, v, single),
        3 => gram_eigen::<3>(jac, shape, wide, sigma, u, v, single),
        4 => gram_eigen::<4>(jac, shape, wide, sigma, u, v, single),
        5 => gram_eigen::<5>(jac, shape, wide, sigma, u, v, single),
        6 => gram_eigen::<6>(jac, shape, wide, sigma, u, v, single),
        _ => gram_eigen_dynamic(s, wide),
    };
    if !converged {
        return 0.0;
    }
    let lmax = s.sigma.iter().copied().fold(0.0f64, f64::max);
    if lmax.is_nan() || lmax <= 0.0 {
        return 0.0;
    }
    let derived = if wide { &mut s.v } else { &mut s.u };
    for i in 0..k {
        let lambda = s.sigma[i];
        let sigma = if lambda > 1e-14 * lmax {
            lambda.sqrt()
        } else {
            0.0
        };
        s.sigma[i] = sigma;
        let inv = if sigma > 0.0 { 1.0 / sigma } else { 0.0 };
        derived.column_mut(i).scale_mut(inv);
    }
    let smin = s.sigma.iter().copied().fold(f64::INFINITY, f64::min);
    s.well_conditioned = smin > SINGLE_PRECISION_CONDITION * lmax.sqrt();
    lmax.sqrt()
}

/// The pseudo-inverse step truncated to the singular directions with `σᵢ > floor`,
/// `Δθ = β Σᵢ vᵢ (uᵢ·e) / σᵢ`, from the last [`thin_svd`] into `s.step`, with `β ≤ 1` so
/// that no entry exceeds [`LINE_SEARCH_MAX_STEP`]. False when the step is zero (the error
/// has no component along the kept directions).
fn pinv_step(s: &mut Scratch, floor: f64) -> bool {
    let (m, n) = (s.rows, s.cols);
    s.step.fill(0.0);
    for i in 0..m.min(n) {
        let sigma = s.sigma[i];
        if sigma <= floor || sigma == 0.0 {
            continue;
        }
        let alpha = s.u.column(i).dot(&s.err);
        s.step.axpy(alpha / sigma, &s.v.column(i), 1.0);
    }
    clamp_max_abs(&mut s.step, LINE_SEARCH_MAX_STEP);
    s.step.amax() > 0.0
}

/// A way out of a stationary point at a singular pose (a straight arm whose target lies
/// along it): a deterministic pseudo-random joint direction with the singular directions
/// of `σᵢ > floor` projected out, so that the effector does not move to first order and
/// the second order (the arm bending or unfolding) decides, scaled so that its largest
/// entry is [`LINE_SEARCH_MAX_STEP`], into `s.step`. False when nothing is left after the
/// projection (a Jacobian of full column rank has no such direction).
fn escape_step(s: &mut Scratch, floor: f64, seed: u64) -> bool {
    let (m, n) = (s.rows, s.cols);
    for (c, x) in s.step.iter_mut().enumerate() {
        *x = f64::from(unit_random(
            seed.wrapping_mul(0x9E37).wrapping_add(c as u64),
        ));
    }
    for i in 0..m.min(n) {
        if s.sigma[i] > floor {
            let along = s.v.column(i).dot(&s.step);
            s.step.axpy(-along, &s.v.column(i), 1.0);
        }
    }
    // The random entries are up to 1 in size: a remainder this small is rounding.
    let amax = s.step.amax();
    if amax.is_nan() || amax <= 1e-6 {
        return false;
    }
    s.step *= LINE_SEARCH_MAX_STEP / amax;
    true
}

/// One `pinv` iteration, from `s.jac` and `s.err`; updates `(cost, reached)` and returns
/// false when no step lowers the cost (the group is then back at `s.saved`):
/// [`truncation_ladder`], else the transpose direction halved until it lowers the cost,
/// else [`escape`].
fn pinv_iteration(
    g: &mut Group,
    s: &mut Scratch,
    cutoff: f64,
    (cost, reached): (&mut f32, &mut bool),
) -> bool {
    if s.rows == 0 || s.cols == 0 {
        return false;
    }
    let smax = thin_svd(s);
    let floor = cutoff * smax;
    if smax > 0.0 && truncation_ladder(g, s, floor, (&mut *cost, &mut *reached)) {
        return true;
    }
    jt_step(s);
    clamp_max_abs(&mut s.step, LINE_SEARCH_MAX_STEP);
    if s.step.amax() > 0.0 && line_search(g, s, LINE_SEARCH_TRIES, (&mut *cost, &mut *reached)) {
        return true;
    }
    escape(g, s, (smax > 0.0).then_some(floor), (cost, reached))
}

/// The pseudo-inverse step over the singular values above `floor`, then without the
/// smallest of them, and so on down to `σ_max`'s direction alone, each halved until it
/// lowers the cost (see [`first_lower`]), from the last [`thin_svd`]. It stops at the
/// first rung whose full step lowers the cost and takes the rung of lowest cost so far;
/// false, with the group back at `s.saved`, when none lowers it.
///
/// Far from a singularity that is the first rung at full length, as in a plain line
/// search. Near one the step along the small singular value is huge and aims at a
/// first-order motion the arm cannot make (a stretched arm lengthening): clamping it
/// shrinks the useful directions with it and only a sliver of it lowers the cost, so the
/// rung without it wins.
fn truncation_ladder(
    g: &mut Group,
    s: &mut Scratch,
    mut floor: f64,
    (cost, reached): (&mut f32, &mut bool),
) -> bool {
    // The rung of lowest cost that needed halving: (cost, reached, floor, scale).
    let mut best: Option<(f32, bool, f64, f64)> = None;
    // The smallest kept singular value, dropped by the next rung.
    while let Some(smallest) = s
        .sigma
        .iter()
        .copied()
        .filter(|&x| x > floor)
        .min_by(f64::total_cmp)
    {
        if pinv_step(s, floor)
            && let Some((new, new_reached, scale)) = first_lower(g, s, *cost, LINE_SEARCH_TRIES)
        {
            let better = best.is_none_or(|b| new < b.0);
            if scale == 1.0 && better {
                (*cost, *reached) = (new, new_reached);
                return true;
            }
            restore(g, s);
            if better {
                best = Some((new, new_reached, floor, scale));
            }
            if scale == 1.0 {
                break;
            }
        }
        floor = smallest;
    }
    let Some((new, new_reached, floor, scale)) = best else {
        return false;
    };
    // From the saved pose and FK, so the same pose as evaluated.
    pinv_step(s, floor);
    apply(g, s, scale);
    (*cost, *reached) = (new, new_reached);
    true
}

/// The way out of a stationary point that is not the target, where the first order sees
/// none: [`escape_step`]s that leave the effector still to first order (a straight arm
/// with its target along it bends; `floor` is the thin SVD's cut-off, `None` without
/// one), then turns of the root joint about each of its axes (an arm folded or pointing
/// away from its target), each both ways at [`PINV_ESCAPE_TRIES`] lengths; the
/// curvature decides. False, with the group back at `s.saved`, when none lowers the cost.
fn escape(
    g: &mut Group,
    s: &mut Scratch,
    floor: Option<f64>,
    (cost, reached): (&mut f32, &mut bool),
) -> bool {
    let mut both_ways = |g: &mut Group, s: &mut Scratch| {
        for _ in 0..2 {
            if line_search(g, s, PINV_ESCAPE_TRIES, (&mut *cost, &mut *reached)) {
                return true;
            }
            s.step.neg_mut();
        }
        false
    };
    if let Some(floor) = floor {
        for seed in 0..PINV_ESCAPES {
            if escape_step(s, floor, seed) && both_ways(g, s) {
                return true;
            }
        }
    }
    // The root's columns come first (the joints before it, if any, are fixed).
    let root_columns = (0..g.len()).map(|k| g.dof(k)).find(|&d| d > 0);
    for c in 0..root_columns.unwrap_or(0) {
        s.step.fill(0.0);
        s.step[c] = LINE_SEARCH_MAX_STEP;
        if both_ways(g, s) {
            return true;
        }
    }
    false
}

/// Selectively damped least squares step (Buss & Kim 2005) from a new thin SVD into
/// `s.step`.
fn sdls_step(s: &mut Scratch, gamma_max: f64) {
    let (m, n) = (s.rows, s.cols);
    s.step.fill(0.0);
    if m == 0 || n == 0 {
        return;
    }
    let smax = thin_svd(s);
    if smax <= 0.0 {
        return;
    }
    let k = m.min(n);
    // Buss & Kim: ρ_j = Σ_l ‖J_lj‖ over 3-row blocks. Plain slices (column-major).
    let blocks = m / 3;
    if s.tmp.len() != n {
        s.tmp = DVector::zeros(n);
    }
    let norm3 = |x: &[f64]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let (jac, u, v, err) = (
        s.jac.as_slice(),
        s.u.as_slice(),
        s.v.as_slice(),
        s.err.as_slice(),
    );
    let rho = s.tmp.as_mut_slice();
    for (c, rho) in rho.iter_mut().enumerate() {
        let col = &jac[c * m..(c + 1) * m];
        *rho = (0..blocks).map(|l| norm3(&col[3 * l..3 * l + 3])).sum();
    }
    let step = s.step.as_mut_slice();
    for i in 0..k {
        let sigma = s.sigma[i];
        if sigma <= 1e-7 * smax {
            continue;
        }
        let ui = &u[i * m..(i + 1) * m];
        let vi = &v[i * n..(i + 1) * n];
        let alpha: f64 = ui.iter().zip(err).map(|(a, b)| a * b).sum();
        let big_n: f64 = (0..blocks).map(|l| norm3(&ui[3 * l..3 * l + 3])).sum();
        let big_m = vi
            .iter()
            .zip(rho.iter())
            .map(|(v, r)| v.abs() * r)
            .sum::<f64>()
            / sigma;
        let gamma = if big_m > 0.0 {
            gamma_max * (big_n / big_m).min(1.0)
        } else {
            gamma_max
        };
        // φᵢ = (α / σ) vᵢ, scaled down so that its largest entry is at most γᵢ.
        let scale = alpha / sigma;
        let amax = vi.iter().fold(0.0f64, |a, x| a.max((x * scale).abs()));
        let scale = if amax > gamma && amax > 0.0 {
            scale * (gamma / amax)
        } else {
            scale
        };
        for (st, x) in step.iter_mut().zip(vi) {
            *st += x * scale;
        }
    }
    clamp_max_abs(&mut s.step, gamma_max);
}

/// Tries `s.step` from the pose `s.saved`, halving it until the cost drops below `cost`
/// (`tries` lengths at most). Returns the new cost, whether it is reached and the scale
/// of the step, leaving that pose in the group; `None`, with the group back at `s.saved`,
/// when no length helps.
fn first_lower(g: &mut Group, s: &mut Scratch, cost: f32, tries: u32) -> Option<(f32, bool, f64)> {
    let mut scale = 1.0;
    for _ in 0..tries {
        apply(g, s, scale);
        let (new, new_reached) = g.evaluate();
        if new < cost {
            return Some((new, new_reached, scale));
        }
        restore(g, s);
        scale *= 0.5;
    }
    None
}

/// [`first_lower`], updating `(cost, reached)` to the new pose's; false when nothing helps.
fn line_search(
    g: &mut Group,
    s: &mut Scratch,
    tries: u32,
    (cost, reached): (&mut f32, &mut bool),
) -> bool {
    match first_lower(g, s, *cost, tries) {
        Some((new, new_reached, _)) => {
            (*cost, *reached) = (new, new_reached);
            true
        }
        None => false,
    }
}

/// splitmix64, for deterministic restarts.
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

fn unit_random(seed: u64) -> f32 {
    (mix(seed) >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
}

/// Moves every joint of the group by a deterministic pseudo-random rotation of up to
/// `spread` radians from `start` (clamped).
fn perturb(g: &mut Group, start: &[Transform], attempt: u64, spread: f32) {
    g.local.copy_from_slice(start);
    for k in 0..g.len() {
        let seed = attempt.wrapping_mul(0x1000_0000_01B3) ^ (k as u64).wrapping_mul(0x9E37);
        let r = |i: u64| unit_random(seed.wrapping_add(i)) * spread;
        match g.kinds[k] {
            JointKind::Fixed | JointKind::Prismatic { .. } => {}
            JointKind::Hinge { axis, .. } => {
                let a = axis.normalize_or(Vec3::X);
                g.local[k].rotation *= Quat::from_axis_angle(a, r(0));
            }
            JointKind::Universal { axes, .. } => {
                g.add_universal(k, axes, r(0), r(1));
            }
            JointKind::Free | JointKind::Ball { .. } => {
                g.local[k].rotation *= from_rotation_vector(Vec3::new(r(0), r(1), r(2)));
            }
        }
        g.clamp(k);
    }
    g.fk();
}

/// Runs one of the Jacobian solvers on a group; returns the iterations used.
pub(crate) fn solve(
    g: &mut Group,
    s: &mut Scratch,
    solver: Solver,
    settings: &SolveSettings,
    max_iterations: u32,
) -> u32 {
    if g.all_reached() {
        return 0;
    }
    s.start.clear();
    s.start.extend_from_slice(&g.local);
    s.best.clear();
    s.best.extend_from_slice(&g.local);
    let mut best_cost = g.cost();
    let mut used = 0;
    let mut attempt = 0u64;
    loop {
        let (iters, cost) = run(g, s, solver, settings, max_iterations - used);
        used += iters;
        if cost < best_cost {
            best_cost = cost;
            s.best.copy_from_slice(&g.local);
        }
        if g.all_reached() || attempt >= u64::from(settings.restarts) || used >= max_iterations {
            break;
        }
        attempt += 1;
        let start = std::mem::take(&mut s.start);
        perturb(g, &start, attempt, 1.0);
        s.start = start;
    }
    if g.cost() > best_cost {
        g.local.copy_from_slice(&s.best);
        g.fk();
    }
    used
}

/// One attempt; returns (iterations, final cost). Leaves the best pose of the attempt in
/// the group.
fn run(
    g: &mut Group,
    s: &mut Scratch,
    solver: Solver,
    settings: &SolveSettings,
    budget: u32,
) -> (u32, f32) {
    let dmax = settings.max_error_step.max(1e-3) * g.length;
    let (mut cost, mut reached) = g.evaluate();
    let mut lambda = f64::from(settings.dls_damping.max(1e-6) * g.length);
    let lambda_min = 1e-7 * f64::from(g.length);
    let lambda_max = 1e4 * f64::from(g.length);
    let mut stalled = 0;
    let mut iterations = 0;
    s.angles.clear();
    s.angles.extend((0..g.len()).map(|k| match g.kinds[k] {
        JointKind::Hinge { axis, .. } => constraints::hinge_angle(&g.rest[k], &g.local[k], axis),
        _ => 0.0,
    }));
    s.well_conditioned = false;
    while iterations < budget {
        if reached {
            break;
        }
        iterations += 1;
        build(g, s, dmax);
        save(g, s);
        let before = cost;
        match solver {
            Solver::TwoBone | Solver::Ccd | Solver::Fabrik | Solver::DampedLeastSquares => {
                dls_step(s, lambda);
                apply(g, s, 1.0);
                let (new, new_reached) = g.evaluate();
                if new < cost {
                    cost = new;
                    reached = new_reached;
                    lambda = (lambda * 0.5).max(lambda_min);
                } else {
                    restore(g, s);
                    lambda *= 4.0;
                    if lambda > lambda_max {
                        break;
                    }
                    continue;
                }
            }
            Solver::SelectivelyDamped => {
                sdls_step(s, f64::from(settings.sdls_gamma_max));
                // Buss and Kim take every SDLS step; a step that does not lower the cost
                // is halved here instead (at most 10 times), and none helping ends the
                // solve: on a reachable target the full step nearly always helps, and an
                // unreachable one no longer makes the stretched chain oscillate.
                if !line_search(g, s, LINE_SEARCH_TRIES, (&mut cost, &mut reached)) {
                    break;
                }
            }
            Solver::PseudoInverse => {
                let cutoff = f64::from(settings.pinv_cutoff);
                if !pinv_iteration(g, s, cutoff, (&mut cost, &mut reached)) {
                    break;
                }
            }
            Solver::JacobianTranspose => {
                jt_step(s);
                clamp_max_abs(&mut s.step, LINE_SEARCH_MAX_STEP);
                if !line_search(g, s, LINE_SEARCH_TRIES, (&mut cost, &mut reached)) {
                    break;
                }
            }
        }
        if before - cost <= 1e-7 * before {
            stalled += 1;
            if stalled >= 4 {
                break;
            }
        } else {
            stalled = 0;
        }
    }
    (iterations, cost)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded 6 × 7 Jacobian scaled so that its condition number is about `spread`,
    /// and an error vector.
    fn scratch(seed: u64, spread: f64) -> Scratch {
        let mut s = Scratch::default();
        let (m, n) = (6, 7);
        let r = |i: u64| f64::from(unit_random(seed.wrapping_mul(1000).wrapping_add(i)));
        // Row scales from 1 down to 1/spread make the singular values spread out.
        s.jac = DMatrix::from_fn(m, n, |i, j| {
            r((i * n + j) as u64) * spread.powf(-(i as f64) / (m - 1) as f64)
        });
        s.err = DVector::from_fn(m, |i, _| r(100 + i as u64));
        s.step = DVector::zeros(n);
        s.rows = m;
        s.cols = n;
        s
    }

    #[test]
    fn thin_svd_matches_nalgebras_svd_in_both_precisions() {
        for seed in 0..20 {
            for single in [false, true] {
                let mut s = scratch(seed, 20.0);
                let svd = s.jac.clone().svd(false, false);
                s.well_conditioned = single;
                let smax = thin_svd(&mut s);
                let mut ours: Vec<f64> = s.sigma.iter().copied().collect();
                ours.sort_by(|a, b| b.total_cmp(a));
                let tolerance = if single { 1e-5 } else { 1e-12 };
                assert!((smax - svd.singular_values[0]).abs() <= tolerance * smax);
                for (a, b) in ours.iter().zip(svd.singular_values.iter()) {
                    assert!(
                        (a - b).abs() <= tolerance * smax,
                        "seed {seed}, single {single}: {ours:?} vs {}",
                        svd.singular_values
                    );
                }
                // J = Σ σᵢ uᵢ vᵢᵀ.
                let k = 6;
                let mut rebuilt = DMatrix::<f64>::zeros(6, 7);
                for i in 0..k {
                    rebuilt += s.u.column(i) * s.v.column(i).transpose() * s.sigma[i];
                }
                assert!((rebuilt - &s.jac).amax() <= 10.0 * tolerance * smax);
            }
        }
    }

    #[test]
    fn single_precision_sdls_step_agrees_with_double() {
        for seed in 0..20 {
            let mut a = scratch(seed, 100.0);
            let mut b = scratch(seed, 100.0);
            b.well_conditioned = true;
            sdls_step(&mut a, 5.0 * std::f64::consts::PI);
            sdls_step(&mut b, 5.0 * std::f64::consts::PI);
            let scale = a.step.amax();
            assert!(scale > 0.0);
            assert!(
                (&a.step - &b.step).amax() <= 1e-3 * scale,
                "seed {seed}: {} vs {}",
                a.step,
                b.step
            );
        }
    }
}
