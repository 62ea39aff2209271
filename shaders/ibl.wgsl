// Image-based lighting, computed once per environment (crates/render/src/environment.rs),
// on equirectangular maps (equirect_uv / equirect_dir in common.wgsl: three.js's layout,
// the image centre towards +X, the top row towards +Y):
//   downsample  one level of the source's mip chain from the level above (2x2 box)
//   irradiance  diffuse irradiance E(n) = ∫ L(ω) max(0, n·ω) dω, summed over every texel
//               of a small source level with its solid angle (no π divided out)
//   prefilter   one GGX-prefiltered specular level (N = V = R; importance-sampled, each
//               sample read at the source level its solid angle covers)
//   brdf_lut    the split-sum table: scale (x) and bias (y) of F0 over n·v (u) and
//               roughness (v), for the height-correlated Smith visibility the direct
//               lights use (pbr.wgsl brdf)

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var src_sampler: sampler;
@group(0) @binding(2) var dst: texture_storage_2d<rgba16float, write>;
@group(0) @binding(3) var<uniform> params: IblParams;

struct IblParams {
    // x: roughness (prefilter); y: source level read (downsample, irradiance,
    // prefilter at roughness 0); z: sample count; w: source mip count
    a: vec4<f32>,
}

fn radical_inverse(i: u32) -> f32 {
    var b = i;
    b = (b << 16u) | (b >> 16u);
    b = ((b & 0x55555555u) << 1u) | ((b & 0xAAAAAAAAu) >> 1u);
    b = ((b & 0x33333333u) << 2u) | ((b & 0xCCCCCCCCu) >> 2u);
    b = ((b & 0x0F0F0F0Fu) << 4u) | ((b & 0xF0F0F0F0u) >> 4u);
    b = ((b & 0x00FF00FFu) << 8u) | ((b & 0xFF00FF00u) >> 8u);
    return f32(b) * 2.3283064365386963e-10;
}

// A GGX-distributed half vector around `n` for the Hammersley point (u, v).
fn ggx_half(u: f32, v: f32, n: vec3<f32>, alpha: f32) -> vec3<f32> {
    let a2 = alpha * alpha;
    let phi = 2.0 * PI * u;
    let cos_t = sqrt((1.0 - v) / (1.0 + (a2 - 1.0) * v));
    let sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
    let up = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, 1.0), abs(n.z) < 0.999);
    let tx = normalize(cross(up, n));
    let ty = cross(n, tx);
    return normalize(tx * (sin_t * cos(phi)) + ty * (sin_t * sin(phi)) + n * cos_t);
}

fn texel_uv(id: vec2<u32>, size: vec2<u32>) -> vec2<f32> {
    return (vec2<f32>(id) + 0.5) / vec2<f32>(size);
}

@compute @workgroup_size(8, 8)
fn downsample(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(dst);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let level = i32(params.a.y);
    let s = textureDimensions(src, level);
    let p = vec2<i32>(id.xy) * 2;
    let hi = vec2<i32>(s) - 1;
    var c = textureLoad(src, min(p, hi), level);
    c += textureLoad(src, min(p + vec2<i32>(1, 0), hi), level);
    c += textureLoad(src, min(p + vec2<i32>(0, 1), hi), level);
    c += textureLoad(src, min(p + vec2<i32>(1, 1), hi), level);
    textureStore(dst, id.xy, c * 0.25);
}

@compute @workgroup_size(8, 8)
fn irradiance(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(dst);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let n = equirect_dir(texel_uv(id.xy, size));
    let level = i32(params.a.y);
    let s = textureDimensions(src, level);
    let texel = (2.0 * PI / f32(s.x)) * (PI / f32(s.y));
    var e = vec3<f32>(0.0);
    for (var y = 0u; y < s.y; y++) {
        let lat = (0.5 - (f32(y) + 0.5) / f32(s.y)) * PI;
        let d_omega = texel * cos(lat);
        for (var x = 0u; x < s.x; x++) {
            let w = equirect_dir(texel_uv(vec2<u32>(x, y), s));
            let c = max(dot(n, w), 0.0);
            if (c > 0.0) {
                e += textureLoad(src, vec2<i32>(i32(x), i32(y)), level).rgb * (c * d_omega);
            }
        }
    }
    textureStore(dst, id.xy, vec4<f32>(e, 1.0));
}

@compute @workgroup_size(8, 8)
fn prefilter(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(dst);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let uv = texel_uv(id.xy, size);
    let roughness = params.a.x;
    if (roughness <= 0.0) {
        textureStore(dst, id.xy, vec4<f32>(textureSampleLevel(src, src_sampler, uv, params.a.y).rgb, 1.0));
        return;
    }
    let n = equirect_dir(uv);
    let alpha = roughness * roughness;
    let a2 = alpha * alpha;
    let count = u32(params.a.z);
    let s0 = textureDimensions(src, 0);
    let omega_p = 4.0 * PI / f32(s0.x * s0.y);
    let max_lod = params.a.w - 1.0;
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var i = 0u; i < count; i++) {
        let h = ggx_half(f32(i) / f32(count), radical_inverse(i), n, alpha);
        let n_h = max(dot(n, h), 0.0);
        let l = 2.0 * n_h * h - n;
        let n_l = dot(n, l);
        if (n_l > 0.0) {
            let dd = n_h * n_h * (a2 - 1.0) + 1.0;
            let pdf = a2 / (PI * dd * dd) * 0.25;
            let omega_s = 1.0 / (f32(count) * pdf + 1e-6);
            let lod = clamp(0.5 * log2(omega_s / omega_p) + 1.0, 0.0, max_lod);
            sum += textureSampleLevel(src, src_sampler, equirect_uv(l), lod).rgb * n_l;
            weight += n_l;
        }
    }
    textureStore(dst, id.xy, vec4<f32>(sum / max(weight, 1e-6), 1.0));
}

@compute @workgroup_size(8, 8)
fn brdf_lut(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(dst);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let uv = texel_uv(id.xy, size);
    let n_v = uv.x;
    let roughness = uv.y;
    let alpha = roughness * roughness;
    let a2 = alpha * alpha;
    let v = vec3<f32>(sqrt(1.0 - n_v * n_v), 0.0, n_v);
    let n = vec3<f32>(0.0, 0.0, 1.0);
    let count = u32(params.a.z);
    var ab = vec2<f32>(0.0);
    for (var i = 0u; i < count; i++) {
        let h = ggx_half(f32(i) / f32(count), radical_inverse(i), n, alpha);
        let v_h = max(dot(v, h), 0.0);
        let l = 2.0 * v_h * h - v;
        let n_l = l.z;
        let n_h = max(h.z, 1e-6);
        if (n_l > 0.0) {
            let vis = 0.5 / max(n_l * sqrt(n_v * n_v * (1.0 - a2) + a2) + n_v * sqrt(n_l * n_l * (1.0 - a2) + a2), 1e-6);
            let g = vis * 4.0 * v_h * n_l / n_h;
            let fc = pow(1.0 - v_h, 5.0);
            ab += vec2<f32>((1.0 - fc) * g, fc * g);
        }
    }
    textureStore(dst, id.xy, vec4<f32>(ab / f32(count), 0.0, 1.0));
}
