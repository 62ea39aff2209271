//! The canonical humanoid bone set (Unity/VRM humanoid names), and the rules that recognise
//! those bones in the joint names of common conventions.
//!
//! ```text
//!                      Head
//!                      Neck
//!  LeftHand ─ LeftLowerArm ─ LeftUpperArm ─ LeftShoulder ─ UpperChest ─ RightShoulder ─ …
//!                      Chest
//!                      Spine
//!            LeftUpperLeg ─ Hips ─ RightUpperLeg
//!            LeftLowerLeg          RightLowerLeg
//!            LeftFoot ─ LeftToes   RightFoot ─ RightToes
//! ```

/// One bone of the canonical humanoid. The names are the Unity / VRM humanoid names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[allow(missing_docs)] // the variant names are the documentation
pub enum Bone {
    Hips,
    Spine,
    Chest,
    UpperChest,
    Neck,
    Head,
    LeftShoulder,
    LeftUpperArm,
    LeftLowerArm,
    LeftHand,
    RightShoulder,
    RightUpperArm,
    RightLowerArm,
    RightHand,
    LeftUpperLeg,
    LeftLowerLeg,
    LeftFoot,
    LeftToes,
    RightUpperLeg,
    RightLowerLeg,
    RightFoot,
    RightToes,
}

/// Which side of the body a bone is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Side {
    Centre,
    Left,
    Right,
}

impl Bone {
    /// Every bone, parents before children.
    pub const ALL: [Self; 22] = [
        Self::Hips,
        Self::Spine,
        Self::Chest,
        Self::UpperChest,
        Self::Neck,
        Self::Head,
        Self::LeftShoulder,
        Self::LeftUpperArm,
        Self::LeftLowerArm,
        Self::LeftHand,
        Self::RightShoulder,
        Self::RightUpperArm,
        Self::RightLowerArm,
        Self::RightHand,
        Self::LeftUpperLeg,
        Self::LeftLowerLeg,
        Self::LeftFoot,
        Self::LeftToes,
        Self::RightUpperLeg,
        Self::RightLowerLeg,
        Self::RightFoot,
        Self::RightToes,
    ];

