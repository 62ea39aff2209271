//! Which joint of a skeleton is which humanoid bone ([`HumanoidMap`]: found by name, then
//! corrected by a TOML map file), and which source joint drives which target joint
//! ([`JointMap`]).
//!
//! ```text
//!  source Skeleton ──HumanoidMap::auto──▶ bone → joint ─┐ (+ --source-map file)
//!                                                       ├──JointMap::new──▶ (source, target) pairs
//!  target Skeleton ──HumanoidMap::auto──▶ bone → joint ─┘ (+ --map file)   + same-name joints
//! ```
//!
//! A map file (at most [`MAX_MAP_FILE`] bytes) has one table, `map`, from canonical bone
//! names to joint names of the skeleton it is given for; an empty string unmaps a bone
//! the automatic pass found:
//!
//! ```toml
//! [map]
//! Hips = "mixamorig:Hips"
//! LeftUpperArm = "mixamorig:LeftArm"
//! LeftToes = ""
//! ```

use crate::bone::{Bone, normalize};
use puppetry_rig::rigfile::Location;
use puppetry_rig::{JointIndex, Skeleton};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::Spanned;

/// Largest joint map file: 1 MiB (a map has one line per humanoid bone).
pub const MAX_MAP_FILE: u64 = 1 << 20;

/// The humanoid bones of one skeleton: bone → joint, each joint used at most once.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct HumanoidMap {
    joints: [Option<JointIndex>; Bone::ALL.len()],
}

/// A map file that could not be read or does not fit the skeleton.
#[derive(Debug, Error)]
#[error("{}:{location}: {problem}", path.display())]
pub struct MapError {
    /// The map file.
    pub path: PathBuf,
    /// Where in it (1-based line and column).
    pub location: Location,
    /// What is wrong.
    pub problem: MapProblem,
}

/// What is wrong in a map file.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum MapProblem {
    /// The file could not be read (missing, not a regular file, over the size limit).
    #[error("cannot read the map file: {0}")]
    Read(String),
    /// Not TOML, a wrong type, or a key other than `map` at the top.
    #[error("{0}")]
    Toml(String),
    /// A key of `[map]` that is not a canonical bone name.
    #[error("`{key}` is not a humanoid bone; expected one of {}", bone_list())]
    UnknownBone {
        /// The key as written.
        key: String,
    },
    /// A joint name the skeleton does not have.
    #[error("{bone} = {joint:?}: the skeleton has no joint named {joint:?}")]
    UnknownJoint {
        /// The bone.
        bone: Bone,
        /// The joint name as written.
        joint: String,
    },
    /// One joint given for two bones.
    #[error("{bone} = {joint:?}: that joint is already {other}")]
    JointTwice {
        /// The bone.
        bone: Bone,
        /// The joint name.
        joint: String,
        /// The bone it was given for first.
        other: Bone,
    },
}

