//! What a rule reports: a [`Finding`] with a stable [`Code`], its fixed [`Severity`], the
//! part of the file it concerns ([`Subject`]) and a one-line message.

use std::fmt;

/// How bad a finding is. `puppetry check` exits 1 when any finding is an [`Severity::Error`]
/// (or, with `--strict`, when there is any finding at all).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The character deforms or animates wrongly (or not at all) in some viewer.
    Error,
    /// Works here, but breaks in other viewers or other skinning methods, or looks like a
    /// mistake.
    Warning,
    /// Worth knowing; harmless to the deformation.
    Info,
}

impl Severity {
    /// `error`, `warning` or `info`.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Error => "error",
            Self::Warning => "warning",
            Self::Info => "info",
        }
    }

    /// The SARIF 2.1.0 `level`: `error`, `warning` or `note`.
    #[must_use]
    pub const fn sarif_level(self) -> &'static str {
        match self {
            Self::Error => "error",
            Self::Warning => "warning",
            Self::Info => "note",
        }
    }
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Declares [`Code`] with its kebab-case name, severity and one-line description.
macro_rules! codes {
    ($($(#[$doc:meta])* $variant:ident = $name:literal, $severity:ident, $what:literal;)*) => {
        /// What a finding is about. [`Code::as_str`] is the stable code used in every output
        /// format (documented in `docs/check.md`); each code has one fixed severity.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub enum Code {
            $($(#[$doc])* $variant,)*
        }

        impl Code {
            /// Every code, in the order of `docs/check.md`.
            pub const ALL: &'static [Code] = &[$(Code::$variant,)*];

            /// The stable kebab-case code, e.g. `"weights-not-normalized"`.
            #[must_use]
            pub const fn as_str(self) -> &'static str {
                match self { $(Self::$variant => $name,)* }
            }

            /// The code's severity (fixed per code).
            #[must_use]
            pub const fn severity(self) -> Severity {
                match self { $(Self::$variant => Severity::$severity,)* }
            }

            /// One line on what the rule checks (SARIF's `shortDescription`).
            #[must_use]
            pub const fn description(self) -> &'static str {
                match self { $(Self::$variant => $what,)* }
            }
        }
    };
}

codes! {
    /// A vertex's weights do not sum to 1 within [`crate::WEIGHT_SUM_TOLERANCE`].
    WeightsNotNormalized = "weights-not-normalized", Error,
        "a vertex's skin weights do not sum to 1 (within 1e-3)";
    /// A skin weight is negative.
    NegativeWeight = "negative-weight", Error, "a skin weight is negative";
    /// A non-zero weight names a joint index past the skin's joint count.
    JointOutsideSkin = "joint-outside-skin", Error,
        "a non-zero weight points at a joint index the skin does not have";
    /// Every weight of a vertex is zero: skinning sends it to the origin.
    VertexWithoutInfluence = "vertex-without-influence", Error,
        "a skinned vertex has no non-zero weight (it collapses to the origin)";
    /// A vertex has non-zero weights past the first four (`JOINTS_1`/`WEIGHTS_1`...).
    MoreThanFourInfluences = "more-than-four-influences", Warning,
        "a vertex has more than four influences (three.js and Bevy use the first four only)";
    /// A skin joint carries no weight on any vertex drawn with the skin.
    JointUnused = "joint-unused", Info, "skin joints that no vertex is weighted to";
    /// An inverse bind matrix is singular (or nearly).
    InverseBindSingular = "inverse-bind-singular", Error,
        "an inverse bind matrix is singular";
    /// World × inverse bind at the rest pose is not the identity: the mesh is not in its
    /// bind shape before any animation.
    InverseBindMismatch = "inverse-bind-mismatch", Warning,
        "inverse bind matrices disagree with the joints' rest pose (the mesh jumps at frame 0)";
    /// A joint's rest or keyed scale is not uniform.
    JointScaleNonUniform = "joint-scale-non-uniform", Warning,
        "a joint has non-uniform scale (dual-quaternion skinning cannot carry it)";
    /// A joint's rest or keyed scale has a negative component.
    JointScaleNegative = "joint-scale-negative", Warning,
        "a joint has negative scale (a mirror: dual quaternions and normals break)";
    /// No joint of the skin is an ancestor of all its other joints.
    SkinNoCommonRoot = "skin-no-common-root", Warning,
        "a skin's joints have no common root joint";
    /// The skin's `skeleton` is not the joints' closest common root (or above it).
    SkinSkeletonNotRoot = "skin-skeleton-not-root", Warning,
        "a skin's skeleton property is not the common root of its joints";
    /// A rotation key's quaternion is not of unit length.
    RotationKeyNotUnit = "rotation-key-not-unit", Warning,
        "rotation keys are not unit quaternions (within 1e-3)";
    /// Key times that do not strictly increase.
    KeyTimesNotIncreasing = "key-times-not-increasing", Error,
        "animation key times do not strictly increase";
    /// A clip animates translation, rotation or scale of a node that no skin has as a joint.
    ClipAnimatesNonJoint = "clip-animates-non-joint", Warning,
        "a clip animates a node outside every skin's joints";
    /// A morph target's weight is zero everywhere: defaults, nodes and every clip.
    MorphTargetNeverWeighted = "morph-target-never-weighted", Info,
        "a morph target is never given a non-zero weight";
    /// A clip's keys take a joint past the limits of the rig file (`--rig`).
    RigLimitViolated = "rig-limit-violated", Warning,
        "a clip's keys take a joint outside the rig file's limits";
    /// The importer repaired, dropped or ignored something (one of its warning codes, which
    /// `puppetry info` and every command print on stderr too).
    ImportWarning = "import-warning", Warning,
        "the importer repaired or ignored something the glTF spec forbids or leaves undefined";
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The part of the file a finding concerns; glTF indices throughout (every field that does
/// not apply is `None`).
#[derive(Clone, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Subject {
    /// A node (glTF index).
    pub node: Option<usize>,
    /// A mesh.
    pub mesh: Option<usize>,
    /// A primitive of [`Subject::mesh`].
    pub primitive: Option<usize>,
    /// A skin.
    pub skin: Option<usize>,
    /// An animation.
    pub animation: Option<usize>,
    /// The accessor holding the offending values.
    pub accessor: Option<usize>,
    /// First and last offending vertex (inclusive).
    pub vertices: Option<[usize; 2]>,
    /// First and last offending key, or morph target, or skin joint slot (inclusive).
    pub items: Option<[usize; 2]>,
}

/// One problem found.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// What is wrong.
    pub code: Code,
    /// JSON pointer of the most specific property concerned (`/meshes/0/primitives/1`).
    pub pointer: String,
    /// What it concerns.
    pub subject: Subject,
    /// How many items (vertices, keys, joints, targets) are affected.
    pub count: usize,
    /// One line with the values found.
    pub message: String,
}

impl Finding {
    /// The code's severity.
    #[must_use]
    pub const fn severity(&self) -> Severity {
        self.code.severity()
    }
}

/// First and last of an ascending run of indices, and how many there were.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Span {
    pub(crate) first: usize,
    pub(crate) last: usize,
    pub(crate) count: usize,
}

impl Span {
    pub(crate) fn add(&mut self, i: usize) {
        if self.count == 0 {
            self.first = i;
        }
        self.last = i;
        self.count += 1;
    }

    pub(crate) fn range(&self) -> Option<[usize; 2]> {
        (self.count > 0).then_some([self.first, self.last])
    }
}
