//! The joint hierarchy: raw, editable joints built once into an immutable [`Skeleton`]
//! stored as arrays, parents before children, in depth-first order.
//!
//! ```text
//!  raw joints (any order) ──Skeleton::build──▶ names[], parents[], rest[], subtree_end[]
//!                                              (depth-first: a sub-tree is a contiguous range)
//! ```

use crate::Transform;
use glam::Mat4;
use thiserror::Error;

/// Index of a joint in a [`Skeleton`] (its depth-first position). Not a glTF node index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct JointIndex(pub u32);

impl JointIndex {
    /// The index as a `usize`, for slicing.
    #[inline]
    #[must_use]
    pub const fn get(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for JointIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "joint {}", self.0)
    }
}

/// One joint of a [`RawSkeleton`], before ordering.
#[derive(Clone, Debug, PartialEq)]
pub struct RawJoint {
    /// Display name (may be empty; names need not be unique).
    pub name: String,
    /// Index of the parent in the raw list, `None` for a root.
    pub parent: Option<usize>,
    /// Rest (bind-time) local transform, parent space.
    pub rest: Transform,
}

/// Editable joint list in any order, as an importer produces it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawSkeleton {
    /// The joints; parents may come after their children.
    pub joints: Vec<RawJoint>,
}

/// Why a [`RawSkeleton`] cannot become a [`Skeleton`].
#[derive(Debug, Error, PartialEq, Eq)]
pub enum SkeletonError {
    /// A parent index points outside the joint list.
    #[error("joint {joint} has parent {parent}, but there are only {count} joints")]
    ParentOutOfRange {
        /// Raw index of the joint.
        joint: usize,
        /// The bad parent index.
        parent: usize,
        /// Number of raw joints.
        count: usize,
    },
    /// The parent links contain a cycle.
    #[error("the hierarchy has a cycle through joint {joint}")]
    Cycle {
        /// Raw index of a joint on the cycle.
        joint: usize,
    },
    /// Too many joints for a 32-bit index.
    #[error("{count} joints is more than a skeleton can hold")]
    TooManyJoints {
        /// Number of raw joints.
        count: usize,
    },
}

/// Immutable runtime skeleton: parents before children, depth-first, so each joint's
/// sub-tree is the contiguous range `j .. subtree_end[j]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skeleton {
    names: Vec<String>,
    parents: Vec<Option<JointIndex>>,
    rest: Vec<Transform>,
    subtree_end: Vec<u32>,
}

