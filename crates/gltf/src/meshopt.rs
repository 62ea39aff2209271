//! `EXT_meshopt_compression` and `KHR_meshopt_compression`: decoding one compressed buffer
//! view with the `meshopt` crate (meshoptimizer's own decoders).
//!
//! ```text
//!  bufferView.extensions.{EXT,KHR}_meshopt_compression
//!      { buffer, byteOffset, byteLength, byteStride, count, mode, filter }
//!       │
//!  MeshoptLayout::check        the spec's rules: stride per mode and filter, count % 3
//!       │                      for TRIANGLES, COLOR only in KHR, count × byteStride fits
//!  decode(layout, bytes, max)  size checked against `max` before the one allocation
//!       ├─ ATTRIBUTES ─▶ meshopt_decodeVertexBuffer ─▶ filter in place (OCTAHEDRAL,
//!       │                                              QUATERNION, EXPONENTIAL, COLOR)
//!       ├─ TRIANGLES  ─▶ meshopt_decodeIndexBuffer
//!       └─ INDICES    ─▶ meshopt_decodeIndexSequence
//!       ▼
//!  count × byteStride bytes (little-endian), read by accessors like any other view
//! ```
//!
//! The decoders are safe for untrusted input (they check every read against the input's
//! length and report truncated or malformed streams); their preconditions on the element
//! size and count, which they only `assert`, are checked here first.

use thiserror::Error;

/// Largest `byteStride` of an `ATTRIBUTES` view (the spec's limit, and the decoder's).
pub const MAX_ATTRIBUTE_STRIDE: u64 = 256;

/// Which of the two extensions a view uses; they differ only in what they allow (KHR adds
/// the version-1 attribute stream and the `COLOR` filter).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeshoptExtension {
    /// `EXT_meshopt_compression`.
    Ext,
    /// `KHR_meshopt_compression`.
    Khr,
}

impl MeshoptExtension {
    /// The extension's name as glTF spells it.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ext => "EXT_meshopt_compression",
            Self::Khr => "KHR_meshopt_compression",
        }
    }
}

/// The bitstream of a compressed view.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeshoptMode {
    /// Vertex attributes (or any sequence of elements whose size is a multiple of 4).
    Attributes,
    /// A triangle list's indices.
    Triangles,
    /// Any other index sequence.
    Indices,
}

impl MeshoptMode {
    /// The mode as glTF spells it, `None` for an unknown one.
    #[must_use]
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "ATTRIBUTES" => Some(Self::Attributes),
            "TRIANGLES" => Some(Self::Triangles),
            "INDICES" => Some(Self::Indices),
            _ => None,
        }
    }

    /// The mode as glTF spells it.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Attributes => "ATTRIBUTES",
            Self::Triangles => "TRIANGLES",
            Self::Indices => "INDICES",
        }
    }
}

/// The transform applied to `ATTRIBUTES` data after decoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeshoptFilter {
    /// The data as decoded.
    None,
    /// Octahedral unit vectors (4 × i8 or 4 × i16) to normalized x, y, z (w kept).
    Octahedral,
    /// Three components and the index of the largest to a normalized i16 quaternion.
    Quaternion,
    /// `2^e × m` (8-bit exponent, 24-bit mantissa) to `f32`.
    Exponential,
    /// YCoCg + alpha to normalized RGBA (4 × u8 or 4 × u16); `KHR_meshopt_compression` only.
    Color,
}

impl MeshoptFilter {
    /// The filter as glTF spells it, `None` for an unknown one.
    #[must_use]
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "NONE" => Some(Self::None),
            "OCTAHEDRAL" => Some(Self::Octahedral),
            "QUATERNION" => Some(Self::Quaternion),
            "EXPONENTIAL" => Some(Self::Exponential),
            "COLOR" => Some(Self::Color),
            _ => None,
        }
    }

    /// The filter as glTF spells it.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::None => "NONE",
            Self::Octahedral => "OCTAHEDRAL",
            Self::Quaternion => "QUATERNION",
            Self::Exponential => "EXPONENTIAL",
            Self::Color => "COLOR",
        }
    }
}

