//! A rig file against a skeleton: [`RigFile::resolve`] (one joint kind per skeleton joint)
//! and [`RigFile::resolve_chains`] (the chains' joints found), with an unknown name reported
//! with the model's names and a "did you mean".

use super::{Location, ResolvedChain, RigFile, RigFileError, RigFileProblem};
use crate::{JointIndex, JointKind, Skeleton};
use std::collections::HashMap;

impl RigFile {
    /// One joint kind per skeleton joint: the kind the file gives for the joint's name,
    /// [`JointKind::Free`] for joints it does not name. Joints named like a `[[dh]]` row
    /// (as in a model built from the chain) get the row's kind unless `[joints]` names
    /// them too. When several joints share a name, all get the kind.
    ///
    /// # Errors
    /// A `[joints.NAME]` or a chain joint that the skeleton does not have, or a chain
    /// whose root is not an ancestor of its effector.
    pub fn resolve(&self, skeleton: &Skeleton) -> Result<Vec<JointKind>, RigFileError> {
        let mut kinds = vec![JointKind::Free; skeleton.len()];
        // One pass over the skeleton's names, not one per entry: a skeleton may have a
        // million joints.
        let mut by_name: HashMap<&str, Vec<usize>> = HashMap::new();
        for (j, name) in skeleton.names().iter().enumerate() {
            by_name.entry(name.as_str()).or_default().push(j);
        }
        let joints_named = |name: &str| by_name.get(name).map_or(&[][..], Vec::as_slice);
        if let Some(dh) = &self.dh {
            for (row, kind) in dh.rows.iter().zip(dh.joint_kinds()) {
                for &j in joints_named(&row.name) {
                    kinds[j] = kind;
                }
            }
        }
        for joint in &self.joints {
            let found = joints_named(&joint.name);
            if found.is_empty() {
                return Err(self.unknown_joint(&joint.name, joint.location, skeleton));
            }
            for &j in found {
                kinds[j] = joint.kind;
            }
        }
        self.chains_in(skeleton, |name| {
            joints_named(name).first().map(|&j| JointIndex(j as u32))
        })?;
        Ok(kinds)
    }

    /// The `[chains]` entries with their joints found in `skeleton`.
    ///
    /// # Errors
    /// A root or effector name the skeleton does not have, or a root that is not an
    /// ancestor of (or the same as) the effector.
    pub fn resolve_chains(&self, skeleton: &Skeleton) -> Result<Vec<ResolvedChain>, RigFileError> {
        if self.chains.len() <= 1 {
            return self.chains_in(skeleton, |name| skeleton.find(name));
        }
        let mut first: HashMap<&str, JointIndex> = HashMap::new();
        for (j, name) in skeleton.names().iter().enumerate() {
            first.entry(name.as_str()).or_insert(JointIndex(j as u32));
        }
        self.chains_in(skeleton, |name| first.get(name).copied())
    }

    /// [`RigFile::resolve_chains`] with `find` giving the first joint of a name.
    fn chains_in(
        &self,
        skeleton: &Skeleton,
        find: impl Fn(&str) -> Option<JointIndex>,
    ) -> Result<Vec<ResolvedChain>, RigFileError> {
        self.chains
            .iter()
            .map(|c| {
                let root = find(&c.root)
                    .ok_or_else(|| self.unknown_joint(&c.root, c.root_location, skeleton))?;
                let effector = find(&c.effector).ok_or_else(|| {
                    self.unknown_joint(&c.effector, c.effector_location, skeleton)
                })?;
                if !skeleton.is_ancestor_or_self(root, effector) {
                    return Err(RigFileError {
                        path: self.path.clone(),
                        location: c.location,
                        problem: RigFileProblem::NotAChain {
                            chain: c.name.clone(),
                            root: c.root.clone(),
                            effector: c.effector.clone(),
                        },
                    });
                }
                Ok(ResolvedChain {
                    name: c.name.clone(),
                    root,
                    effector,
                    solver: c.solver.clone(),
                })
            })
            .collect()
    }

    fn unknown_joint(&self, name: &str, location: Location, skeleton: &Skeleton) -> RigFileError {
        const SHOWN: usize = 64;
        let names = skeleton.names();
        let mut known = names
            .iter()
            .take(SHOWN)
            .map(|n| {
                if n.is_empty() {
                    "(unnamed)"
                } else {
                    n.as_str()
                }
            })
            .collect::<Vec<_>>()
            .join(", ");
        if names.len() > SHOWN {
            known.push_str(&format!(" … and {} more", names.len() - SHOWN));
        }
        if names.is_empty() {
            known = "(none)".to_owned();
        }
        let hint =
            did_you_mean(name, names).map_or(String::new(), |n| format!("; did you mean `{n}`?"));
        RigFileError {
            path: self.path.clone(),
            location,
            problem: RigFileProblem::UnknownJoint {
                name: name.to_owned(),
                line: location.line,
                known,
                hint,
            },
        }
    }
}

/// The closest name to `name` by edit distance, if one is close enough (at most
/// `max(2, len / 4)` edits). Best effort within a fixed amount of work, as the names can
/// be many (a skeleton of a million joints) and long: names over 64 characters, and those
/// whose length alone puts them too far, are skipped, and the search stops after about
/// 20 million character comparisons.
pub fn did_you_mean<'a>(name: &str, names: &'a [String]) -> Option<&'a String> {
    const LONGEST: usize = 64;
    const BUDGET: usize = 20_000_000;
    let want = name.to_lowercase();
    let want_len = want.chars().count();
    if want_len > LONGEST {
        return None;
    }
    let mut work = 0usize;
    let mut best: Option<(usize, &String)> = None;
    for n in names {
        let len = n.chars().count();
        if n.is_empty() || len > LONGEST {
            continue;
        }
        let allowed = 2.max(n.len() / 4);
        if len.abs_diff(want_len) > allowed {
            continue;
        }
        work += len * want_len;
        if work > BUDGET {
            break;
        }
        let d = edit_distance(&n.to_lowercase(), &want);
        if d <= allowed && best.is_none_or(|(b, _)| d < b) {
            best = Some((d, n));
        }
    }
    best.map(|(_, n)| n)
}

/// Levenshtein distance over chars, for "did you mean".
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}
