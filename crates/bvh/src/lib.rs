//! BVH (Biovision hierarchy) motion-capture import into puppetry's own types: a
//! [`Skeleton`] and a [`Clip`], packed as a mesh-less [`puppetry_gltf::Asset`] so every
//! front end opens a `.bvh` exactly like a `.glb`.
//!
//! ```text
//!  .bvh ──read_limited(MAX_BVH_FILE)──▶ Lexer (tokens + lines)
//!        HIERARCHY  ROOT/JOINT/End Site { OFFSET, CHANNELS }  ──▶ joints, pre-order
//!        MOTION     Frames: N, Frame Time: dt, N lines of values ──▶ per-joint tracks
//!                                  │
//!                                  ▼
//!        Motion { Skeleton (rest: OFFSET, identity rotation), Clip (linear keys at i·dt) }
//!                                  │ into_asset
//!                                  ▼
//!        Asset { skeleton, clips: [clip], node i = joint i, no meshes, no skins }
//! ```
//!
//! Conventions, as most exporters write them:
//! - **Units**: offsets and positions are multiplied by [`BvhOptions::scale`], metres per
//!   file unit, [`DEFAULT_SCALE`] = 0.01 (files are usually in centimetres). Axes are taken
//!   as they are: BVH is +Y up and right-handed, like glTF.
//! - **Rotations**: degrees; the rotation channels compose in the order they are listed,
//!   each about the joint's local axis (`CHANNELS 3 Zrotation Xrotation Yrotation` is
//!   `R = Rz · Rx · Ry`, applied to column vectors).
//! - **Positions**: a joint with position channels takes its local translation from them;
//!   an axis without a channel keeps the `OFFSET` value. Others translate by `OFFSET`.
//! - **Channel order in a frame**: the joints' pre-order (the order `ROOT`/`JOINT` appear),
//!   then each joint's `CHANNELS` list. `OFFSET` and `CHANNELS` may come in either order
//!   and before or after child joints.
//! - **End Site**: a leaf joint named `PARENT_end` at its `OFFSET`, so the last bone is
//!   drawn.
//! - **Clip**: one clip named after the file's stem, a key per frame at `i · Frame Time`,
//!   linear (rotations slerp); `Frames: 0` gives no clip.
//!
//! Every file is hostile: the size is capped before reading, joint count, depth, name
//! length, channels per joint, frames and `frames × channels` are checked before anything
//! is allocated (the product also against the bytes left in the file), every number must
//! be finite, and every error is a [`BvhError`] naming the file and line.
#![warn(missing_docs)]

mod error;
mod lexer;

pub use error::{BvhError, BvhErrorKind};

use glam::{DQuat, DVec3, Quat, Vec3};
use lexer::{Lexer, Token};
use puppetry_anim::{Clip, Interpolation, Track};
use puppetry_gltf::{Asset, MAX_TRANSFORM_MAGNITUDE, SceneInfo};
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};
use std::path::Path;

/// Most joints in a file, End Sites included.
pub const MAX_JOINTS: usize = 4096;
/// Deepest nesting of joints (a root is depth 0).
pub const MAX_DEPTH: usize = 256;
/// Longest joint name, bytes.
pub const MAX_NAME_BYTES: usize = 256;
/// Most channels of one joint (3 positions + 3 rotations).
pub const MAX_CHANNELS_PER_JOINT: usize = 6;
/// Most frames (`Frames:`): about 2.3 hours at 120 Hz. Keeps every key time distinct in
/// `f32` for any allowed frame time.
pub const MAX_FRAMES: u64 = 1_000_000;
/// Most motion values (`Frames × channels`): 32 Mi, 128 MiB as `f32`.
pub const MAX_MOTION_VALUES: u64 = 32 << 20;
/// Shortest `Frame Time:`, seconds (10 kHz).
pub const MIN_FRAME_TIME: f64 = 1e-4;
/// Longest `Frame Time:`, seconds.
pub const MAX_FRAME_TIME: f64 = 60.0;
/// Metres per file unit unless told otherwise: centimetres.
pub const DEFAULT_SCALE: f32 = 0.01;
/// Smallest [`BvhOptions::scale`].
pub const MIN_SCALE: f32 = 1e-6;
/// Largest [`BvhOptions::scale`].
pub const MAX_SCALE: f32 = 1e6;

