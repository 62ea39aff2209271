//! A robot arm from a Denavit–Hartenberg chain: the chain's skeleton (`base`, one joint per
//! row, `effector`; see [`puppetry_rig::dh`]) with a box per link, rigidly skinned.
//!
//! ```text
//!  row i (joint i, at frame i-1, axis = local z)
//!     ├─ a box along local z from the joint to d_i   (revolute rows)
//!     ├─ a box along local x from there to a_i        (the link length)
//!     └─ a joint block around the axis: a short box along z
//!  base: a pedestal below frame 0; effector: a small cube at frame n
//! ```
//!
//! Box thickness is 4 % of the chain's reach (`Σ |a_i| + |d_i|`), at least 5 mm. The base
//! frame is stood up in glTF's frame (DH `z` → +Y) on the floor, see [`dh_base_transform`].
//!
//! Size: the chain may have at most [`MAX_DH_ROWS`] rows with `|a|`, `|d|` and prismatic
//! limits within [`MAX_DH_LENGTH`] (the rig file's limits, checked again here for chains
//! built in code), and each box has at most 40 rings of vertices however long it is, so
//! the largest model has under 300,000 vertices (about 20 MB), whatever the numbers.

use crate::mesh::{MeshBuilder, Segment};
use crate::skinned_asset;
use glam::{Mat4, Vec2, Vec3};
use puppetry_anim::{Clip, Interpolation, Track};
use puppetry_gltf::{Asset, Material};
use puppetry_rig::dh::{MAX_DH_LENGTH, MAX_DH_ROWS};
use puppetry_rig::{DhChain, DhJoint, JointIndex, Skeleton, Transform, local_to_model};
use std::f32::consts::FRAC_PI_4;
use thiserror::Error;

/// Why a DH chain cannot become a model.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum DhModelError {
    /// The chain has no rows: give the rig file `[[dh]]` tables.
    #[error("the DH chain has no rows; add [[dh]] tables to the rig file")]
    Empty,
    /// A row holds NaN or an infinity.
    #[error("DH row {} has a non-finite `{field}`", row + 1)]
    NotFinite {
        /// Row index, from 0.
        row: usize,
        /// `theta`, `d`, `a`, `alpha` or `limits`.
        field: &'static str,
    },
    /// More rows than [`MAX_DH_ROWS`] (or than a skeleton can index): model the arm in
    /// fewer links.
    #[error("{rows} DH rows are more than the {max} a model may have")]
    TooManyRows {
        /// Number of rows.
        rows: usize,
        /// [`MAX_DH_ROWS`].
        max: usize,
    },
    /// A length (`a`, `d`) or a prismatic limit longer than [`MAX_DH_LENGTH`].
    #[error("DH row {} has `{field}` = {value} m, beyond ±{max} m", row + 1)]
    TooLong {
        /// Row index, from 0.
        row: usize,
        /// `d`, `a` or `limits`.
        field: &'static str,
        /// The value.
        value: f32,
        /// [`MAX_DH_LENGTH`].
        max: f32,
    },
}

/// Most rings of vertices one box of the model has (8 vertices each, plus two caps):
/// boxes are rigid, so rings along them only follow the mesh builder's spacing (about
/// 5 cm) up to this many, and a longer box gets them further apart.
const MAX_BOX_RINGS: usize = 40;

/// The spacing of rings of [`MeshBuilder::add`] between blend zones (metres); the test
/// `the_largest_allowed_chain_builds_a_small_model` fails if it changes unseen.
const RING_SPACING: f32 = 0.05;

fn check(chain: &DhChain) -> Result<(), DhModelError> {
    if chain.is_empty() {
        return Err(DhModelError::Empty);
    }
    let rows = chain.len();
    if rows > MAX_DH_ROWS {
        return Err(DhModelError::TooManyRows {
            rows,
            max: MAX_DH_ROWS,
        });
    }
    for (row, r) in chain.rows.iter().enumerate() {
        let fields = [
            ("theta", r.theta),
            ("d", r.d),
            ("a", r.a),
            ("alpha", r.alpha),
        ];
        if let Some((field, _)) = fields.iter().find(|(_, v)| !v.is_finite()) {
            return Err(DhModelError::NotFinite { row, field });
        }
        if r.limits
            .is_some_and(|l| !l[0].is_finite() || !l[1].is_finite())
        {
            return Err(DhModelError::NotFinite {
                row,
                field: "limits",
            });
        }
        let too_long = |field, value: f32| {
            (value.abs() > MAX_DH_LENGTH).then_some(DhModelError::TooLong {
                row,
                field,
                value,
                max: MAX_DH_LENGTH,
            })
        };
        let prismatic_limits = match (r.joint, r.limits) {
            (DhJoint::Prismatic, Some([lo, hi])) => lo.abs().max(hi.abs()),
            _ => 0.0,
        };
        if let Some(e) = too_long("d", r.d)
            .or_else(|| too_long("a", r.a))
            .or_else(|| too_long("limits", prismatic_limits))
        {
            return Err(e);
        }
    }
    Ok(())
}