fn bone_list() -> String {
    Bone::ALL.map(Bone::name).join(", ")
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMapFile {
    #[serde(default)]
    map: BTreeMap<Spanned<String>, Spanned<String>>,
}

impl HumanoidMap {
    /// The joint of `bone`, if mapped.
    #[must_use]
    pub fn get(&self, bone: Bone) -> Option<JointIndex> {
        self.joints[bone.index()]
    }

    /// Maps `bone` to `joint` (or unmaps it), releasing any other bone that had `joint`.
    pub fn set(&mut self, bone: Bone, joint: Option<JointIndex>) {
        if joint.is_some() {
            for j in &mut self.joints {
                if *j == joint {
                    *j = None;
                }
            }
        }
        self.joints[bone.index()] = joint;
    }

    /// The mapped bones with their joints, in [`Bone::ALL`] order.
    pub fn iter(&self) -> impl Iterator<Item = (Bone, JointIndex)> + '_ {
        Bone::ALL
            .into_iter()
            .filter_map(|b| self.get(b).map(|j| (b, j)))
    }

    /// The bones no joint was found for.
    #[must_use]
    pub fn unmapped(&self) -> Vec<Bone> {
        Bone::ALL
            .into_iter()
            .filter(|&b| self.get(b).is_none())
            .collect()
    }

    /// The bones of `skeleton` recognised from joint names: Mixamo (`mixamorig:LeftUpLeg`),
    /// VRM / Unity humanoid (`LeftUpperArm`, `J_Bip_L_UpperArm`), Unreal-style
    /// (`upperarm_l`, `thigh_r`, `pelvis`, `calf_l`), 3ds Max Biped (`Bip01 L Thigh`),
    /// Blender-style (`UpperArm.L`) and BVH/CMU (`LeftUpLeg`, `LeftArm`). Among several
    /// joints that spell a bone, the best spelling wins, then a joint below the bone's
    /// mapped canonical ancestor, then the shallowest. Spine, chest and upper chest are
    /// the joints between the hips and the neck (one: spine; two: spine, chest; more:
    /// spine, chest, and the last as upper chest).
    #[must_use]
    pub fn auto(skeleton: &Skeleton) -> Self {
        let names: Vec<_> = skeleton.names().iter().map(|n| normalize(n)).collect();
        let mut map = Self::default();
        let mut used = vec![false; skeleton.len()];
        for bone in Bone::ALL {
            let anchor =
                std::iter::successors(bone.parent(), |b| b.parent()).find_map(|b| map.get(b));
            let best = (0..skeleton.len())
                .filter(|&j| !used[j])
                .filter_map(|j| bone.rank(&names[j]).map(|r| (j, r)))
                .map(|(j, r)| {
                    let joint = JointIndex(j as u32);
                    let outside = anchor.is_some_and(|a| !skeleton.is_ancestor_or_self(a, joint));
                    ((outside, r, skeleton.depth(joint), j), joint)
                })
                .min_by_key(|(k, _)| *k);
            if let Some((_, joint)) = best {
                used[joint.get()] = true;
                map.joints[bone.index()] = Some(joint);
            }
        }
        map.find_spine(skeleton);
        map
    }

    fn find_spine(&mut self, skeleton: &Skeleton) {
        let Some(hips) = self.get(Bone::Hips) else {
            return;
        };
        let top = [
            Bone::Neck,
            Bone::Head,
            Bone::LeftShoulder,
            Bone::RightShoulder,
        ]
        .into_iter()
        .find_map(|b| self.get(b));
        let Some(path) = top.and_then(|t| skeleton.path(hips, t)) else {
            return;
        };
        let inner = &path[1..path.len() - 1];
        let slots: &[Bone] = match inner.len() {
            0 => &[],
            1 => &[Bone::Spine],
            2 => &[Bone::Spine, Bone::Chest],
            _ => &[Bone::Spine, Bone::Chest, Bone::UpperChest],
        };
        for (k, &bone) in slots.iter().enumerate() {
            let joint = if k == 2 {
                inner[inner.len() - 1]
            } else {
                inner[k]
            };
            self.joints[bone.index()] = Some(joint);
        }
    }

    /// Applies a map file's `[map]` entries (read through `puppetry-io`, at most
    /// [`MAX_MAP_FILE`] bytes) over this map.
    ///
    /// # Errors
    /// An unreadable file, bad TOML, an unknown bone, a joint the skeleton lacks, a joint
    /// given twice: each with the file, line and column.
    pub fn apply_file(&mut self, skeleton: &Skeleton, path: &Path) -> Result<(), MapError> {
        let text = puppetry_io::read_limited_string(path, MAX_MAP_FILE).map_err(|e| MapError {
            path: path.to_path_buf(),
            location: Location { line: 1, column: 1 },
            problem: MapProblem::Read(e.to_string()),
        })?;
        self.apply_toml(skeleton, &text, path)
    }

    /// [`Self::apply_file`] on text already read (`path` names it in errors).
    ///
    /// # Errors
    /// As [`Self::apply_file`].
    pub fn apply_toml(
        &mut self,
        skeleton: &Skeleton,
        text: &str,
        path: &Path,
    ) -> Result<(), MapError> {
        let err = |offset: usize, problem| MapError {
            path: path.to_path_buf(),
            location: Location::of_offset(text, offset),
            problem,
        };
        let raw: RawMapFile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            err(offset, MapProblem::Toml(e.message().to_owned()))
        })?;
        let mut given: HashMap<JointIndex, Bone> = HashMap::new();
        for (key, value) in &raw.map {
            let bone = Bone::from_name(key.get_ref()).ok_or_else(|| {
                err(
                    key.span().start,
                    MapProblem::UnknownBone {
                        key: key.get_ref().clone(),
                    },
                )
            })?;
            let name = value.get_ref();
            if name.is_empty() {
                self.set(bone, None);
                continue;
            }
            let joint = skeleton.find(name).ok_or_else(|| {
                err(
                    value.span().start,
                    MapProblem::UnknownJoint {
                        bone,
                        joint: name.clone(),
                    },
                )
            })?;
            if let Some(&other) = given.get(&joint) {
                return Err(err(
                    value.span().start,
                    MapProblem::JointTwice {
                        bone,
                        joint: name.clone(),
                        other,
                    },
                ));
            }
            given.insert(joint, bone);
            self.set(bone, Some(joint));
        }
        Ok(())
    }
}

