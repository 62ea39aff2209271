//! The skin views' per-vertex data (`ShadingView::{Weights, Influences, WeightErrors}`):
//! from the very influences the skinning pass reads (each primitive keeps a CPU copy of
//! its `Influence` array), one `vec4` per vertex in a vertex buffer of the PBR pass
//! (slot 2, `@location(6)`), interpolated across faces by the rasteriser.
//!
//! ```text
//!  influences (skin-joint, weight) × k per vertex ─▶ vertex_diagnostics ─▶ [weight of the
//!     shown joint, non-zero count, 1 if bad else 0, 0] ─▶ diagnostic buffer (rewritten only
//!     when the shown joint changes)
//! ```

use super::GpuModel;
use crate::gpu_types::GpuInfluence;
use crate::shading::WEIGHT_SUM_TOLERANCE;
use puppetry_rig::JointIndex;

/// One vertex's skin view data, as the PBR pass reads it.
pub(crate) type VertexDiagnostic = [f32; 4];

/// Per vertex of one primitive (`influences` has `k` slots per vertex, skin-joint indices
/// below `joint_count` are in the skin): the weight of the skin joints in `shown` (summed,
/// clipped to 0..=1), the count of non-zero weights, and 1.0 where the weights are bad
/// (sum off 1 by more than [`WEIGHT_SUM_TOLERANCE`], a negative or non-finite weight, a
/// non-zero weight on a joint past the skin) else 0.0. A primitive without influences
/// (`k == 0`) gets nothing here: [`GpuModel::write_diagnostics`] gives a rigid mesh weight 1
/// on its own node, one influence.
pub(crate) fn vertex_diagnostics(
    influences: &[GpuInfluence],
    k: usize,
    joint_count: usize,
    shown: &[u32],
    out: &mut Vec<VertexDiagnostic>,
) {
    out.clear();
    if k == 0 {
        return;
    }
    for slots in influences.chunks_exact(k) {
        let (mut weight, mut count, mut sum, mut bad) = (0.0f32, 0u32, 0.0f32, false);
        for s in slots {
            if !s.weight.is_finite() || s.weight < 0.0 {
                bad = true;
            }
            if s.weight != 0.0 {
                count += 1;
                if s.joint as usize >= joint_count {
                    bad = true;
                }
            }
            if shown.contains(&s.joint) {
                weight += s.weight;
            }
            sum += s.weight;
        }
        // Written so that a NaN sum is not "within" and counts as bad.
        let sum_within = (sum - 1.0).abs() <= WEIGHT_SUM_TOLERANCE;
        if !sum_within {
            bad = true;
        }
        let weight = if weight.is_finite() {
            weight.clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push([weight, count as f32, f32::from(u8::from(bad)), 0.0]);
    }
}

impl GpuModel {
    /// Rewrites every primitive's diagnostic buffer for `joint` (skeleton index; `None`:
    /// weight 0 everywhere), unless it already holds that joint's data.
    pub(crate) fn write_diagnostics(&mut self, queue: &wgpu::Queue, joint: Option<JointIndex>) {
        if self.diagnostic_joint == Some(joint) {
            return;
        }
        let mut shown: Vec<u32> = Vec::new();
        let mut data: Vec<VertexDiagnostic> = Vec::new();
        for p in &self.primitives {
            let skin = self.instances[p.instance]
                .skin
                .and_then(|s| self.skins.get(s));
            shown.clear();
            let joint_count = skin.map_or(0, |s| s.joints.len());
            if let (Some(skin), Some(j)) = (skin, joint) {
                shown.extend(
                    (0u32..)
                        .zip(&skin.joints)
                        .filter(|(_, sj)| **sj == j)
                        .map(|(slot, _)| slot),
                );
            }
            if p.influences_per_vertex == 0 {
                // A rigid mesh moves with its node alone: weight 1 where that node is the
                // one shown, one influence, never bad.
                let node = self.instances[p.instance].joint;
                let w = f32::from(u8::from(joint.is_some_and(|j| j.get() == node)));
                data.clear();
                data.resize(p.vertex_count as usize, [w, 1.0, 0.0, 0.0]);
            } else {
                vertex_diagnostics(
                    &p.influences,
                    p.influences_per_vertex as usize,
                    joint_count,
                    &shown,
                    &mut data,
                );
            }
            if !data.is_empty() {
                queue.write_buffer(&p.diagnostic, 0, bytemuck::cast_slice(&data));
            }
        }
        self.diagnostic_joint = Some(joint);
    }

    /// The most non-zero weights any vertex of the model has (0 without skinned meshes):
    /// the top of the influences view's legend.
    #[must_use]
    pub fn max_influences(&self) -> u32 {
        self.max_influences
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inf(slots: &[(u32, f32)]) -> Vec<GpuInfluence> {
        slots
            .iter()
            .map(|&(joint, weight)| GpuInfluence { joint, weight })
            .collect()
    }

    #[test]
    fn weight_count_and_errors_per_vertex() {
        // Two slots per vertex, a skin of 3 joints, showing skin joint 1.
        let influences = inf(&[
            (1, 1.0),
            (0, 0.0), // all on the shown joint
            (0, 0.75),
            (1, 0.25), // shared
            (0, 0.5),
            (2, 0.4), // sums to 0.9
            (0, 1.2),
            (1, -0.2), // negative
            (0, 0.5),
            (7, 0.5), // joint past the skin
            (0, 0.0),
            (1, 0.0), // no influence: sums to 0
            (0, 0.9995),
            (2, 0.0), // within the tolerance
            (0, f32::NAN),
            (1, 1.0), // not finite
        ]);
        let mut out = Vec::new();
        vertex_diagnostics(&influences, 2, 3, &[1], &mut out);
        let weights: Vec<f32> = out.iter().map(|d| d[0]).collect();
        let counts: Vec<f32> = out.iter().map(|d| d[1]).collect();
        let bad: Vec<f32> = out.iter().map(|d| d[2]).collect();
        assert_eq!(weights, [1.0, 0.25, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(counts, [1.0, 2.0, 2.0, 2.0, 2.0, 0.0, 1.0, 2.0]);
        assert_eq!(bad, [0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 1.0]);
    }

    #[test]
    fn a_joint_listed_twice_in_the_skin_sums_and_rigid_primitives_are_empty() {
        let influences = inf(&[(0, 0.5), (3, 0.5)]);
        let mut out = Vec::new();
        vertex_diagnostics(&influences, 2, 4, &[0, 3], &mut out);
        assert_eq!(out, [[1.0, 2.0, 0.0, 0.0]]);
        vertex_diagnostics(&[], 0, 0, &[], &mut out);
        assert!(out.is_empty());
    }
}
