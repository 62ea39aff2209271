// Mipmap pass: draws one full-screen triangle into mip level N, sampling level N-1 with a
// linear filter (a 2x2 box filter for even sizes).

@group(0) @binding(0) var src_level: texture_2d<f32>;
@group(0) @binding(1) var src_sampler: sampler;

struct FullscreenOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> FullscreenOut {
    // (0,0), (2,0), (0,2) in UV: one triangle covering the target.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: FullscreenOut;
    out.position = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_downsample(in: FullscreenOut) -> @location(0) vec4<f32> {
    return textureSampleLevel(src_level, src_sampler, in.uv, 0.0);
}