/// How a compressed view decodes: its extension object, less the byte range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshoptLayout {
    /// The extension the view uses.
    pub extension: MeshoptExtension,
    /// The bitstream.
    pub mode: MeshoptMode,
    /// The filter (`NONE` unless `mode` is `ATTRIBUTES`).
    pub filter: MeshoptFilter,
    /// Number of elements, at least 1.
    pub count: u64,
    /// Bytes per element: 4..=256 and a multiple of 4 for `ATTRIBUTES`, 2 or 4 otherwise.
    pub byte_stride: u64,
}

/// Why a compressed view cannot be decoded.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeshoptError {
    /// `byteStride` is not allowed for the mode or filter.
    #[error("byteStride {stride} is not allowed for {what} (must be {allowed})")]
    Stride {
        /// The mode or filter (`ATTRIBUTES`, `OCTAHEDRAL`, ...).
        what: &'static str,
        /// The stride found.
        stride: u64,
        /// What is allowed, in words.
        allowed: &'static str,
    },
    /// `count` is 0.
    #[error("count 0 (must be at least 1)")]
    CountZero,
    /// A `TRIANGLES` view whose count is not a multiple of 3.
    #[error("TRIANGLES count {count} is not a multiple of 3")]
    CountNotTriangles {
        /// The count found.
        count: u64,
    },
    /// A filter on an index mode.
    #[error("filter {filter} is not allowed with mode {mode} (only NONE)")]
    FilterOnIndices {
        /// The filter.
        filter: &'static str,
        /// The mode.
        mode: &'static str,
    },
    /// A filter the extension does not define (`COLOR` in `EXT_meshopt_compression`).
    #[error("filter {filter} is not defined by {extension} (use KHR_meshopt_compression)")]
    FilterNotInExtension {
        /// The filter.
        filter: &'static str,
        /// The extension.
        extension: &'static str,
    },
    /// `count × byteStride` is more than the caller allows.
    #[error(
        "count {count} × byteStride {stride} = {bytes} decoded bytes, more than the {limit} allowed"
    )]
    TooLarge {
        /// The count.
        count: u64,
        /// The stride.
        stride: u64,
        /// Their product (saturated).
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// The compressed bytes are too short for the count, as the decoder's own minimum says.
    #[error(
        "{mode} data has {found} bytes, fewer than the {needed} that {count} elements need at least"
    )]
    TooShort {
        /// The mode.
        mode: &'static str,
        /// Bytes present.
        found: usize,
        /// The decoder's minimum.
        needed: u64,
        /// Elements.
        count: u64,
    },
    /// The decoder refused the data.
    #[error("{mode} data cannot be decoded: {reason} (meshoptimizer code {code})")]
    Decode {
        /// The mode.
        mode: &'static str,
        /// The decoder's result code.
        code: i32,
        /// What the code means.
        reason: &'static str,
    },
}

impl MeshoptLayout {
    /// `count × byteStride`, the decoded size in bytes (`None` past `u64`).
    #[must_use]
    pub fn decoded_len(&self) -> Option<u64> {
        self.count.checked_mul(self.byte_stride)
    }

