// Shared structs and helpers of every pass. The renderer prepends this file to each pass
// file before compiling it (and the naga test validates them the same way), so a struct is
// declared once here and its Rust twin lives in crates/render/src/gpu_types.rs.

// One vertex as the skinning pass writes it and the draw passes read it (world space).
// `normal.w` is unused; `tangent.w` is the bitangent sign (±1).
struct Vertex {
    position: vec4<f32>,
    normal: vec4<f32>,
    tangent: vec4<f32>,
}

// One joint influence: a skin-joint index and its weight.
struct Influence {
    joint: u32,
    weight: f32,
}

// Per-primitive parameters of the skinning pass.
struct SkinParams {
    // World matrix of a rigid (unskinned) instance; unused when skinned.
    model: mat4x4<f32>,
    vertex_count: u32,
    // Influence slots per vertex (0 = rigid instance, `model` is used).
    influences_per_vertex: u32,
    target_count: u32,
    joint_count: u32,
}

// Per-frame constants of the draw passes.
struct Frame {
    // clip from world
    view_proj: mat4x4<f32>,
    // light clip (shadow map) from world
    light_view_proj: mat4x4<f32>,
    // xyz: eye in world space (metres); w: 1 for perspective, 0 for orthographic
    eye: vec4<f32>,
    // xyz: unit view direction (eye towards the target) in world space
    view_dir: vec4<f32>,
    // xyz: unit direction towards the key light; w: intensity
    key_dir: vec4<f32>,
    key_color: vec4<f32>,
    // xyz: unit direction towards the fill light; w: intensity
    fill_dir: vec4<f32>,
    fill_color: vec4<f32>,
    // hemisphere ambient: sky (from +Y) and ground colours, linear RGB
    sky_color: vec4<f32>,
    ground_color: vec4<f32>,
    // x: floor height (world Y); y: grid cell size (m); z: floor radius (m); w: exposure
    floor: vec4<f32>,
    // xy: world XZ of the model's footprint centre; zw: footprint half-extents in X and Z
    footprint: vec4<f32>,
    // xy: target size in pixels; zw: 1 / size
    viewport: vec4<f32>,
    // x: 1 when the target format is not sRGB and the shader must encode;
    // y: 1 when the shadow map is used; z: overlay pass (0 visible, 1 occluded)
    flags: vec4<u32>,
}

// A texture slot of a material: the UV transform rows (KHR_texture_transform) and which
// UV set to read. `row0.w` = texcoord set, `row1.w` = 1 when a texture is bound.
struct TextureSlot {
    row0: vec4<f32>,
    row1: vec4<f32>,
}

// glTF metallic-roughness material constants.
struct Material {
    base_color: vec4<f32>,
    // xyz: emissive (linear, strength applied); w: unused
    emissive: vec4<f32>,
    // x: metallic, y: roughness, z: normal scale, w: occlusion strength
    params: vec4<f32>,
    // x: alpha mode (0 opaque, 1 mask, 2 blend), y: alpha cutoff, z: double-sided, w: unused
    alpha: vec4<f32>,
    base_color_tex: TextureSlot,
    metallic_roughness_tex: TextureSlot,
    normal_tex: TextureSlot,
    occlusion_tex: TextureSlot,
    emissive_tex: TextureSlot,
}

const PI: f32 = 3.14159265358979;

fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let len2 = dot(v, v);
    if (len2 > 1e-30) {
        return v * inverseSqrt(len2);
    }
    return vec3<f32>(0.0);
}

// Linear to sRGB encoding (for targets whose format does not encode).
fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(max(c, vec3<f32>(0.0)), vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

// ACES filmic tone mapping (Narkowicz's fit), after exposure, linear in and out.
fn tonemap_aces(c: vec3<f32>, exposure: f32) -> vec3<f32> {
    let x = c * exposure;
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

// Fraction of key light reaching a world-space point: 3x3 PCF over the shadow map.
// Points outside the light's frustum are lit.
fn shadow_factor(map: texture_depth_2d, cmp: sampler_comparison, light_view_proj: mat4x4<f32>,
                 world: vec3<f32>, bias: f32) -> f32 {
    let clip = light_view_proj * vec4<f32>(world, 1.0);
    let ndc = clip.xyz / clip.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    let texel = 1.0 / vec2<f32>(textureDimensions(map));
    var lit = 0.0;
    for (var y = -1; y <= 1; y++) {
        for (var x = -1; x <= 1; x++) {
            lit += textureSampleCompareLevel(map, cmp, uv + vec2<f32>(f32(x), f32(y)) * texel, ndc.z - bias);
        }
    }
    let inside = all(uv >= vec2<f32>(0.0)) && all(uv <= vec2<f32>(1.0)) && ndc.z <= 1.0;
    return select(1.0, lit / 9.0, inside);
}

// Final colour for the target: tone mapped, and sRGB-encoded here when the target format
// does not do it.
fn output_color(linear: vec3<f32>, frame: Frame) -> vec3<f32> {
    let mapped = tonemap_aces(linear, frame.floor.w);
    if (frame.flags.x == 1u) {
        return linear_to_srgb(mapped);
    }
    return mapped;
}
