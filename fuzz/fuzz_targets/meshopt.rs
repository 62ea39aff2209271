//! The meshopt decoder entry (`puppetry_gltf::meshopt::decode`): the first 6 bytes pick the
//! extension, mode, filter, stride and count, the rest is the compressed stream. Decoding
//! must return `Ok` with exactly `count × byteStride` bytes or an error, never panic, and
//! never allocate past the limit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use puppetry_gltf::meshopt::{
    MeshoptExtension, MeshoptFilter, MeshoptLayout, MeshoptMode, decode,
};

/// Decoded bytes allowed per input (1 MiB), so that a large count is refused, not allocated.
const LIMIT: u64 = 1 << 20;

fuzz_target!(|data: &[u8]| {
    let Some((head, stream)) = data.split_first_chunk::<6>() else {
        return;
    };
    let extension = if head[0] & 1 == 0 { MeshoptExtension::Ext } else { MeshoptExtension::Khr };
    let mode = [MeshoptMode::Attributes, MeshoptMode::Triangles, MeshoptMode::Indices]
        [usize::from(head[0] >> 1) % 3];
    let filter = [
        MeshoptFilter::None,
        MeshoptFilter::Octahedral,
        MeshoptFilter::Quaternion,
        MeshoptFilter::Exponential,
        MeshoptFilter::Color,
    ][usize::from(head[1]) % 5];
    let byte_stride = u64::from(head[2]) + 1;
    let count = u64::from(u32::from_le_bytes([head[3], head[4], head[5], 0]));
    let layout = MeshoptLayout { extension, mode, filter, count, byte_stride };
    if let Ok(view) = decode(&layout, stream, LIMIT) {
        assert_eq!(view.as_bytes().len() as u64, count * byte_stride);
    }
});