    /// Checks the spec's rules for the extension object.
    ///
    /// # Errors
    /// The first rule broken, with the values found.
    pub fn check(&self) -> Result<(), MeshoptError> {
        let stride = self.byte_stride;
        if self.count == 0 {
            return Err(MeshoptError::CountZero);
        }
        match self.mode {
            MeshoptMode::Attributes => {
                if !(4..=MAX_ATTRIBUTE_STRIDE).contains(&stride) || !stride.is_multiple_of(4) {
                    return Err(MeshoptError::Stride {
                        what: "ATTRIBUTES",
                        stride,
                        allowed: "a multiple of 4 in 4..=256",
                    });
                }
            }
            MeshoptMode::Triangles | MeshoptMode::Indices => {
                if stride != 2 && stride != 4 {
                    return Err(MeshoptError::Stride {
                        what: self.mode.name(),
                        stride,
                        allowed: "2 or 4",
                    });
                }
                if self.filter != MeshoptFilter::None {
                    return Err(MeshoptError::FilterOnIndices {
                        filter: self.filter.name(),
                        mode: self.mode.name(),
                    });
                }
                if self.mode == MeshoptMode::Triangles && !self.count.is_multiple_of(3) {
                    return Err(MeshoptError::CountNotTriangles { count: self.count });
                }
            }
        }
        let filter_stride = match self.filter {
            MeshoptFilter::None | MeshoptFilter::Exponential => None,
            MeshoptFilter::Octahedral | MeshoptFilter::Color => Some("4 or 8"),
            MeshoptFilter::Quaternion => Some("8"),
        };
        if let Some(allowed) = filter_stride {
            let ok = match self.filter {
                MeshoptFilter::Quaternion => stride == 8,
                _ => stride == 4 || stride == 8,
            };
            if !ok {
                return Err(MeshoptError::Stride {
                    what: self.filter.name(),
                    stride,
                    allowed,
                });
            }
        }
        if self.filter == MeshoptFilter::Color && self.extension == MeshoptExtension::Ext {
            return Err(MeshoptError::FilterNotInExtension {
                filter: "COLOR",
                extension: self.extension.name(),
            });
        }
        Ok(())
    }
}

/// A decoded view: `count × byteStride` bytes, kept in 4-byte words so that the filters
/// (which work on 16- and 32-bit components) and the index decoders see aligned memory.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DecodedView {
    words: Vec<u32>,
    len: usize,
}

impl DecodedView {
    /// The decoded bytes, little-endian as in a glTF buffer.
    #[must_use]
    pub fn as_bytes(&self) -> &[u8] {
        let bytes: &[u8] = bytemuck::cast_slice(&self.words);
        bytes.get(..self.len).unwrap_or(bytes)
    }

    fn bytes_mut(&mut self) -> &mut [u8] {
        let len = self.len;
        let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut self.words);
        let n = len.min(bytes.len());
        &mut bytes[..n]
    }
}

/// What a meshoptimizer decoder's result code means.
fn reason(code: i32) -> &'static str {
    match code {
        -1 => "unknown header or version",
        -2 => "the data ends before all elements are decoded",
        -3 => "bytes are left over after the last element",
        _ => "malformed data",
    }
}

/// Decodes one compressed view after [`MeshoptLayout::check`]; the decoded size
/// (`count × byteStride`) is compared with `max_decoded_bytes` before anything is
/// allocated.
///
/// # Errors
/// A layout the spec forbids, a size over the limit, or data the decoder refuses.
pub fn decode(
    layout: &MeshoptLayout,
    encoded: &[u8],
    max_decoded_bytes: u64,
) -> Result<DecodedView, MeshoptError> {
    layout.check()?;
    let too_large = |bytes| MeshoptError::TooLarge {
        count: layout.count,
        stride: layout.byte_stride,
        bytes,
        limit: max_decoded_bytes,
    };
    let bytes = layout.decoded_len().ok_or_else(|| too_large(u64::MAX))?;
    if bytes > max_decoded_bytes {
        return Err(too_large(bytes));
    }
    // The index decoders' own minimum input (header, then at least one byte per triangle
    // or index, then their tail): checked before allocating, so a few bytes cannot ask for
    // gigabytes of indices.
    let minimum = match layout.mode {
        MeshoptMode::Attributes => 1,
        MeshoptMode::Triangles => 1 + layout.count / 3 + 16,
        MeshoptMode::Indices => 1 + layout.count + 4,
    };
    if (encoded.len() as u64) < minimum {
        return Err(MeshoptError::TooShort {
            mode: layout.mode.name(),
            found: encoded.len(),
            needed: minimum,
            count: layout.count,
        });
    }
    let len = usize::try_from(bytes).map_err(|_| too_large(bytes))?;
    let count = usize::try_from(layout.count).map_err(|_| too_large(bytes))?;
    let stride = usize::try_from(layout.byte_stride).map_err(|_| too_large(bytes))?;
    let mut out = DecodedView {
        words: vec![0u32; len.div_ceil(4)],
        len,
    };
    let code = run_decoder(layout.mode, &mut out, count, stride, encoded);
    if code != 0 {
        return Err(MeshoptError::Decode {
            mode: layout.mode.name(),
            code,
            reason: reason(code),
        });
    }
    apply_filter(layout.filter, stride, &mut out);
    Ok(out)
}

