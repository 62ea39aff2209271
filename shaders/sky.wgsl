// Sky pass (--background environment): the environment map behind everything, one
// full-screen triangle at the far plane drawn first; the view ray of each pixel from the
// inverse view-projection, the map turned and scaled as the lighting is, then exposed and
// tone mapped like the lit colour.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(7) var env_sampler: sampler;
@group(0) @binding(8) var env_source: texture_2d<f32>;
// A perspective camera (Frame::eye.w; crates/render/src/pass/frame.rs, FrameFeatures).
override PERSPECTIVE: bool = true;

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
}

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: SkyOut;
    out.ndc = vec2<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
    out.clip = vec4<f32>(out.ndc, 1.0, 1.0);
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    var d: vec3<f32>;
    if (PERSPECTIVE) {
        let far = frame.inv_view_proj * vec4<f32>(in.ndc, 1.0, 1.0);
        d = normalize(far.xyz / far.w - frame.eye.xyz);
    } else {
        d = frame.view_dir.xyz;
    }
    let c = textureSampleLevel(env_source, env_sampler, equirect_uv(env_dir(d, frame.env.yz)), 0.0).rgb;
    return vec4<f32>(output_color(c * frame.env.x, frame), 1.0);
}