/// How to read a BVH file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhOptions {
    /// Metres per file unit, [`MIN_SCALE`]..=[`MAX_SCALE`]; default [`DEFAULT_SCALE`]
    /// (centimetres). Use 1 for a file in metres, 0.0254 for inches.
    pub scale: f32,
}

impl Default for BvhOptions {
    fn default() -> Self {
        Self {
            scale: DEFAULT_SCALE,
        }
    }
}

/// One channel of a joint: a position (file units) or a rotation (degrees) about a local
/// axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Translation along X.
    Xposition,
    /// Translation along Y.
    Yposition,
    /// Translation along Z.
    Zposition,
    /// Rotation about X, degrees.
    Xrotation,
    /// Rotation about Y, degrees.
    Yrotation,
    /// Rotation about Z, degrees.
    Zrotation,
}

impl Channel {
    const ALL: [Self; 6] = [
        Self::Xposition,
        Self::Yposition,
        Self::Zposition,
        Self::Xrotation,
        Self::Yrotation,
        Self::Zrotation,
    ];

    /// The BVH spelling.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Xposition => "Xposition",
            Self::Yposition => "Yposition",
            Self::Zposition => "Zposition",
            Self::Xrotation => "Xrotation",
            Self::Yrotation => "Yrotation",
            Self::Zrotation => "Zrotation",
        }
    }

    /// 0, 1 or 2 for X, Y or Z.
    #[must_use]
    pub const fn axis(self) -> usize {
        match self {
            Self::Xposition | Self::Xrotation => 0,
            Self::Yposition | Self::Yrotation => 1,
            Self::Zposition | Self::Zrotation => 2,
        }
    }

    /// Whether it is a rotation channel.
    #[must_use]
    pub const fn is_rotation(self) -> bool {
        matches!(self, Self::Xrotation | Self::Yrotation | Self::Zrotation)
    }

    fn parse(text: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(text))
    }
}

/// An imported BVH file: the skeleton, each joint's channels and the clip.
#[derive(Clone, Debug)]
pub struct Motion {
    /// The hierarchy; rest pose = `OFFSET` (scaled), identity rotation.
    pub skeleton: Skeleton,
    /// Channels of each skeleton joint, in file order (empty for End Sites).
    pub channels: Vec<Vec<Channel>>,
    /// The motion, one linear key per frame; `None` for `Frames: 0`.
    pub clip: Option<Clip>,
    /// `Frame Time:`, seconds.
    pub frame_time: f32,
    /// `Frames:`.
    pub frames: usize,
}

impl Motion {
    /// The motion as a mesh-less asset: node `i` is joint `i`, one scene with the roots,
    /// the clip (if any) as clip 0.
    #[must_use]
    pub fn into_asset(self, source: &Path) -> Asset {
        let n = self.skeleton.len();
        let roots = (0..n)
            .filter(|&j| self.skeleton.parents()[j].is_none())
            .collect();
        Asset {
            source: source.to_path_buf(),
            scene: 0,
            scenes: vec![SceneInfo {
                name: String::new(),
                roots,
            }],
            node_of_joint: (0..n).collect(),
            joint_of_node: (0..n).map(|j| Some(JointIndex(j as u32))).collect(),
            node_names: self.skeleton.names().to_vec(),
            skeleton: self.skeleton,
            clips: self.clip.into_iter().collect(),
            ..Asset::default()
        }
    }
}

