//! The GLB container: a 12-byte header, a JSON chunk and an optional BIN chunk.

const MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// A GLB file of `json` (padded with spaces) and, if given, a BIN chunk of `bin` (padded
/// with zeros), each chunk 4-byte aligned as the container requires. The one GLB writer:
/// the exporter, the tests and the fuzz targets use it.
///
/// # Errors
/// The file would be larger than the container's u32 length allows: the size it would
/// have.
pub fn join(json: &[u8], bin: Option<&[u8]>) -> Result<Vec<u8>, u64> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let json_len = json.len() + pad(json.len());
    let bin_len = bin.map(|b| b.len() + pad(b.len()));
    let total = 12 + 8 + json_len as u64 + bin_len.map_or(0, |n| 8 + n as u64);
    let Ok(total32) = u32::try_from(total) else {
        return Err(total);
    };
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(json);
    out.resize(out.len() + pad(json.len()), b' ');
    if let (Some(bin), Some(n)) = (bin, bin_len) {
        out.extend_from_slice(&(n as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        out.extend_from_slice(bin);
        out.resize(out.len() + pad(bin.len()), 0);
    }
    Ok(out)
}

/// True when the bytes start with the GLB magic.
pub fn is_glb(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// The JSON chunk and the BIN chunk, if any.
pub type Chunks<'a> = (&'a [u8], Option<&'a [u8]>);

/// Splits a GLB into its JSON and BIN chunks. Errors are `(where, what)`.
pub fn split(bytes: &[u8]) -> Result<Chunks<'_>, (String, String)> {
    let header = || "GLB header".to_owned();
    if bytes.len() < 12 {
        return Err((
            header(),
            format!(
                "file is {} bytes, shorter than the 12-byte GLB header",
                bytes.len()
            ),
        ));
    }
    let version = u32_at(bytes, 4).unwrap_or(0);
    if version != 2 {
        return Err((
            header(),
            format!("GLB version {version} is not supported (only 2)"),
        ));
    }
    let length = u64::from(u32_at(bytes, 8).unwrap_or(0));
    if length != bytes.len() as u64 {
        return Err((
            header(),
            format!(
                "header declares length {length} but the file has {} bytes",
                bytes.len()
            ),
        ));
    }
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    let mut index = 0usize;
    while at < bytes.len() {
        let place = format!("GLB chunk {index} at byte {at}");
        let (Some(len), Some(kind)) = (u32_at(bytes, at), u32_at(bytes, at + 4)) else {
            return Err((
                place,
                format!(
                    "chunk header needs 8 bytes but only {} remain",
                    bytes.len() - at
                ),
            ));
        };
        let start = at + 8;
        let remaining = bytes.len() - start;
        if len as usize > remaining {
            return Err((
                place,
                format!("chunk declares {len} bytes but only {remaining} remain in the file"),
            ));
        }
        let data = &bytes[start..start + len as usize];
        match (index, kind) {
            (0, CHUNK_JSON) => json = Some(data),
            (0, _) => {
                return Err((
                    place,
                    format!(
                        "first chunk has type 0x{kind:08x}, expected JSON (0x{CHUNK_JSON:08x})"
                    ),
                ));
            }
            (1, CHUNK_BIN) => bin = Some(data),
            (_, CHUNK_JSON) => return Err((place, "a second JSON chunk".to_owned())),
            (_, CHUNK_BIN) => return Err((place, "BIN chunk must be the second chunk".to_owned())),
            _ => {} // unknown chunk types are skipped, as the spec says
        }
        at = start + len as usize;
        index += 1;
    }
    let json = json.ok_or_else(|| (header(), "the file has no JSON chunk".to_owned()))?;
    Ok((json, bin))
}