/// Adds a rigid box with at most `MAX_BOX_RINGS` rings: a long box is built shorter by
/// a uniform scale that `to_model` undoes, so the builder spaces its rings further apart.
fn add_box(mesh: &mut MeshBuilder, seg: &Segment, to_model: Mat4) {
    let length = (seg.end - seg.start).length();
    let longest = MAX_BOX_RINGS as f32 * RING_SPACING;
    if length <= longest {
        mesh.add(seg, to_model);
        return;
    }
    // Half a ring short of the limit, so rounding in the builder cannot add one.
    let k = length / ((MAX_BOX_RINGS as f32 - 0.5) * RING_SPACING);
    let scaled = Segment {
        start: seg.start / k,
        end: seg.end / k,
        half: seg.half / k,
        blend: seg.blend / k,
        ..*seg
    };
    mesh.add(&scaled, to_model * Mat4::from_scale(Vec3::splat(k)));
}

/// Half the thickness of the link boxes: 4 % of the chain's reach, at least 5 mm.
fn link_thickness(chain: &DhChain) -> f32 {
    let reach: f32 = chain.rows.iter().map(|r| r.a.abs() + r.d.abs()).sum();
    (0.04 * reach).max(0.005)
}

/// Where [`dh_model`] puts the chain's base frame (frame 0) in the model: turned so the
/// DH `z` axis (the usual "up" of a robot's base) is glTF's +Y (DH `x` → +X, `y` → −Z),
/// and lifted so the pedestal under it stands on y = 0. Model-space frame `i` of the
/// model is `dh_base_transform(chain) · chain.forward(q)[i]`.
#[must_use]
pub fn dh_base_transform(chain: &DhChain) -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, 3.0 * link_thickness(chain), 0.0))
        * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2)
}