/// Reads a BVH file (at most [`puppetry_io::MAX_BVH_FILE`] bytes) into a mesh-less asset.
///
/// # Errors
/// The file cannot be read, is too big, or is not valid BVH within the limits.
pub fn import(path: &Path, options: &BvhOptions) -> Result<Asset, BvhError> {
    let bytes =
        puppetry_io::read_limited(path, puppetry_io::MAX_BVH_FILE).map_err(|e| BvhError {
            file: path.to_path_buf(),
            line: None,
            kind: BvhErrorKind::Read(e),
        })?;
    import_slice(&bytes, path, options)
}

/// Imports BVH bytes; `source` names them in errors and becomes [`Asset::source`] (its stem
/// names the clip).
///
/// # Errors
/// As [`parse`], and bytes that are not UTF-8.
pub fn import_slice(bytes: &[u8], source: &Path, options: &BvhOptions) -> Result<Asset, BvhError> {
    let text = std::str::from_utf8(bytes).map_err(|e| BvhError {
        file: source.to_path_buf(),
        line: Some(
            1 + bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count(),
        ),
        kind: BvhErrorKind::NotText,
    })?;
    Ok(parse(text, source, options)?.into_asset(source))
}

/// Parses BVH text.
///
/// # Errors
/// A bad scale, or text that is not BVH within the limits (see the module doc), with the
/// line.
pub fn parse(text: &str, source: &Path, options: &BvhOptions) -> Result<Motion, BvhError> {
    let mut p = Parser {
        lexer: Lexer::new(text),
        file: source,
        scale: f64::from(options.scale),
    };
    if !(MIN_SCALE..=MAX_SCALE).contains(&options.scale) {
        return Err(p.error_at(
            None,
            BvhErrorKind::BadScale {
                scale: options.scale,
                min: MIN_SCALE,
                max: MAX_SCALE,
            },
        ));
    }
    let joints = p.hierarchy()?;
    let raw = RawSkeleton {
        joints: joints
            .iter()
            .map(|j| RawJoint {
                name: j.name.clone(),
                parent: j.parent,
                rest: Transform {
                    translation: j.offset.as_vec3(),
                    ..Transform::IDENTITY
                },
            })
            .collect(),
    };
    // Pre-order with parents first: `build` keeps this order, and cannot fail on it.
    let (skeleton, raw_to_joint) = Skeleton::build(&raw).map_err(|e| {
        p.error_at(
            None,
            BvhErrorKind::Expected {
                expected: "a tree of joints",
                found: e.to_string(),
            },
        )
    })?;
    let (frames, frame_time, clip) = p.motion(&joints, &raw_to_joint, source)?;
    let mut channels = vec![Vec::new(); joints.len()];
    for (i, j) in joints.into_iter().enumerate() {
        channels[raw_to_joint[i].get()] = j.channels.unwrap_or_default();
    }
    Ok(Motion {
        skeleton,
        channels,
        clip,
        frame_time,
        frames,
    })
}

/// A joint as declared.
struct RawBvhJoint {
    name: String,
    parent: Option<usize>,
    line: usize,
    /// Metres (scaled).
    offset: DVec3,
    has_offset: bool,
    channels: Option<Vec<Channel>>,
}

struct Parser<'a> {
    lexer: Lexer<'a>,
    file: &'a Path,
    scale: f64,
}

fn is(token: Token<'_>, keyword: &str) -> bool {
    token.text.eq_ignore_ascii_case(keyword)
}

impl<'a> Parser<'a> {
    fn error_at(&self, line: Option<usize>, kind: BvhErrorKind) -> BvhError {
        BvhError {
            file: self.file.to_path_buf(),
            line,
            kind,
        }
    }

    fn error(&self, line: usize, kind: BvhErrorKind) -> BvhError {
        self.error_at(Some(line), kind)
    }

