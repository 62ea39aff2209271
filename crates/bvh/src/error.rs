//! The one error of BVH import: the file, the line (1-based, when there is one) and what
//! is wrong, with the values found.

use std::fmt;
use std::path::PathBuf;
use thiserror::Error;

/// Why a BVH file could not be imported.
///
/// Displays as `FILE:LINE: PROBLEM`, e.g.
/// `walk.bvh:12: CHANNELS 7: a joint has at most 6 channels`.
#[derive(Debug)]
pub struct BvhError {
    /// The file being imported.
    pub file: PathBuf,
    /// 1-based line of the problem; `None` for the file as a whole (unreadable, too big).
    pub line: Option<usize>,
    /// What is wrong.
    pub kind: BvhErrorKind,
}

impl fmt::Display for BvhError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.kind, self.line) {
            // The read error names the file already.
            (BvhErrorKind::Read(e), _) => write!(f, "{e}"),
            (kind, Some(line)) => write!(f, "{}:{line}: {kind}", self.file.display()),
            (kind, None) => write!(f, "{}: {kind}", self.file.display()),
        }
    }
}

// The kind's text is part of the message already, so no `source()`: a chain printer would
// repeat it.
impl std::error::Error for BvhError {}

/// What is wrong with a BVH file. Every variant carries the values that were found.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BvhErrorKind {
    /// The file could not be read, is not a regular file, or is larger than
    /// [`puppetry_io::MAX_BVH_FILE`].
    #[error("{0}")]
    Read(puppetry_io::ReadError),
    /// The bytes are not UTF-8 text (BVH is plain ASCII).
    #[error("not UTF-8 text (a BVH file is plain text)")]
    NotText,
    /// A keyword or value other than the grammar allows here.
    #[error("expected {expected}, found {found:?}")]
    Expected {
        /// What the grammar allows here.
        expected: &'static str,
        /// The token found.
        found: String,
    },
    /// The file ends where more is required.
    #[error("the file ends where {expected} was expected (truncated?)")]
    UnexpectedEnd {
        /// What was expected.
        expected: &'static str,
    },
    /// A token that should be a number is not one.
    #[error("{found:?} is not a number ({what})")]
    BadNumber {
        /// What the number is for.
        what: &'static str,
        /// The token found.
        found: String,
    },
    /// A number that is NaN or infinite (or overflows `f32`).
    #[error("{found:?} is not a finite number ({what}); NaN and infinities are refused")]
    NotFinite {
        /// What the number is for.
        what: &'static str,
        /// The token found.
        found: String,
    },
    /// An offset or position so large (after the unit scale) that FK would overflow.
    #[error("{what} {value} m is larger than {max} m")]
    TooFar {
        /// What the value is.
        what: &'static str,
        /// The value in metres (after the scale).
        value: f32,
        /// The limit, [`puppetry_gltf::MAX_TRANSFORM_MAGNITUDE`].
        max: f32,
    },
    /// More joints (End Sites included) than [`crate::MAX_JOINTS`].
    #[error("more than {max} joints (End Sites included)")]
    TooManyJoints {
        /// The limit.
        max: usize,
    },
    /// A joint nested deeper than [`crate::MAX_DEPTH`].
    #[error("joints nested deeper than {max} levels")]
    TooDeep {
        /// The limit.
        max: usize,
    },
    /// A joint name longer than [`crate::MAX_NAME_BYTES`], or empty.
    #[error("joint name of {bytes} bytes (1..={max} allowed)")]
    BadName {
        /// Its length.
        bytes: usize,
        /// The limit.
        max: usize,
    },
    /// A `CHANNELS` count above 6.
    #[error("CHANNELS {count}: a joint has at most {max} channels")]
    TooManyChannels {
        /// The count given.
        count: u64,
        /// The limit, [`crate::MAX_CHANNELS_PER_JOINT`].
        max: usize,
    },
    /// A channel name other than `Xposition` … `Zrotation`.
    #[error(
        "unknown channel {found:?} (use Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation)"
    )]
    UnknownChannel {
        /// The token found.
        found: String,
    },
    /// One channel listed twice for a joint.
    #[error("channel {name} is listed twice for joint {joint:?}")]
    DuplicateChannel {
        /// The channel.
        name: &'static str,
        /// The joint.
        joint: String,
    },
    /// `OFFSET` or `CHANNELS` given twice for one joint.
    #[error("{keyword} given twice for joint {joint:?}")]
    Duplicate {
        /// The keyword.
        keyword: &'static str,
        /// The joint.
        joint: String,
    },
    /// A joint (or End Site) without `OFFSET`.
    #[error("joint {joint:?} has no OFFSET")]
    MissingOffset {
        /// The joint.
        joint: String,
    },
    /// A `Frames:` count above [`crate::MAX_FRAMES`].
    #[error("Frames: {frames} is more than {max}")]
    TooManyFrames {
        /// The count given.
        frames: u64,
        /// The limit.
        max: u64,
    },
    /// `Frames × channels` above [`crate::MAX_MOTION_VALUES`], or more values than the
    /// rest of the file could hold (checked before anything is allocated).
    #[error(
        "Frames: {frames} × {channels} channels = {values} values, but {reason} (at most {max})"
    )]
    TooMuchMotion {
        /// Frames given.
        frames: u64,
        /// Channels per frame.
        channels: usize,
        /// Their product (saturating).
        values: u64,
        /// Why it is refused.
        reason: &'static str,
        /// The limit that applies.
        max: u64,
    },
    /// A `Frame Time:` outside [`crate::MIN_FRAME_TIME`]..=[`crate::MAX_FRAME_TIME`].
    #[error("Frame Time: {seconds} s is outside {min}..={max} s")]
    BadFrameTime {
        /// The value given.
        seconds: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A frame line with another number of values than the hierarchy's channels.
    #[error("frame {frame} has {found} values, but the hierarchy has {expected} channels")]
    FrameLength {
        /// 0-based frame.
        frame: u64,
        /// Values on its line.
        found: usize,
        /// Channels in the hierarchy.
        expected: usize,
    },
    /// Fewer frame lines than `Frames:` says.
    #[error("the file ends after {found} of {frames} frames (truncated?)")]
    MissingFrames {
        /// Frame lines present.
        found: u64,
        /// `Frames:` given.
        frames: u64,
    },
    /// More frame lines than `Frames:` says.
    #[error("more frame lines than Frames: {frames}")]
    ExtraFrames {
        /// `Frames:` given.
        frames: u64,
    },
    /// The unit scale (metres per BVH unit) is not a positive finite number in range.
    #[error("BVH scale {scale} (metres per file unit) is outside {min}..={max}")]
    BadScale {
        /// The scale given.
        scale: f32,
        /// Smallest allowed.
        min: f32,
        /// Largest allowed.
        max: f32,
    },
}