/// The chain as a glTF-ready model: skeleton `base` (at [`dh_base_transform`]), the
/// rows' joints, `effector` (rest pose at `q = 0`), a mesh node `links` drawing one grey box per link (POSITION,
/// NORMAL, JOINTS_0/WEIGHTS_0 rigidly on the link's joint, indices, one material), a skin
/// over the armature with inverse bind matrices, and the clip [`dh_sweep_clip`] in
/// `clips`. Write it with `export_glb(&asset, &asset.clips)`.
///
/// # Errors
/// An empty chain, a non-finite number, more than [`MAX_DH_ROWS`] rows or a length
/// beyond [`MAX_DH_LENGTH`].
pub fn dh_model(chain: &DhChain) -> Result<Asset, DhModelError> {
    check(chain)?;
    let (mut raw, _) = chain.to_raw_skeleton();
    raw.joints[0].rest = Transform::from_mat4(dh_base_transform(chain));
    let rows = chain.rows.len();
    let too_many = |_| DhModelError::TooManyRows {
        rows,
        max: MAX_DH_ROWS,
    };
    let (skeleton, _) = Skeleton::build(&raw).map_err(too_many)?;
    let mut model = vec![Mat4::IDENTITY; skeleton.len()];
    local_to_model(&skeleton, skeleton.rest_pose(), &mut model);

    let w = link_thickness(chain);
    let half = Vec2::splat(w);
    let mut mesh = MeshBuilder::new();

    // Pedestal under the base frame.
    add_box(
        &mut mesh,
        &Segment::rigid(
            0,
            Vec3::new(0.0, 0.0, -3.0 * w),
            Vec3::ZERO,
            half * 2.5,
            Vec3::X,
        ),
        model[0],
    );
    for (i, row) in chain.rows.iter().enumerate() {
        let joint = i + 1;
        let bone = joint as u16;
        let to_model = model[joint];
        // Joint block around the motion axis.
        add_box(
            &mut mesh,
            &Segment::rigid(
                bone,
                Vec3::new(0.0, 0.0, -1.5 * w),
                Vec3::new(0.0, 0.0, 1.5 * w),
                half * 1.6,
                Vec3::X,
            ),
            to_model,
        );
        let (z_from, z_to) = match row.joint {
            DhJoint::Revolute => (0.0, row.d),
            // A piston rod reaching back into the parent, as long as the rest offset.
            DhJoint::Prismatic => (-row.d.abs().max(3.0 * w), 0.0),
        };
        add_box(
            &mut mesh,
            &Segment::rigid(
                bone,
                Vec3::new(0.0, 0.0, z_from),
                Vec3::new(0.0, 0.0, z_to),
                half,
                Vec3::X,
            ),
            to_model,
        );
        let elbow = Vec3::new(0.0, 0.0, z_to);
        add_box(
            &mut mesh,
            &Segment::rigid(
                bone,
                elbow,
                elbow + Vec3::new(row.a, 0.0, 0.0),
                half,
                Vec3::Z,
            ),
            to_model,
        );
    }
    let effector = rows + 1;
    add_box(
        &mut mesh,
        &Segment::rigid(
            effector as u16,
            Vec3::new(0.0, 0.0, -w),
            Vec3::new(0.0, 0.0, w),
            half * 1.2,
            Vec3::X,
        ),
        model[effector],
    );

    let material = Material {
        name: "Link".to_owned(),
        base_color: glam::Vec4::new(0.55, 0.58, 0.62, 1.0),
        metallic: 0.3,
        roughness: 0.5,
        ..Material::default()
    };
    let clip = dh_sweep_clip(chain);
    skinned_asset(
        "dh-chain",
        &raw,
        "links",
        vec![mesh.build(0)],
        vec![material],
        vec![clip],
    )
    .map_err(too_many)
}

/// A 4-second looping clip "Sweep" that moves every joint of the chain's skeleton
/// through its range: `q(t) = mid + half · sin(2π t / 4 + phase_i)` over the row's limits
/// (±45° for unlimited revolute rows, ±10 % of the reach for unlimited prismatic ones),
/// sampled every 0.1 s with LINEAR keys. Revolute rows animate rotation, prismatic rows
/// translation, as joint-local values of the skeleton from
/// [`DhChain::to_raw_skeleton`].
#[must_use]
pub fn dh_sweep_clip(chain: &DhChain) -> Clip {
    const KEYS: usize = 41;
    const DURATION: f32 = 4.0;
    let reach: f32 = chain.rows.iter().map(|r| r.a.abs() + r.d.abs()).sum();
    let times: Vec<f32> = (0..KEYS)
        .map(|k| DURATION * k as f32 / (KEYS - 1) as f32)
        .collect();
    let q_at = |i: usize, t: f32| -> f32 {
        let row = &chain.rows[i];
        let [lo, hi] = row.limits.unwrap_or(match row.joint {
            DhJoint::Revolute => [-FRAC_PI_4, FRAC_PI_4],
            DhJoint::Prismatic => [0.0, 0.1 * reach],
        });
        let phase = i as f32 * 0.9;
        let s = (std::f32::consts::TAU * t / DURATION + phase).sin();
        0.5 * (lo + hi) + 0.5 * (hi - lo) * s
    };
    let mut clip = Clip {
        name: "Sweep".to_owned(),
        duration: DURATION,
        ..Clip::default()
    };
    let poses: Vec<Vec<puppetry_rig::Transform>> = times
        .iter()
        .map(|&t| {
            let q: Vec<f32> = (0..chain.rows.len()).map(|i| q_at(i, t)).collect();
            chain.pose(&q)
        })
        .collect();
    for (i, row) in chain.rows.iter().enumerate() {
        let joint = JointIndex((i + 1) as u32);
        match row.joint {
            DhJoint::Revolute => clip.rotations.push(Track {
                joint,
                interpolation: Interpolation::Linear,
                times: times.clone(),
                values: poses.iter().map(|p| p[i + 1].rotation).collect(),
            }),
            DhJoint::Prismatic => clip.translations.push(Track {
                joint,
                interpolation: Interpolation::Linear,
                times: times.clone(),
                values: poses.iter().map(|p| p[i + 1].translation).collect(),
            }),
        }
    }
    clip
}