    fn next(&mut self, expected: &'static str) -> Result<Token<'a>, BvhError> {
        self.lexer
            .next_token()
            .ok_or_else(|| self.error(self.lexer.line(), BvhErrorKind::UnexpectedEnd { expected }))
    }

    fn expect(&mut self, keyword: &'static str) -> Result<Token<'a>, BvhError> {
        let t = self.next(keyword)?;
        if is(t, keyword) {
            Ok(t)
        } else {
            Err(self.error(
                t.line,
                BvhErrorKind::Expected {
                    expected: keyword,
                    found: t.text.into(),
                },
            ))
        }
    }

    /// A finite number that fits `f32`.
    fn number(&self, t: Token<'_>, what: &'static str) -> Result<f64, BvhError> {
        let v: f64 = t.text.parse().map_err(|_| {
            self.error(
                t.line,
                BvhErrorKind::BadNumber {
                    what,
                    found: t.text.into(),
                },
            )
        })?;
        if v.is_finite() && v.abs() <= f64::from(f32::MAX) {
            Ok(v)
        } else {
            Err(self.error(
                t.line,
                BvhErrorKind::NotFinite {
                    what,
                    found: t.text.into(),
                },
            ))
        }
    }

    /// A length in file units, scaled to metres and checked against the FK limit.
    fn length(&self, t: Token<'_>, what: &'static str) -> Result<f64, BvhError> {
        let v = self.number(t, what)? * self.scale;
        if v.abs() > f64::from(MAX_TRANSFORM_MAGNITUDE) {
            return Err(self.error(
                t.line,
                BvhErrorKind::TooFar {
                    what,
                    value: v as f32,
                    max: MAX_TRANSFORM_MAGNITUDE,
                },
            ));
        }
        Ok(v)
    }

    fn count(&mut self, what: &'static str) -> Result<(Token<'a>, u64), BvhError> {
        let t = self.next(what)?;
        let n = t.text.parse::<u64>().map_err(|_| {
            self.error(
                t.line,
                BvhErrorKind::BadNumber {
                    what,
                    found: t.text.into(),
                },
            )
        })?;
        Ok((t, n))
    }

    /// `HIERARCHY` up to and including `MOTION`: the joints in pre-order.
    fn hierarchy(&mut self) -> Result<Vec<RawBvhJoint>, BvhError> {
        self.expect("HIERARCHY")?;
        let mut joints: Vec<RawBvhJoint> = Vec::new();
        let mut open: Vec<usize> = Vec::new();
        loop {
            let Some(&top) = open.last() else {
                let t = self.next("ROOT or MOTION")?;
                if is(t, "ROOT") {
                    self.open_joint(t, None, &mut joints, &mut open)?;
                    continue;
                }
                if is(t, "MOTION") && !joints.is_empty() {
                    return Ok(joints);
                }
                let expected = if joints.is_empty() {
                    "ROOT"
                } else {
                    "ROOT or MOTION"
                };
                return Err(self.error(
                    t.line,
                    BvhErrorKind::Expected {
                        expected,
                        found: t.text.into(),
                    },
                ));
            };
            let t = self.next("OFFSET, CHANNELS, JOINT, End Site or }")?;
            if is(t, "OFFSET") {
                if joints[top].has_offset {
                    return Err(self.error(
                        t.line,
                        BvhErrorKind::Duplicate {
                            keyword: "OFFSET",
                            joint: joints[top].name.clone(),
                        },
                    ));
                }
                joints[top].offset = self.offset()?;
                joints[top].has_offset = true;
            } else if is(t, "CHANNELS") {
                if joints[top].channels.is_some() {
                    return Err(self.error(
                        t.line,
                        BvhErrorKind::Duplicate {
                            keyword: "CHANNELS",
                            joint: joints[top].name.clone(),
                        },
                    ));
                }
                joints[top].channels = Some(self.channels(&joints[top].name)?);
            } else if is(t, "JOINT") {
                self.open_joint(t, Some(top), &mut joints, &mut open)?;
            } else if is(t, "End") {
                self.end_site(t, top, &mut joints, open.len())?;
            } else if t.text == "}" {
                open.pop();
                if !joints[top].has_offset {
                    return Err(self.error(
                        joints[top].line,
                        BvhErrorKind::MissingOffset {
                            joint: joints[top].name.clone(),
                        },
                    ));
                }
            } else {
                return Err(self.error(
                    t.line,
                    BvhErrorKind::Expected {
                        expected: "OFFSET, CHANNELS, JOINT, End Site or }",
                        found: t.text.into(),
                    },
                ));
            }
        }
    }

    fn check_room(&self, line: usize, joints: usize, depth: usize) -> Result<(), BvhError> {
        if joints >= MAX_JOINTS {
            return Err(self.error(line, BvhErrorKind::TooManyJoints { max: MAX_JOINTS }));
        }
        if depth > MAX_DEPTH {
            return Err(self.error(line, BvhErrorKind::TooDeep { max: MAX_DEPTH }));
        }
        Ok(())
    }

    /// `ROOT`/`JOINT` NAME `{`: the name is the rest of the keyword's line (names with
    /// spaces exist), up to a `{`.
    fn open_joint(
        &mut self,
        keyword: Token<'a>,
        parent: Option<usize>,
        joints: &mut Vec<RawBvhJoint>,
        open: &mut Vec<usize>,
    ) -> Result<(), BvhError> {
        self.check_room(keyword.line, joints.len(), open.len())?;
        let mut name = String::new();
        while let Some(t) = self.lexer.peek()
            && t.line == keyword.line
            && t.text != "{"
        {
            self.lexer.next_token();
            if !name.is_empty() {
                name.push(' ');
            }
            name.push_str(t.text);
            if name.len() > MAX_NAME_BYTES {
                break;
            }
        }
        if name.is_empty() || name.len() > MAX_NAME_BYTES {
            return Err(self.error(
                keyword.line,
                BvhErrorKind::BadName {
                    bytes: name.len(),
                    max: MAX_NAME_BYTES,
                },
            ));
        }
        self.expect("{")?;
        open.push(joints.len());
        joints.push(RawBvhJoint {
            name,
            parent,
            line: keyword.line,
            offset: DVec3::ZERO,
            has_offset: false,
            channels: None,
        });
        Ok(())
    }

    /// `End Site { OFFSET x y z }`: a leaf named after its parent.
    fn end_site(
        &mut self,
        keyword: Token<'a>,
        parent: usize,
        joints: &mut Vec<RawBvhJoint>,
        depth: usize,
    ) -> Result<(), BvhError> {
        self.expect("Site")?;
        self.check_room(keyword.line, joints.len(), depth)?;
        self.expect("{")?;
        self.expect("OFFSET")?;
        let offset = self.offset()?;
        self.expect("}")?;
        let name = format!("{}_end", joints[parent].name);
        joints.push(RawBvhJoint {
            name,
            parent: Some(parent),
            line: keyword.line,
            offset,
            has_offset: true,
            channels: None,
        });
        Ok(())
    }

    fn offset(&mut self) -> Result<DVec3, BvhError> {
        let mut v = [0.0; 3];
        for c in &mut v {
            let t = self.next("an OFFSET number")?;
            *c = self.length(t, "OFFSET")?;
        }
        Ok(DVec3::from_array(v))
    }

    fn channels(&mut self, joint: &str) -> Result<Vec<Channel>, BvhError> {
        let (t, count) = self.count("the CHANNELS count")?;
        if count > MAX_CHANNELS_PER_JOINT as u64 {
            return Err(self.error(
                t.line,
                BvhErrorKind::TooManyChannels {
                    count,
                    max: MAX_CHANNELS_PER_JOINT,
                },
            ));
        }
        let mut out: Vec<Channel> = Vec::with_capacity(count as usize);
        for _ in 0..count {
            let t = self.next("a channel name")?;
            let c = Channel::parse(t.text).ok_or_else(|| {
                self.error(
                    t.line,
                    BvhErrorKind::UnknownChannel {
                        found: t.text.into(),
                    },
                )
            })?;
            if out.contains(&c) {
                return Err(self.error(
                    t.line,
                    BvhErrorKind::DuplicateChannel {
                        name: c.name(),
                        joint: joint.into(),
                    },
                ));
            }
            out.push(c);
        }
        Ok(out)
    }

    /// `Frames:`, `Frame Time:` and the frame lines, into a clip.
    fn motion(
        &mut self,
        joints: &[RawBvhJoint],
        raw_to_joint: &[JointIndex],
        source: &Path,
    ) -> Result<(usize, f32, Option<Clip>), BvhError> {
        self.expect("Frames:")?;
        let (t, frames) = self.count("the Frames: count")?;
        if frames > MAX_FRAMES {
            return Err(self.error(
                t.line,
                BvhErrorKind::TooManyFrames {
                    frames,
                    max: MAX_FRAMES,
                },
            ));
        }
        let width: usize = joints
            .iter()
            .map(|j| j.channels.as_ref().map_or(0, Vec::len))
            .sum();
        let values = frames.saturating_mul(width as u64);
        // Each value takes a character and a separator: a claim the rest of the file cannot
        // back is refused before anything is sized by it.
        let room = (self.lexer.remaining_bytes() as u64).div_ceil(2);
        let refuse = |reason, max| BvhErrorKind::TooMuchMotion {
            frames,
            channels: width,
            values,
            reason,
            max,
        };
        if values > MAX_MOTION_VALUES {
            return Err(self.error(t.line, refuse("that is too many", MAX_MOTION_VALUES)));
        }
        if values > room {
            return Err(self.error(
                t.line,
                refuse("the rest of the file is too short to hold them", room),
            ));
        }
        self.expect("Frame")?;
        self.expect("Time:")?;
        let t = self.next("the Frame Time: seconds")?;
        let frame_time = self.number(t, "Frame Time:")?;
        if !(MIN_FRAME_TIME..=MAX_FRAME_TIME).contains(&frame_time) {
            return Err(self.error(
                t.line,
                BvhErrorKind::BadFrameTime {
                    seconds: frame_time,
                    min: MIN_FRAME_TIME,
                    max: MAX_FRAME_TIME,
                },
            ));
        }
        let frames = frames as usize;
        let mut tracks = TrackBuilder::new(joints, raw_to_joint, frames, frame_time);
        let mut row = vec![0.0f64; width];
        for frame in 0..frames {
            if width > 0 {
                self.frame_line(frame as u64, frames as u64, joints, &mut row)?;
            }
            tracks.push(&row);
        }
        if let Some(t) = self.lexer.next_token() {
            return Err(self.error(
                t.line,
                BvhErrorKind::ExtraFrames {
                    frames: frames as u64,
                },
            ));
        }
        let name = source
            .file_stem()
            .map_or_else(|| "motion".into(), |s| s.to_string_lossy().into_owned());
        let clip = (frames > 0).then(|| tracks.into_clip(name, frames, frame_time));
        Ok((frames, frame_time as f32, clip))
    }

    /// One frame: exactly `row.len()` values, all on one line.
    fn frame_line(
        &mut self,
        frame: u64,
        frames: u64,
        joints: &[RawBvhJoint],
        row: &mut [f64],
    ) -> Result<(), BvhError> {
        let first = self.lexer.peek().ok_or_else(|| {
            self.error(
                self.lexer.line(),
                BvhErrorKind::MissingFrames {
                    found: frame,
                    frames,
                },
            )
        })?;
        let line = first.line;
        let expected = row.len();
        let wrong_length = |found| BvhErrorKind::FrameLength {
            frame,
            found,
            expected,
        };
        let mut k = 0;
        for joint in joints {
            for &c in joint.channels.as_deref().unwrap_or_default() {
                let t = match self.lexer.peek() {
                    Some(t) if t.line == line => t,
                    _ => return Err(self.error(line, wrong_length(k))),
                };
                self.lexer.next_token();
                row[k] = if c.is_rotation() {
                    self.number(t, "a rotation, degrees")?
                } else {
                    self.length(t, "a position")?
                };
                k += 1;
            }
        }
        let mut extra = 0;
        while self.lexer.peek().is_some_and(|t| t.line == line) {
            self.lexer.next_token();
            extra += 1;
        }
        if extra > 0 {
            return Err(self.error(line, wrong_length(k + extra)));
        }
        Ok(())
    }
}

/// Key values per animated joint, filled frame by frame.
struct TrackBuilder {
    /// The joints with channels, in row order.
    joints: Vec<JointTracks>,
    times: Vec<f32>,
}

struct JointTracks {
    joint: JointIndex,
    first: usize,
    channels: Vec<Channel>,
    offset: DVec3,
    translations: Option<Vec<Vec3>>,
    rotations: Option<Vec<Quat>>,
}

impl TrackBuilder {
    fn new(
        joints: &[RawBvhJoint],
        raw_to_joint: &[JointIndex],
        frames: usize,
        frame_time: f64,
    ) -> Self {
        let mut first = 0;
        let mut out = Vec::new();
        for (i, j) in joints.iter().enumerate() {
            let channels = j.channels.clone().unwrap_or_default();
            if channels.is_empty() {
                continue;
            }
            let has_position = channels.iter().any(|c| !c.is_rotation());
            let has_rotation = channels.iter().any(|c| c.is_rotation());
            out.push(JointTracks {
                joint: raw_to_joint[i],
                first,
                offset: j.offset,
                translations: has_position.then(|| Vec::with_capacity(frames)),
                rotations: has_rotation.then(|| Vec::with_capacity(frames)),
                channels,
            });
            first += out.last().map_or(0, |t| t.channels.len());
        }
        Self {
            joints: out,
            // Frames ≤ MAX_FRAMES and frame time ≥ MIN_FRAME_TIME keep these strictly
            // increasing in f32.
            times: (0..frames)
                .map(|i| (i as f64 * frame_time) as f32)
                .collect(),
        }
    }

    /// Adds frame `frame` from its row of values (rotations in degrees, positions already
    /// in metres).
    fn push(&mut self, row: &[f64]) {
        for jt in &mut self.joints {
            let values = &row[jt.first..jt.first + jt.channels.len()];
            let mut translation = jt.offset;
            let mut rotation = DQuat::IDENTITY;
            for (&c, &v) in jt.channels.iter().zip(values) {
                if c.is_rotation() {
                    let axis = DVec3::AXES[c.axis()];
                    rotation *= DQuat::from_axis_angle(axis, v.to_radians());
                } else {
                    translation[c.axis()] = v;
                }
            }
            if let Some(t) = &mut jt.translations {
                t.push(translation.as_vec3());
            }
            if let Some(r) = &mut jt.rotations {
                r.push(rotation.normalize().as_quat());
            }
        }
    }

    fn into_clip(self, name: String, frames: usize, frame_time: f64) -> Clip {
        let mut clip = Clip {
            name,
            duration: ((frames.saturating_sub(1)) as f64 * frame_time) as f32,
            translations: Vec::new(),
            rotations: Vec::new(),
            scales: Vec::new(),
            weights: Vec::new(),
        };
        for jt in self.joints {
            if let Some(values) = jt.translations {
                clip.translations.push(Track {
                    joint: jt.joint,
                    interpolation: Interpolation::Linear,
                    times: self.times.clone(),
                    values,
                });
            }
            if let Some(values) = jt.rotations {
                clip.rotations.push(Track {
                    joint: jt.joint,
                    interpolation: Interpolation::Linear,
                    times: self.times.clone(),
                    values,
                });
            }
        }
        clip
    }
}