impl Skeleton {
    /// Orders the raw joints depth-first (roots in raw order, children in raw order) and
    /// returns the skeleton with `raw_to_joint[i]`, the joint index of raw joint `i`.
    ///
    /// # Errors
    /// A parent out of range or a cycle.
    pub fn build(raw: &RawSkeleton) -> Result<(Self, Vec<JointIndex>), SkeletonError> {
        let count = raw.joints.len();
        if count >= u32::MAX as usize {
            return Err(SkeletonError::TooManyJoints { count });
        }
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); count];
        let mut roots = Vec::new();
        for (i, joint) in raw.joints.iter().enumerate() {
            match joint.parent {
                Some(p) if p >= count => {
                    return Err(SkeletonError::ParentOutOfRange {
                        joint: i,
                        parent: p,
                        count,
                    });
                }
                Some(p) => children[p].push(i),
                None => roots.push(i),
            }
        }
        let mut order = Vec::with_capacity(count);
        let mut stack: Vec<usize> = roots.iter().rev().copied().collect();
        while let Some(i) = stack.pop() {
            order.push(i);
            stack.extend(children[i].iter().rev());
        }
        if order.len() != count {
            // Joints never reached from a root sit on a cycle (or hang below one).
            let mut seen = vec![false; count];
            for &i in &order {
                seen[i] = true;
            }
            let joint = (0..count).find(|&i| !seen[i]).unwrap_or(0);
            return Err(SkeletonError::Cycle { joint });
        }
        let mut raw_to_joint = vec![JointIndex(0); count];
        for (j, &i) in order.iter().enumerate() {
            raw_to_joint[i] = JointIndex(j as u32);
        }
        let names = order.iter().map(|&i| raw.joints[i].name.clone()).collect();
        let rest = order.iter().map(|&i| raw.joints[i].rest).collect();
        let parents: Vec<Option<JointIndex>> = order
            .iter()
            .map(|&i| raw.joints[i].parent.map(|p| raw_to_joint[p]))
            .collect();
        let mut subtree_end: Vec<u32> = (1..=count as u32).collect();
        for j in (0..count).rev() {
            if let Some(p) = parents[j] {
                let end = subtree_end[j];
                if end > subtree_end[p.get()] {
                    subtree_end[p.get()] = end;
                }
            }
        }
        Ok((
            Self {
                names,
                parents,
                rest,
                subtree_end,
            },
            raw_to_joint,
        ))
    }

    /// Number of joints.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// True for a skeleton with no joints.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// Joint names, by joint index.
    #[must_use]
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Name of one joint.
    #[must_use]
    pub fn name(&self, joint: JointIndex) -> &str {
        &self.names[joint.get()]
    }

    /// Parent of every joint (`None` for roots); always a smaller index.
    #[must_use]
    pub fn parents(&self) -> &[Option<JointIndex>] {
        &self.parents
    }

    /// Parent of one joint.
    #[must_use]
    pub fn parent(&self, joint: JointIndex) -> Option<JointIndex> {
        self.parents[joint.get()]
    }

    /// Rest pose, joint-local transforms by joint index.
    #[must_use]
    pub fn rest_pose(&self) -> &[Transform] {
        &self.rest
    }

    /// The joints of `joint`'s sub-tree (itself included), a contiguous range.
    #[must_use]
    pub fn subtree(&self, joint: JointIndex) -> std::ops::Range<usize> {
        joint.get()..self.subtree_end[joint.get()] as usize
    }

    /// Children of a joint, in order.
    pub fn children(&self, joint: JointIndex) -> impl Iterator<Item = JointIndex> + '_ {
        self.subtree(joint)
            .skip(1)
            .filter(move |&c| self.parents[c] == Some(joint))
            .map(|c| JointIndex(c as u32))
    }

    /// First joint with this exact name.
    #[must_use]
    pub fn find(&self, name: &str) -> Option<JointIndex> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| JointIndex(i as u32))
    }

    /// True when `ancestor` is `joint` or one of its ancestors.
    #[must_use]
    pub fn is_ancestor_or_self(&self, ancestor: JointIndex, joint: JointIndex) -> bool {
        self.subtree(ancestor).contains(&joint.get())
    }

    /// The path from `root` down to `tip`, both included, or `None` when `root` is not an
    /// ancestor of `tip`.
    #[must_use]
    pub fn path(&self, root: JointIndex, tip: JointIndex) -> Option<Vec<JointIndex>> {
        if !self.is_ancestor_or_self(root, tip) {
            return None;
        }
        let mut path = vec![tip];
        let mut j = tip;
        while j != root {
            j = self.parents[j.get()]?;
            path.push(j);
        }
        path.reverse();
        Some(path)
    }

    /// Depth of a joint (roots have depth 0).
    #[must_use]
    pub fn depth(&self, joint: JointIndex) -> usize {
        let mut d = 0;
        let mut j = joint;
        while let Some(p) = self.parents[j.get()] {
            d += 1;
            j = p;
        }
        d
    }
}

/// Local→model for every joint: `model[j] = model[parent(j)] · local[j]`, roots relative
/// to model space. One forward pass, no allocation. Uses an AVX2 + FMA kernel when the
/// CPU has one (same products, fused: results agree to f32 rounding).
///
/// # Panics
/// When `local` or `model` is shorter than the skeleton.
pub fn local_to_model(skeleton: &Skeleton, local: &[Transform], model: &mut [Mat4]) {
    let n = skeleton.len();
    assert!(
        local.len() >= n && model.len() >= n,
        "pose buffers too short"
    );
    forward_pass(&skeleton.parents, 0..n, local, model);
}

/// Local→model for `root`'s sub-tree only; the rest of `model` is left as it was (and
/// `root`'s parent must already be up to date).
///
/// # Panics
/// When `local` or `model` is shorter than the skeleton.
pub fn local_to_model_subtree(
    skeleton: &Skeleton,
    root: JointIndex,
    local: &[Transform],
    model: &mut [Mat4],
) {
    let n = skeleton.len();
    assert!(
        local.len() >= n && model.len() >= n,
        "pose buffers too short"
    );
    forward_pass(&skeleton.parents, skeleton.subtree(root), local, model);
}

/// `model[j] = model[parent(j)] · local[j]` for `j` in `range`, in order.
fn forward_pass(
    parents: &[Option<JointIndex>],
    range: std::ops::Range<usize>,
    local: &[Transform],
    model: &mut [Mat4],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { fast::forward_pass_avx2(parents, range, local, model) };
            return;
        }
    }
    for j in range {
        let m = local[j].to_mat4();
        model[j] = match parents[j] {
            Some(p) => model[p.get()] * m,
            None => m,
        };
    }
}

