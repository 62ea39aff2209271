//! Errors of import and export. An [`ImportError`] always names the file, the place in it
//! (a JSON pointer such as `/accessors/3/count`, empty for the container itself) and what
//! is wrong, with the offending values.

use std::fmt;
use std::path::PathBuf;
use thiserror::Error;

/// Why a glTF file could not be imported.
///
/// Displays as `FILE: POINTER: PROBLEM`, e.g.
/// `models/x.glb: /accessors/3: count 1000000 × stride 12 needs 12000000 bytes but bufferView 2 has 480`.
#[derive(Debug)]
pub struct ImportError {
    /// The file being imported (the `.gltf`/`.glb`, not an external buffer).
    pub file: PathBuf,
    /// JSON pointer of the offending property (RFC 6901 style, `/nodes/4/children/1`);
    /// a description like `GLB header` for the binary container; empty when not applicable.
    pub pointer: String,
    /// What is wrong.
    pub kind: ImportErrorKind,
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.pointer.is_empty() {
            write!(f, "{}: {}", self.file.display(), self.kind)
        } else {
            write!(
                f,
                "{}: {}: {}",
                self.file.display(),
                self.pointer,
                self.kind
            )
        }
    }
}

// The kind's text is part of the message already, so no `source()`: a chain printer would
// repeat it.
impl std::error::Error for ImportError {}

/// What is wrong with an imported file. Every variant carries the values that were found.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ImportErrorKind {
    /// A file (the model, an external buffer or image) could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file that could not be read.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file (the model, an external buffer or image) is not a regular file: a named pipe,
    /// a device such as `/dev/zero`, a socket or a directory. It is refused before it is
    /// opened, so it cannot block or fill memory. Point the URI at a regular file.
    #[error("{} is not a regular file ({kind})", path.display())]
    NotRegularFile {
        /// The file.
        path: PathBuf,
        /// What it is instead (`a named pipe`, `a character device`, ...).
        kind: &'static str,
    },
    /// The bytes are neither GLB (magic `glTF`) nor JSON.
    #[error(
        "not a glTF file: starts with bytes {start:02x?}, which is neither GLB magic \"glTF\" nor JSON"
    )]
    NotGltf {
        /// The first (up to 4) bytes.
        start: Vec<u8>,
    },
    /// The GLB container is malformed (header, length or chunks).
    #[error("{0}")]
    Glb(String),
    /// The JSON does not parse or does not match the glTF schema.
    #[error("invalid JSON: {0}")]
    Json(String),
    /// `asset.version` is not 2.x.
    #[error("asset version {version:?} is not supported (only 2.x)")]
    Version {
        /// The version string found.
        version: String,
    },
    /// A required extension is not supported.
    #[error(
        "required extension {name} is not supported (supported: {})",
        crate::SUPPORTED_EXTENSIONS.join(", ")
    )]
    UnsupportedExtension {
        /// The extension name.
        name: String,
    },
    /// An index points past the end of the array it indexes.
    #[error("{what} {index} does not exist (the file has {count})")]
    Index {
        /// What is indexed, e.g. `accessor`.
        what: &'static str,
        /// The index found.
        index: usize,
        /// Length of the indexed array.
        count: usize,
    },
    /// A size, offset or count does not fit the bytes really present.
    #[error("{0}")]
    Bounds(String),
    /// A NaN or infinite value where a finite one is required.
    #[error("{0} is not finite")]
    NotFinite(String),
    /// A finite value so large that the matrices composed from it (world, joint, skinning)
    /// would overflow `f32`. Transforms, inverse bind matrices and translation/scale keys
    /// must stay within [`crate::MAX_TRANSFORM_MAGNITUDE`].
    #[error(
        "{what}: value {index} ({value:e}) is larger in magnitude than {limit:e}; matrices composed from it would overflow"
    )]
    Magnitude {
        /// What holds the value (`inverseBindMatrices`, `translation`, ...).
        what: String,
        /// Index of the value in the accessor or property (components counted).
        index: usize,
        /// The value.
        value: f32,
        /// [`crate::MAX_TRANSFORM_MAGNITUDE`].
        limit: f32,
    },
    /// An external or data URI is rejected.
    #[error("URI {uri:?} rejected: {reason}")]
    Uri {
        /// The URI as written in the file (shortened when long).
        uri: String,
        /// Why it is rejected.
        reason: String,
    },
    /// The node hierarchy is not a forest (cycle, node with two parents, ...).
    #[error("{0}")]
    Hierarchy(String),
    /// An image could not be decoded.
    #[error("image cannot be decoded: {0}")]
    Image(String),
    /// Decoding would allocate more than [`crate::ImportOptions::max_decoded_bytes`].
    #[error("decoding needs {requested} bytes in all, more than the limit of {limit} bytes")]
    TooLarge {
        /// Bytes decoded so far plus this request.
        requested: u64,
        /// The limit.
        limit: u64,
    },
    /// Any other violation of the glTF spec, described with its values.
    #[error("{0}")]
    Invalid(String),
    /// A compressed buffer view (`EXT_meshopt_compression`, `KHR_meshopt_compression`)
    /// breaks the extension's rules or does not decode. Re-export the file with the tool
    /// that made it (gltfpack, glTF-Transform), or without compression.
    #[error("bufferView {view} ({extension}): {problem}")]
    Compression {
        /// The buffer view.
        view: usize,
        /// The extension's name.
        extension: &'static str,
        /// What is wrong.
        problem: crate::meshopt::MeshoptError,
    },
}

