//! The scalar family of the fixed-width kernels: plain Rust, one vertex at a time, for any
//! CPU (and the reference the vector families are tested against, through [`super::skin`]).

use super::Skin;
use glam::{Mat3, Mat4, Vec3, Vec4};

/// [`super::skin_positions_fixed`]; every slice holds exactly the `positions.len()`
/// vertices.
pub(super) fn positions<const K: usize>(
    matrices: &[Mat4],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    out: &mut [Vec3],
) {
    for (((o, p), j), w) in out.iter_mut().zip(positions).zip(joints).zip(weights) {
        let p = p.extend(1.0);
        let mut acc = Vec4::ZERO;
        for k in 0..K {
            acc += (matrices[usize::from(j[k])] * p) * w[k];
        }
        *o = acc.truncate();
    }
}

/// [`super::skin_fixed`]; every slice holds exactly the job's vertices.
pub(super) fn frames<const K: usize>(job: &mut Skin<'_, K>) {
    let (matrices, joints, weights) = (job.matrices, job.joints, job.weights);
    let (normals, tangents) = (job.normals, job.tangents);
    let (mut out_normals, mut out_tangents) = (
        job.out_normals.as_deref_mut(),
        job.out_tangents.as_deref_mut(),
    );
    for (v, p) in job.positions.iter().enumerate() {
        let mut m = Mat4::ZERO;
        for k in 0..K {
            m += matrices[usize::from(joints[v][k])] * weights[v][k];
        }
        job.out_positions[v] = m.transform_point3(*p);
        let (c0, c1, c2) = (
            m.x_axis.truncate(),
            m.y_axis.truncate(),
            m.z_axis.truncate(),
        );
        if let (Some(i), Some(o)) = (normals, out_normals.as_deref_mut()) {
            let cof = Mat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1));
            let sign = if c0.dot(c1.cross(c2)) < 0.0 {
                -1.0
            } else {
                1.0
            };
            o[v] = (cof * i[v] * sign).normalize_or_zero();
        }
        if let (Some(i), Some(o)) = (tangents, out_tangents.as_deref_mut()) {
            let t = Mat3::from_cols(c0, c1, c2) * i[v].truncate();
            o[v] = t.normalize_or_zero().extend(i[v].w);
        }
    }
}