/// Runs meshoptimizer's decoder for `mode` into `out` (`count × stride` bytes, 4-aligned).
#[allow(unsafe_code)]
fn run_decoder(
    mode: MeshoptMode,
    out: &mut DecodedView,
    count: usize,
    stride: usize,
    encoded: &[u8],
) -> i32 {
    let destination = out.bytes_mut();
    debug_assert_eq!(destination.len(), count * stride);
    let dst = destination.as_mut_ptr().cast::<std::ffi::c_void>();
    // SAFETY: `dst` is valid for writes of `count × stride` bytes (the view's length) and
    // 4-byte aligned (it points into a `Vec<u32>`); `encoded` is read only within its
    // length, which the decoders check every read against. The decoders' asserted
    // preconditions hold after `MeshoptLayout::check`: for ATTRIBUTES a stride that is a
    // multiple of 4 in 4..=256; for TRIANGLES and INDICES a stride of 2 or 4, and for
    // TRIANGLES a count that is a multiple of 3. Neither call keeps a pointer.
    unsafe {
        match mode {
            MeshoptMode::Attributes => meshopt::ffi::meshopt_decodeVertexBuffer(
                dst,
                count,
                stride,
                encoded.as_ptr(),
                encoded.len(),
            ),
            MeshoptMode::Triangles => meshopt::ffi::meshopt_decodeIndexBuffer(
                dst,
                count,
                stride,
                encoded.as_ptr(),
                encoded.len(),
            ),
            MeshoptMode::Indices => meshopt::ffi::meshopt_decodeIndexSequence(
                dst,
                count,
                stride,
                encoded.as_ptr(),
                encoded.len(),
            ),
        }
    }
}

/// Applies a filter in place (the stride already checked against the filter).
fn apply_filter(filter: MeshoptFilter, stride: usize, out: &mut DecodedView) {
    let words = &mut out.words[..];
    match (filter, stride) {
        (MeshoptFilter::None, _) => {}
        (MeshoptFilter::Octahedral, 4) => {
            meshopt::decode_filter_oct::<i8>(bytemuck::cast_slice_mut(words));
        }
        (MeshoptFilter::Octahedral, _) => {
            meshopt::decode_filter_oct::<i16>(bytemuck::cast_slice_mut(words));
        }
        (MeshoptFilter::Quaternion, _) => {
            meshopt::decode_filter_quat(bytemuck::cast_slice_mut(words));
        }
        // Each 32-bit value decodes on its own, so the whole view is one run of values.
        (MeshoptFilter::Exponential, _) => {
            meshopt::decode_filter_exp::<1>(bytemuck::cast_slice_mut(words));
        }
        (MeshoptFilter::Color, 4) => {
            meshopt::decode_filter_color::<u8>(bytemuck::cast_slice_mut(words));
        }
        (MeshoptFilter::Color, _) => {
            meshopt::decode_filter_color::<u16>(bytemuck::cast_slice_mut(words));
        }
    }
}

/// One compressed buffer view of an imported file, as `puppetry info` lists it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompressedView {
    /// The glTF buffer view index.
    pub view: usize,
    /// How it decodes.
    pub layout: MeshoptLayout,
    /// Compressed bytes in the file (the extension's `byteLength`).
    pub stored_bytes: u64,
    /// Decoded bytes (`count × byteStride`).
    pub decoded_bytes: u64,
    /// What reads it, in file order: `mesh 0 "Body" primitive 0 POSITION`,
    /// `skin 0 inverseBindMatrices`, `animation 1 sampler 3 output`, `image 0`.
    pub used_by: Vec<String>,
    /// The glTF meshes that read it (ascending, each once).
    pub meshes: Vec<usize>,
}