/// Why an [`crate::Asset`] could not be written as GLB.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExportError {
    /// Two attribute arrays of a primitive disagree in length.
    #[error(
        "mesh {mesh} primitive {primitive}: {attribute} has {found} entries but POSITION has {expected}"
    )]
    AttributeLength {
        /// Mesh index.
        mesh: usize,
        /// Primitive index.
        primitive: usize,
        /// Attribute name (`NORMAL`, `JOINTS`, ...).
        attribute: &'static str,
        /// Entries found.
        found: usize,
        /// Vertex count.
        expected: usize,
    },
    /// An index (joint, mesh, material, texture, image, vertex, skin) is out of range.
    #[error("{what} {index} does not exist (there are {count})")]
    Index {
        /// What is indexed.
        what: &'static str,
        /// The bad index.
        index: usize,
        /// Length of the indexed array.
        count: usize,
    },
    /// Two mesh instances sit on the same joint (glTF allows one mesh per node).
    #[error("joint {joint} draws two meshes; glTF allows one mesh per node")]
    TwoMeshesOnJoint {
        /// The joint.
        joint: usize,
    },
    /// A skin has a different number of joints and inverse bind matrices.
    #[error("skin {skin} has {joints} joints but {matrices} inverse bind matrices")]
    SkinLength {
        /// Skin index.
        skin: usize,
        /// Joint count.
        joints: usize,
        /// Matrix count.
        matrices: usize,
    },
    /// An image's pixel buffer does not match its size.
    #[error("image {image} is {width}×{height} and needs {expected} RGBA8 bytes but has {found}")]
    ImageSize {
        /// Image index.
        image: usize,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// `width * height * 4`.
        expected: usize,
        /// Bytes present.
        found: usize,
    },
    /// PNG encoding failed.
    #[error("image {image} cannot be encoded as PNG: {reason}")]
    Png {
        /// Image index.
        image: usize,
        /// The encoder's message.
        reason: String,
    },
    /// A track's key data is inconsistent.
    #[error("clip {clip} ({name:?}): {problem}")]
    Track {
        /// Clip index.
        clip: usize,
        /// Clip name.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// A NaN or infinite value (named) where glTF needs a finite one.
    #[error("{0} is not finite")]
    NotFinite(String),
    /// The binary data would exceed the 4 GiB GLB limit.
    #[error("the GLB would be {bytes} bytes, more than the format's 4 GiB")]
    TooLarge {
        /// Size needed.
        bytes: u64,
    },
}