    /// The canonical name (`"LeftUpperArm"`), as map files spell it.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Hips => "Hips",
            Self::Spine => "Spine",
            Self::Chest => "Chest",
            Self::UpperChest => "UpperChest",
            Self::Neck => "Neck",
            Self::Head => "Head",
            Self::LeftShoulder => "LeftShoulder",
            Self::LeftUpperArm => "LeftUpperArm",
            Self::LeftLowerArm => "LeftLowerArm",
            Self::LeftHand => "LeftHand",
            Self::RightShoulder => "RightShoulder",
            Self::RightUpperArm => "RightUpperArm",
            Self::RightLowerArm => "RightLowerArm",
            Self::RightHand => "RightHand",
            Self::LeftUpperLeg => "LeftUpperLeg",
            Self::LeftLowerLeg => "LeftLowerLeg",
            Self::LeftFoot => "LeftFoot",
            Self::LeftToes => "LeftToes",
            Self::RightUpperLeg => "RightUpperLeg",
            Self::RightLowerLeg => "RightLowerLeg",
            Self::RightFoot => "RightFoot",
            Self::RightToes => "RightToes",
        }
    }

    /// The bone with this canonical name (exact spelling), if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }

    /// Position in [`Bone::ALL`].
    #[must_use]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The canonical parent (`None` for the hips). Spine bones a rig lacks are skipped by
    /// the caller, so `UpperChest`'s parent is `Chest` even where a rig has no chest.
    #[must_use]
    pub const fn parent(self) -> Option<Self> {
        Some(match self {
            Self::Hips => return None,
            Self::Spine | Self::LeftUpperLeg | Self::RightUpperLeg => Self::Hips,
            Self::Chest => Self::Spine,
            Self::UpperChest => Self::Chest,
            Self::Neck | Self::LeftShoulder | Self::RightShoulder => Self::UpperChest,
            Self::Head => Self::Neck,
            Self::LeftUpperArm => Self::LeftShoulder,
            Self::LeftLowerArm => Self::LeftUpperArm,
            Self::LeftHand => Self::LeftLowerArm,
            Self::RightUpperArm => Self::RightShoulder,
            Self::RightLowerArm => Self::RightUpperArm,
            Self::RightHand => Self::RightLowerArm,
            Self::LeftLowerLeg => Self::LeftUpperLeg,
            Self::LeftFoot => Self::LeftLowerLeg,
            Self::LeftToes => Self::LeftFoot,
            Self::RightLowerLeg => Self::RightUpperLeg,
            Self::RightFoot => Self::RightLowerLeg,
            Self::RightToes => Self::RightFoot,
        })
    }

    /// The bones that give this bone its direction at rest (the first one both rigs map
    /// is used to compensate the rest-pose difference), nearest first.
    #[must_use]
    pub(crate) const fn aim(self) -> &'static [Self] {
        match self {
            Self::Hips => &[Self::Spine, Self::Chest, Self::UpperChest, Self::Neck],
            Self::Spine => &[Self::Chest, Self::UpperChest, Self::Neck, Self::Head],
            Self::Chest => &[Self::UpperChest, Self::Neck, Self::Head],
            Self::UpperChest => &[Self::Neck, Self::Head],
            Self::Neck => &[Self::Head],
            Self::LeftShoulder => &[Self::LeftUpperArm, Self::LeftLowerArm],
            Self::LeftUpperArm => &[Self::LeftLowerArm, Self::LeftHand],
            Self::LeftLowerArm => &[Self::LeftHand],
            Self::RightShoulder => &[Self::RightUpperArm, Self::RightLowerArm],
            Self::RightUpperArm => &[Self::RightLowerArm, Self::RightHand],
            Self::RightLowerArm => &[Self::RightHand],
            Self::LeftUpperLeg => &[Self::LeftLowerLeg, Self::LeftFoot],
            Self::LeftLowerLeg => &[Self::LeftFoot],
            Self::LeftFoot => &[Self::LeftToes],
            Self::RightUpperLeg => &[Self::RightLowerLeg, Self::RightFoot],
            Self::RightLowerLeg => &[Self::RightFoot],
            Self::RightFoot => &[Self::RightToes],
            Self::Head | Self::LeftHand | Self::RightHand | Self::LeftToes | Self::RightToes => &[],
        }
    }

    pub(crate) const fn side(self) -> Side {
        match self {
            Self::LeftShoulder
            | Self::LeftUpperArm
            | Self::LeftLowerArm
            | Self::LeftHand
            | Self::LeftUpperLeg
            | Self::LeftLowerLeg
            | Self::LeftFoot
            | Self::LeftToes => Side::Left,
            Self::RightShoulder
            | Self::RightUpperArm
            | Self::RightLowerArm
            | Self::RightHand
            | Self::RightUpperLeg
            | Self::RightLowerLeg
            | Self::RightFoot
            | Self::RightToes => Side::Right,
            _ => Side::Centre,
        }
    }

    /// The side-less spellings of this bone after [`normalize`], best first. Spine, chest
    /// and upper chest are found from the hierarchy instead (the joints between the hips
    /// and the neck), since conventions number them differently.
    const fn spellings(self) -> &'static [&'static str] {
        match self {
            Self::Hips => &["hips", "pelvis", "hip"],
            Self::Neck => &["neck"],
            Self::Head => &["head"],
            Self::LeftShoulder | Self::RightShoulder => &["shoulder", "clavicle", "collar"],
            Self::LeftUpperArm | Self::RightUpperArm => &["upperarm", "uparm", "arm"],
            Self::LeftLowerArm | Self::RightLowerArm => &["lowerarm", "forearm", "elbow"],
            Self::LeftHand | Self::RightHand => &["hand", "wrist", "fist"],
            Self::LeftUpperLeg | Self::RightUpperLeg => &["upperleg", "upleg", "thigh"],
            Self::LeftLowerLeg | Self::RightLowerLeg => {
                &["lowerleg", "calf", "shin", "knee", "leg"]
            }
            Self::LeftFoot | Self::RightFoot => &["foot", "ankle"],
            Self::LeftToes | Self::RightToes => &["toes", "toe", "toebase", "ball"],
            Self::Spine | Self::Chest | Self::UpperChest => &[],
        }
    }

    /// How well a normalised joint name spells this bone: `Some(rank)`, 0 best.
    pub(crate) fn rank(self, name: &Normalized) -> Option<usize> {
        if name.side != self.side() {
            return None;
        }
        self.spellings().iter().position(|s| *s == name.key)
    }
}