/// The joints below `hips` whose names are non-empty and unique in the whole skeleton.
fn unique_names(sk: &Skeleton, hips: JointIndex) -> HashMap<&str, JointIndex> {
    let mut all: HashMap<&str, usize> = HashMap::new();
    for n in sk.names() {
        *all.entry(n.as_str()).or_default() += 1;
    }
    sk.subtree(hips)
        .map(|j| (sk.names()[j].as_str(), JointIndex(j as u32)))
        .filter(|(n, _)| !n.is_empty() && all.get(n) == Some(&1))
        .collect()
}

/// One source joint driving one target joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pair {
    /// The joint of the source skeleton.
    pub source: JointIndex,
    /// The joint of the target skeleton.
    pub target: JointIndex,
    /// The humanoid bone both are, or `None` for a pair matched by identical names.
    pub bone: Option<Bone>,
}

/// Which source joint drives which target joint: the humanoid bones both skeletons have,
/// then joints with the same name in both (each name unique in both skeletons, below both
/// hips, not already paired: fingers, tails, props). Pairs are in target joint order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct JointMap {
    pairs: Vec<Pair>,
    source: HumanoidMap,
    target: HumanoidMap,
}

impl JointMap {
    /// Pairs the bones of two humanoid maps, and (when `same_names`) the joints below both
    /// hips whose names match exactly.
    #[must_use]
    pub fn new(
        source: &Skeleton,
        source_bones: &HumanoidMap,
        target: &Skeleton,
        target_bones: &HumanoidMap,
        same_names: bool,
    ) -> Self {
        let mut pairs: Vec<Pair> = Bone::ALL
            .into_iter()
            .filter_map(|b| {
                Some(Pair {
                    source: source_bones.get(b)?,
                    target: target_bones.get(b)?,
                    bone: Some(b),
                })
            })
            .collect();
        if same_names
            && let (Some(sh), Some(th)) =
                (source_bones.get(Bone::Hips), target_bones.get(Bone::Hips))
        {
            let (su, tu) = (unique_names(source, sh), unique_names(target, th));
            let mut taken_s: Vec<bool> = vec![false; source.len()];
            let mut taken_t: Vec<bool> = vec![false; target.len()];
            for p in &pairs {
                taken_s[p.source.get()] = true;
                taken_t[p.target.get()] = true;
            }
            for (name, &t) in &tu {
                if let Some(&s) = su.get(name)
                    && !taken_s[s.get()]
                    && !taken_t[t.get()]
                {
                    pairs.push(Pair {
                        source: s,
                        target: t,
                        bone: None,
                    });
                }
            }
        }
        pairs.sort_by_key(|p| p.target);
        Self {
            pairs,
            source: source_bones.clone(),
            target: target_bones.clone(),
        }
    }

    /// [`HumanoidMap::auto`] on both skeletons, each corrected by its map file if given,
    /// then [`JointMap::new`] with same-name pairs.
    ///
    /// # Errors
    /// A bad map file.
    pub fn auto(
        source: &Skeleton,
        source_file: Option<&Path>,
        target: &Skeleton,
        target_file: Option<&Path>,
    ) -> Result<Self, MapError> {
        let mut s = HumanoidMap::auto(source);
        if let Some(f) = source_file {
            s.apply_file(source, f)?;
        }
        let mut t = HumanoidMap::auto(target);
        if let Some(f) = target_file {
            t.apply_file(target, f)?;
        }
        Ok(Self::new(source, &s, target, &t, true))
    }

    /// The pairs, in target joint order.
    #[must_use]
    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

    /// The source skeleton's humanoid bones.
    #[must_use]
    pub fn source_bones(&self) -> &HumanoidMap {
        &self.source
    }