#[cfg(target_arch = "x86_64")]
mod fast {
    //! `parent · T · R · S` with FMA, 8 joints at a time. The rotation matrices of a
    //! chunk come from its quaternions in 256-bit lanes, one joint per lane:
    //!
    //! ```text
    //! R = | 1 − 2yy − 2zz   2xy − 2wz       2xz + 2wy     |
    //!     | 2xy + 2wz       1 − 2xx − 2zz   2yz − 2wx     |
    //!     | 2xz − 2wy       2yz + 2wx       1 − 2xx − 2yy |
    //! ```
    //!
    //! They go to a small aligned buffer and are read back per joint as broadcasts (load
    //! ports, not shuffles); each model column is then three FMAs on the parent's
    //! columns and one multiply by the scale.
    use super::JointIndex;
    use crate::Transform;
    use glam::Mat4;
    use std::arch::x86_64::*;

    const IDENTITY: [f32; 16] = [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];

    /// The rotation matrices of 8 joints, structure-of-arrays: `r[e][lane]` with `e` =
    /// `3 · column + row`.
    #[repr(C, align(32))]
    struct Rotations([[f32; 8]; 9]);

    /// Quaternions `q[0..8]` to rotation matrices, 8 at a time (256-bit lanes: one
    /// joint per lane, so no shuffles beyond the transpose in).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn rotations(q: &[&[f32; 4]; 8], out: &mut Rotations) {
        // SAFETY: each pointer is a 4-float quaternion (128-bit loads); `out` rows are
        // 8 floats (256-bit stores).
        unsafe {
            let ld = |i: usize| _mm_loadu_ps(q[i].as_ptr());
            let v04 = _mm256_set_m128(ld(4), ld(0));
            let v15 = _mm256_set_m128(ld(5), ld(1));
            let v26 = _mm256_set_m128(ld(6), ld(2));
            let v37 = _mm256_set_m128(ld(7), ld(3));
            let t0 = _mm256_unpacklo_ps(v04, v15); // x0 x1 y0 y1 | x4 x5 y4 y5
            let t1 = _mm256_unpackhi_ps(v04, v15); // z0 z1 w0 w1 | z4 z5 w4 w5
            let t2 = _mm256_unpacklo_ps(v26, v37);
            let t3 = _mm256_unpackhi_ps(v26, v37);
            let pd = _mm256_castps_pd;
            let ps = _mm256_castpd_ps;
            let x = ps(_mm256_unpacklo_pd(pd(t0), pd(t2)));
            let y = ps(_mm256_unpackhi_pd(pd(t0), pd(t2)));
            let z = ps(_mm256_unpacklo_pd(pd(t1), pd(t3)));
            let w = ps(_mm256_unpackhi_pd(pd(t1), pd(t3)));
            let (x2, y2, z2) = (
                _mm256_add_ps(x, x),
                _mm256_add_ps(y, y),
                _mm256_add_ps(z, z),
            );
            let (xx, yy, zz) = (
                _mm256_mul_ps(x, x2),
                _mm256_mul_ps(y, y2),
                _mm256_mul_ps(z, z2),
            );
            let (xy, xz, yz) = (
                _mm256_mul_ps(x, y2),
                _mm256_mul_ps(x, z2),
                _mm256_mul_ps(y, z2),
            );
            let (wx, wy, wz) = (
                _mm256_mul_ps(w, x2),
                _mm256_mul_ps(w, y2),
                _mm256_mul_ps(w, z2),
            );
            let one = _mm256_set1_ps(1.0);
            let r = [
                _mm256_sub_ps(_mm256_sub_ps(one, yy), zz), // (0, 0)
                _mm256_add_ps(xy, wz),                     // (1, 0)
                _mm256_sub_ps(xz, wy),                     // (2, 0)
                _mm256_sub_ps(xy, wz),                     // (0, 1)
                _mm256_sub_ps(_mm256_sub_ps(one, xx), zz), // (1, 1)
                _mm256_add_ps(yz, wx),                     // (2, 1)
                _mm256_add_ps(xz, wy),                     // (0, 2)
                _mm256_sub_ps(yz, wx),                     // (1, 2)
                _mm256_sub_ps(_mm256_sub_ps(one, xx), yy), // (2, 2)
            ];
            for (row, v) in out.0.iter_mut().zip(r) {
                _mm256_store_ps(row.as_mut_ptr(), v);
            }
        }
    }

    /// `parent · T · R · S` for lane `l` of `r`, into `out`. The rotation entries,
    /// scales and translations are read as broadcasts from memory (load ports), the
    /// parent's columns as plain loads; 12 multiply-adds in all.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn compose_lane(parent: &[f32; 16], r: &Rotations, l: usize, local: &Transform) -> Mat4 {
        let t: &[f32; 3] = local.translation.as_ref();
        let s: &[f32; 3] = local.scale.as_ref();
        let e = |i: usize| &r.0[i][l];
        // SAFETY: every pointer comes from a reference to an array long enough for the
        // access (4 floats for each 128-bit load, 1 for each broadcast).
        unsafe {
            let p = parent.as_ptr();
            let p0 = _mm_loadu_ps(p);
            let p1 = _mm_loadu_ps(p.add(4));
            let p2 = _mm_loadu_ps(p.add(8));
            let p3 = _mm_loadu_ps(p.add(12));
            let column = |c: usize| {
                let v = _mm_mul_ps(p0, _mm_broadcast_ss(e(3 * c)));
                let v = _mm_fmadd_ps(p1, _mm_broadcast_ss(e(3 * c + 1)), v);
                let v = _mm_fmadd_ps(p2, _mm_broadcast_ss(e(3 * c + 2)), v);
                _mm_mul_ps(v, _mm_broadcast_ss(&s[c]))
            };
            let c3 = _mm_fmadd_ps(p0, _mm_broadcast_ss(&t[0]), p3);
            let c3 = _mm_fmadd_ps(p1, _mm_broadcast_ss(&t[1]), c3);
            let c3 = _mm_fmadd_ps(p2, _mm_broadcast_ss(&t[2]), c3);
            Mat4::from_cols(
                column(0).into(),
                column(1).into(),
                column(2).into(),
                c3.into(),
            )
        }
    }

    /// Chunks of 8 joints: the 8 rotation matrices together ([`rotations`]), then each
    /// joint's product with its parent in order (a parent inside the chunk is done
    /// before its children: parents come first).
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn forward_pass_avx2(
        parents: &[Option<JointIndex>],
        range: std::ops::Range<usize>,
        local: &[Transform],
        model: &mut [Mat4],
    ) {
        assert!(
            parents.len() >= range.end && local.len() >= range.end && model.len() >= range.end,
            "pose buffers too short"
        );
        let mut r = Rotations([[0.0; 8]; 9]);
        let identity: [f32; 16] = IDENTITY;
        let out = model.as_mut_ptr();
        let mut first = range.start;
        while first < range.end {
            let count = 8.min(range.end - first);
            let q: [&[f32; 4]; 8] = std::array::from_fn(|l| {
                // Lanes past the end repeat the last joint (computed, not stored).
                local[first + l.min(count - 1)].rotation.as_ref()
            });
            rotations(&q, &mut r);
            // The entries must be read back from memory as broadcasts; without this
            // the compiler turns them into register shuffles, which are slower.
            std::hint::black_box(&mut r);
            for l in 0..count {
                let j = first + l;
                // SAFETY: `j < range.end`, within all three buffers (asserted above).
                // `parents` is a skeleton's: a parent comes before its child, so
                // `p < j` and `model[p]` is done and inside `model`; it is read
                // through `out`, as `model[j]` is written, before that write.
                unsafe {
                    let parent: &[f32; 16] = match *parents.get_unchecked(j) {
                        Some(p) => {
                            debug_assert!(p.get() < j, "parents come before children");
                            (*out.add(p.get())).as_ref()
                        }
                        None => &identity,
                    };
                    let m = compose_lane(parent, &r, l % 8, local.get_unchecked(j));
                    out.add(j).write(m);
                }
            }
            first += count;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    fn rng(state: &mut u64) -> f32 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 40) as f32) / ((1u64 << 24) as f32) - 0.5
    }

    /// A random tree of 200 joints and a random pose with non-uniform scales.
    fn random_case(seed: u64) -> (Skeleton, Vec<Transform>) {
        let mut s = seed;
        let joints = (0..200)
            .map(|i| RawJoint {
                name: format!("j{i}"),
                parent: (i > 0 && i % 37 != 0)
                    .then(|| ((rng(&mut s) + 0.5) * i as f32) as usize % i),
                rest: Transform::IDENTITY,
            })
            .collect();
        let (skeleton, _) = Skeleton::build(&RawSkeleton { joints }).unwrap();
        let pose = (0..200)
            .map(|_| {
                let axis = Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)).normalize();
                Transform::from_trs(
                    Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)) * 0.4,
                    Quat::from_axis_angle(axis, rng(&mut s) * 6.0),
                    Vec3::new(
                        1.0 + rng(&mut s) * 0.2,
                        1.0 + rng(&mut s) * 0.2,
                        1.0 - rng(&mut s) * 0.2,
                    ),
                )
            })
            .collect();
        (skeleton, pose)
    }

    fn reference(skeleton: &Skeleton, local: &[Transform]) -> Vec<Mat4> {
        let mut model: Vec<Mat4> = Vec::with_capacity(local.len());
        for (j, l) in local.iter().enumerate() {
            let m = l.to_mat4();
            let m = match skeleton.parent(JointIndex(j as u32)) {
                Some(p) => model[p.get()] * m,
                None => m,
            };
            model.push(m);
        }
        model
    }

    #[test]
    fn local_to_model_matches_matrix_products() {
        for seed in 1..6 {
            let (skeleton, pose) = random_case(seed);
            let want = reference(&skeleton, &pose);
            let mut got = vec![Mat4::ZERO; 200];
            local_to_model(&skeleton, &pose, &mut got);
            for (g, w) in got.iter().zip(&want) {
                let scale = w
                    .abs()
                    .to_cols_array()
                    .iter()
                    .fold(1.0f32, |a, &b| a.max(b));
                let err = (*g - *w)
                    .abs()
                    .to_cols_array()
                    .iter()
                    .fold(0.0f32, |a, &b| a.max(b));
                assert!(err <= 1e-5 * scale, "err {err:e} (scale {scale})\n{g}\n{w}");
            }
        }
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn every_kernel_matches_matrix_products() {
        let (skeleton, pose) = random_case(11);
        let want = reference(&skeleton, &pose);
        let check = |got: &[Mat4]| {
            for (g, w) in got.iter().zip(&want) {
                let scale = w
                    .abs()
                    .to_cols_array()
                    .iter()
                    .fold(1.0f32, |a, &b| a.max(b));
                assert!(g.abs_diff_eq(*w, 1e-5 * scale), "{g}\n{w}");
            }
        };
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            let mut got = vec![Mat4::ZERO; 200];
            // SAFETY: the features were just detected.
            unsafe { fast::forward_pass_avx2(&skeleton.parents, 0..200, &pose, &mut got) };
            check(&got);
            // Ranges that start and end inside a chunk of 8; earlier joints as given.
            for (start, end) in [(0, 1), (0, 13), (5, 19), (7, 8), (9, 200), (190, 197)] {
                let mut got = want.clone();
                got[start..end].fill(Mat4::ZERO);
                // SAFETY: as above.
                unsafe {
                    fast::forward_pass_avx2(&skeleton.parents, start..end, &pose, &mut got);
                };
                check(&got);
            }
        }
    }

    #[test]
    fn a_single_joint_gives_its_trs_matrix() {
        let raw = RawSkeleton {
            joints: vec![RawJoint {
                name: "a".into(),
                parent: None,
                rest: Transform::IDENTITY,
            }],
        };
        let (skeleton, _) = Skeleton::build(&raw).unwrap();
        let t = Transform::from_trs(
            Vec3::new(1.0, 2.0, 3.0),
            Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            Vec3::new(2.0, 3.0, 4.0),
        );
        let mut model = [Mat4::ZERO];
        local_to_model(&skeleton, &[t], &mut model);
        // R_y(90°): x → −z, z → x. Columns: (0,0,−2), (0,3,0), (4,0,0), (1,2,3).
        let want = Mat4::from_cols_array(&[
            0.0, 0.0, -2.0, 0.0, 0.0, 3.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 1.0,
        ]);
        assert!(model[0].abs_diff_eq(want, 1e-6), "{}", model[0]);
    }

    #[test]
    fn subtree_pass_updates_only_the_subtree() {
        let (skeleton, pose) = random_case(9);
        let want = reference(&skeleton, &pose);
        let root = JointIndex(3);
        let mut got = want.clone();
        let sentinel = Mat4::from_scale(Vec3::splat(7.0));
        for m in got.iter_mut() {
            *m = sentinel;
        }
        // The parent chain must be up to date; give it the reference values.
        let mut j = root;
        while let Some(p) = skeleton.parent(j) {
            got[p.get()] = want[p.get()];
            j = p;
        }
        local_to_model_subtree(&skeleton, root, &pose, &mut got);
        for j in 0..200 {
            if skeleton.subtree(root).contains(&j) {
                assert!(got[j].abs_diff_eq(want[j], 1e-4), "joint {j}");
            } else if !skeleton.is_ancestor_or_self(JointIndex(j as u32), root) {
                assert_eq!(got[j], sentinel, "joint {j} outside the sub-tree changed");
            }
        }
    }
}
