//! URIs of buffers and images: `data:` URIs decoded in memory, relative references resolved
//! inside the model's folder only. Anything else (absolute paths, `..` escapes, other
//! schemes, symlinks leading out) is rejected.

use base64::Engine;
use std::path::{Path, PathBuf};

/// Where a URI points.
pub enum Resolved {
    /// Decoded `data:` bytes.
    Data(Vec<u8>),
    /// A file inside the model folder (checked after following symlinks).
    File(PathBuf),
}

fn shorten(uri: &str) -> String {
    if uri.len() <= 80 {
        uri.to_owned()
    } else {
        let mut end = 60;
        while !uri.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}…", &uri[..end])
    }
}

/// Decodes `%XX` escapes. Invalid escapes and non-UTF-8 results are errors.
fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        if b == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape at byte {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "percent-decoded URI is not UTF-8".to_owned())
}

/// `scheme:` prefix per RFC 3986 (letter, then letters, digits, `+`, `-`, `.`).
fn scheme(s: &str) -> Option<&str> {
    let colon = s.find(':')?;
    let name = &s[..colon];
    let mut chars = name.chars();
    let first = chars.next()?;
    (first.is_ascii_alphabetic()
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.')))
    .then_some(name)
}

/// Resolves a URI of the file. `base_dir` is the model's folder (`None`: external files
/// are not allowed, as for in-memory imports). `max_len` bounds the decoded data size.
/// Errors are `(shortened uri, reason)`.
pub fn resolve(
    uri: &str,
    base_dir: Option<&Path>,
    max_len: u64,
) -> Result<Resolved, (String, String)> {
    let fail = |reason: String| (shorten(uri), reason);
    if let Some(rest) = uri
        .get(..5)
        .filter(|p| p.eq_ignore_ascii_case("data:"))
        .and_then(|_| uri.get(5..))
    {
        let comma = rest
            .find(',')
            .ok_or_else(|| fail("data URI has no ','".to_owned()))?;
        let (header, payload) = (&rest[..comma], &rest[comma + 1..]);
        if !header.ends_with(";base64") {
            return Err(fail(
                "data URI is not base64 (only ';base64' data URIs are supported)".to_owned(),
            ));
        }
        let estimate = (payload.len() as u64 / 4 + 1) * 3;
        if estimate > max_len.saturating_add(3) {
            return Err(fail(format!(
                "data URI holds about {estimate} bytes, more than the allowed {max_len}"
            )));
        }
        let engine = base64::engine::GeneralPurpose::new(
            &base64::alphabet::STANDARD,
            base64::engine::GeneralPurposeConfig::new()
                .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent)
                .with_decode_allow_trailing_bits(true),
        );
        let data = engine
            .decode(payload.trim())
            .map_err(|e| fail(format!("bad base64: {e}")))?;
        return Ok(Resolved::Data(data));
    }
    if let Some(s) = scheme(uri) {
        return Err(fail(format!(
            "scheme '{s}:' is not allowed (only data: URIs and relative paths inside the model's folder)"
        )));
    }
    let decoded = percent_decode(uri).map_err(fail)?;
    if decoded.is_empty() {
        return Err(fail("empty path".to_owned()));
    }
    if decoded.contains('\0') {
        return Err(fail("path contains a NUL byte".to_owned()));
    }
    if decoded.starts_with('/') || decoded.starts_with('\\') {
        return Err(fail(
            "absolute paths are not allowed (the path must stay inside the model's folder)"
                .to_owned(),
        ));
    }
    if scheme(&decoded).is_some() {
        return Err(fail(
            "percent-decoded path has a scheme or drive prefix".to_owned(),
        ));
    }
    let mut parts: Vec<&str> = Vec::new();
    for part in decoded.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => {
                if parts.pop().is_none() {
                    return Err(fail("'..' leads out of the model's folder".to_owned()));
                }
            }
            p => parts.push(p),
        }
    }
    if parts.is_empty() {
        return Err(fail("path names the model's folder itself".to_owned()));
    }
    let Some(base) = base_dir else {
        return Err(fail(
            "external files cannot be read when importing from memory without a folder".to_owned(),
        ));
    };
    let mut path = base.to_path_buf();
    path.extend(&parts);
    // Symlinks inside the folder may point anywhere: compare the real paths.
    let real_base = base
        .canonicalize()
        .map_err(|e| fail(format!("model folder {}: {e}", base.display())))?;
    let real = path
        .canonicalize()
        .map_err(|e| fail(format!("{}: {e}", path.display())))?;
    if !real.starts_with(&real_base) {
        return Err(fail(format!(
            "{} resolves to {}, outside the model's folder",
            path.display(),
            real.display()
        )));
    }
    Ok(Resolved::File(real))
}