    /// The target skeleton's humanoid bones.
    #[must_use]
    pub fn target_bones(&self) -> &HumanoidMap {
        &self.target
    }

    /// The humanoid bones that are not paired (missing on one side or both), each with
    /// whether the source and the target have it.
    #[must_use]
    pub fn unpaired_bones(&self) -> Vec<(Bone, bool, bool)> {
        Bone::ALL
            .into_iter()
            .map(|b| {
                (
                    b,
                    self.source.get(b).is_some(),
                    self.target.get(b).is_some(),
                )
            })
            .filter(|&(_, s, t)| !(s && t))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use puppetry_rig::{RawJoint, RawSkeleton, Transform};

    fn skeleton(joints: &[(&str, Option<usize>)]) -> Skeleton {
        let raw = RawSkeleton {
            joints: joints
                .iter()
                .map(|&(name, parent)| RawJoint {
                    name: name.to_owned(),
                    parent,
                    rest: Transform::IDENTITY,
                })
                .collect(),
        };
        Skeleton::build(&raw).expect("a tree").0
    }

    fn names(sk: &Skeleton, map: &HumanoidMap) -> Vec<(Bone, String)> {
        map.iter()
            .map(|(b, j)| (b, sk.name(j).to_owned()))
            .collect()
    }

    #[test]
    fn mixamo_names() {
        let p = |s: &str| format!("mixamorig:{s}");
        let list = [
            ("Hips", None),
            ("Spine", Some(0)),
            ("Spine1", Some(1)),
            ("Spine2", Some(2)),
            ("Neck", Some(3)),
            ("Head", Some(4)),
            ("LeftShoulder", Some(3)),
            ("LeftArm", Some(6)),
            ("LeftForeArm", Some(7)),
            ("LeftHand", Some(8)),
            ("LeftHandIndex1", Some(9)),
            ("LeftUpLeg", Some(0)),
            ("LeftLeg", Some(11)),
            ("LeftFoot", Some(12)),
            ("LeftToeBase", Some(13)),
            ("LeftToe_End", Some(14)),
        ];
        let owned: Vec<(String, Option<usize>)> =
            list.iter().map(|&(n, par)| (p(n), par)).collect();
        let joints: Vec<(&str, Option<usize>)> =
            owned.iter().map(|(n, par)| (n.as_str(), *par)).collect();
        let sk = skeleton(&joints);
        let map = HumanoidMap::auto(&sk);
        let got = names(&sk, &map);
        let want: Vec<(Bone, String)> = [
            (Bone::Hips, "Hips"),
            (Bone::Spine, "Spine"),
            (Bone::Chest, "Spine1"),
            (Bone::UpperChest, "Spine2"),
            (Bone::Neck, "Neck"),
            (Bone::Head, "Head"),
            (Bone::LeftShoulder, "LeftShoulder"),
            (Bone::LeftUpperArm, "LeftArm"),
            (Bone::LeftLowerArm, "LeftForeArm"),
            (Bone::LeftHand, "LeftHand"),
            (Bone::LeftUpperLeg, "LeftUpLeg"),
            (Bone::LeftLowerLeg, "LeftLeg"),
            (Bone::LeftFoot, "LeftFoot"),
            (Bone::LeftToes, "LeftToeBase"),
        ]
        .iter()
        .map(|&(b, n)| (b, p(n)))
        .collect();
        assert_eq!(got, want);
        assert!(map.unmapped().contains(&Bone::RightHand));
    }

    #[test]
    fn unreal_names() {
        let sk = skeleton(&[
            ("root", None),
            ("pelvis", Some(0)),
            ("spine_01", Some(1)),
            ("spine_02", Some(2)),
            ("spine_03", Some(3)),
            ("clavicle_l", Some(4)),
            ("upperarm_l", Some(5)),
            ("lowerarm_l", Some(6)),
            ("hand_l", Some(7)),
            ("neck_01", Some(4)),
            ("head", Some(9)),
            ("thigh_r", Some(1)),
            ("calf_r", Some(11)),
            ("foot_r", Some(12)),
            ("ball_r", Some(13)),
        ]);
        let map = HumanoidMap::auto(&sk);
        let n = |b| map.get(b).map(|j| sk.name(j).to_owned());
        assert_eq!(n(Bone::Hips).as_deref(), Some("pelvis"));
        assert_eq!(n(Bone::Spine).as_deref(), Some("spine_01"));
        assert_eq!(n(Bone::Chest).as_deref(), Some("spine_02"));
        assert_eq!(n(Bone::UpperChest).as_deref(), Some("spine_03"));
        assert_eq!(n(Bone::LeftShoulder).as_deref(), Some("clavicle_l"));
        assert_eq!(n(Bone::LeftUpperArm).as_deref(), Some("upperarm_l"));
        assert_eq!(n(Bone::LeftLowerArm).as_deref(), Some("lowerarm_l"));
        assert_eq!(n(Bone::Neck).as_deref(), Some("neck_01"));
        assert_eq!(n(Bone::RightUpperLeg).as_deref(), Some("thigh_r"));
        assert_eq!(n(Bone::RightLowerLeg).as_deref(), Some("calf_r"));
        assert_eq!(n(Bone::RightToes).as_deref(), Some("ball_r"));
        assert_eq!(n(Bone::LeftUpperLeg), None);
    }

    #[test]
    fn blender_duplicates_pick_the_shallowest_best_spelling() {
        // RobotExpressive's shape: UpperArm.L has a child `Arm.L` and a duplicate name.
        let sk = skeleton(&[
            ("Hips", None),
            ("Abdomen", Some(0)),
            ("Torso", Some(1)),
            ("Shoulder.L", Some(2)),
            ("Shoulder.L", Some(3)),
            ("UpperArm.L", Some(3)),
            ("Arm.L", Some(5)),
            ("LowerArm.L", Some(5)),
            ("Neck", Some(2)),
        ]);
        let map = HumanoidMap::auto(&sk);
        assert_eq!(map.get(Bone::LeftShoulder), Some(JointIndex(3)));
        assert_eq!(
            map.get(Bone::LeftUpperArm).map(|j| sk.name(j)),
            Some("UpperArm.L")
        );
        assert_eq!(
            map.get(Bone::LeftLowerArm).map(|j| sk.name(j)),
            Some("LowerArm.L")
        );
        assert_eq!(map.get(Bone::Spine).map(|j| sk.name(j)), Some("Abdomen"));
        assert_eq!(map.get(Bone::Chest).map(|j| sk.name(j)), Some("Torso"));
        assert_eq!(map.get(Bone::UpperChest), None);
    }

    #[test]
    fn map_file_overrides_and_errors() {
        let sk = skeleton(&[("a", None), ("b", Some(0)), ("Hips", Some(0))]);
        let path = Path::new("m.toml");
        let mut map = HumanoidMap::auto(&sk);
        assert_eq!(map.get(Bone::Hips), Some(JointIndex(2)));
        map.apply_toml(&sk, "[map]\nHips = \"a\"\nSpine = \"b\"\n", path)
            .expect("valid");
        assert_eq!(map.get(Bone::Hips), Some(JointIndex(0)));
        assert_eq!(map.get(Bone::Spine), Some(JointIndex(1)));
        map.apply_toml(&sk, "[map]\nSpine = \"\"\n", path)
            .expect("valid");
        assert_eq!(map.get(Bone::Spine), None);

        let e = map
            .apply_toml(&sk, "[map]\nLeftArm = \"a\"\n", path)
            .expect_err("unknown bone");
        assert_eq!(
            e.to_string().split(';').next(),
            Some("m.toml:2:1: `LeftArm` is not a humanoid bone")
        );
        let e = map
            .apply_toml(&sk, "[map]\nHead = \"nope\"\n", path)
            .expect_err("unknown joint");
        assert_eq!(
            e.to_string(),
            "m.toml:2:8: Head = \"nope\": the skeleton has no joint named \"nope\""
        );
        let e = map
            .apply_toml(&sk, "[map]\nHead = \"a\"\nNeck = \"a\"\n", path)
            .expect_err("twice");
        assert!(e.to_string().contains("already Head"), "{e}");
        let e = map
            .apply_toml(&sk, "[bones]\nHead = \"a\"\n", path)
            .expect_err("unknown table");
        assert!(e.to_string().starts_with("m.toml:1:"), "{e}");
        let e = map
            .apply_toml(&sk, "[map]\nHead = 3\n", path)
            .expect_err("not a string");
        assert!(e.to_string().starts_with("m.toml:2:"), "{e}");
    }
}