impl std::fmt::Display for Bone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A joint name reduced to a side and a key: `mixamorig:LeftUpLeg` → (left, "upleg"),
/// `upperarm_l` → (left, "upperarm"), `Bip01 R Calf` → (right, "calf"),
/// `J_Bip_C_Hips` → (centre, "hips"), `Foot.L` → (left, "foot"), `spine_02` → (centre,
/// "spine").
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Normalized {
    pub(crate) side: Side,
    pub(crate) key: String,
}

/// Tokens that name a rig or a namespace, not a body part.
const NOISE: [&str; 7] = ["mixamorig", "bip", "j", "def", "org", "c", "b"];

pub(crate) fn normalize(name: &str) -> Normalized {
    // A namespace (`mixamorig:`, `Armature|`) ends at the last ':' or '|'.
    let name = name.rsplit([':', '|']).next().unwrap_or(name);
    let mut tokens: Vec<String> = Vec::new();
    let mut current = String::new();
    let mut prev: Option<char> = None;
    for c in name.chars() {
        let boundary = match prev {
            None => false,
            Some(p) => {
                !c.is_alphanumeric()
                    || (c.is_uppercase() && p.is_lowercase())
                    || (c.is_ascii_digit() != p.is_ascii_digit() && p.is_alphanumeric())
            }
        };
        if boundary && !current.is_empty() {
            tokens.push(std::mem::take(&mut current));
        }
        if c.is_alphanumeric() {
            current.extend(c.to_lowercase());
        }
        prev = Some(c);
    }
    if !current.is_empty() {
        tokens.push(current);
    }
    let mut side = Side::Centre;
    let mut key = String::new();
    for t in &tokens {
        match t.as_str() {
            "l" | "left" if side == Side::Centre => side = Side::Left,
            "r" | "right" if side == Side::Centre => side = Side::Right,
            t if t.chars().all(|c| c.is_ascii_digit()) => {}
            t if NOISE.contains(&t) && key.is_empty() => {}
            t => key.push_str(t),
        }
    }
    // All-lowercase joined spellings: `leftupleg`.
    if side == Side::Centre {
        for (prefix, s) in [("left", Side::Left), ("right", Side::Right)] {
            if let Some(rest) = key.strip_prefix(prefix)
                && !rest.is_empty()
            {
                side = s;
                key = rest.to_owned();
                break;
            }
        }
    }
    Normalized { side, key }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn n(name: &str) -> (Side, String) {
        let x = normalize(name);
        (x.side, x.key)
    }

    #[test]
    fn conventions_normalize() {
        use Side::{Centre, Left, Right};
        let cases = [
            ("mixamorig:LeftUpLeg", Left, "upleg"),
            ("mixamorig:Hips", Centre, "hips"),
            ("mixamorig:Spine2", Centre, "spine"),
            ("upperarm_l", Left, "upperarm"),
            ("thigh_r", Right, "thigh"),
            ("pelvis", Centre, "pelvis"),
            ("spine_02", Centre, "spine"),
            ("Bip01 R Calf", Right, "calf"),
            ("J_Bip_C_Hips", Centre, "hips"),
            ("J_Bip_L_UpperArm", Left, "upperarm"),
            ("Foot.L", Left, "foot"),
            ("UpperArm.R", Right, "upperarm"),
            ("LeftForeArm", Left, "forearm"),
            ("leftupleg", Left, "upleg"),
            ("RightToeBase", Right, "toebase"),
            ("LowerLeg.L_end", Left, "lowerlegend"),
            ("mixamorig:LeftHandIndex1", Left, "handindex"),
        ];
        for (name, side, key) in cases {
            assert_eq!(n(name), (side, key.to_owned()), "{name}");
        }
    }

    #[test]
    fn names_round_trip() {
        for b in Bone::ALL {
            assert_eq!(Bone::from_name(b.name()), Some(b));
            assert_eq!(Bone::ALL[b.index()], b);
            if let Some(p) = b.parent() {
                assert!(p.index() < b.index(), "{b}: parent {p} comes first");
            }
        }
        assert_eq!(Bone::from_name("LeftArm"), None);
    }
}
