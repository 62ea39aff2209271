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
    // 0: linear blend skinning; 1: dual quaternions (joint_dqs).
    skinning: u32,
}

// One joint's transform split for dual-quaternion skinning: M = T(t) * R(real) * scale,
// dual = 0.5 * (t, 0) * real (quaternions x, y, z, w).
struct JointDq {
    real: vec4<f32>,
    dual: vec4<f32>,
    scale: mat3x3<f32>,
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
    // x: tone curve (ToneMapping::shader_code: 0 narkowicz, 1 aces, 2 neutral, 3 agx,
    // 4 none); y: shading view (ShadingView::shader_code, 0 lit); zw: unused
    modes: vec4<u32>,
    // Image-based lighting: x: intensity (0: none, the hemisphere ambient instead);
    // yz: cos and sin of the environment's rotation about +Y; w: specular mip count
    env: vec4<f32>,
    // world from clip (the inverse of view_proj; the sky pass's view rays)
    inv_view_proj: mat4x4<f32>,
}

// A texture slot of a material: the UV transform rows (KHR_texture_transform) and which
// UV set to read. `row0.w` = texcoord set, `row1.w` = 1 when a texture is bound.
struct TextureSlot {
    row0: vec4<f32>,
    row1: vec4<f32>,
}

// glTF metallic-roughness material constants, with the KHR_materials_* layers; Rust twin
// GpuMaterial (crates/render/src/model/materials.rs fills it).
struct Material {
    base_color: vec4<f32>,
    // xyz: emissive (linear, strength applied); w: unused
    emissive: vec4<f32>,
    // x: metallic, y: roughness, z: normal scale, w: occlusion strength
    params: vec4<f32>,
    // x: alpha mode (0 opaque, 1 mask, 2 blend), y: alpha cutoff, z: double-sided,
    // w: 1 for KHR_materials_unlit
    alpha: vec4<f32>,
    // x: dielectric F0 from the IOR ((ior - 1) / (ior + 1))², y: IOR; zw unused
    ior: vec4<f32>,
    // rgb: specular colour factor, w: specular factor (KHR_materials_specular)
    specular: vec4<f32>,
    // x: clearcoat factor, y: clearcoat roughness, z: clearcoat normal scale; w unused
    clearcoat: vec4<f32>,
    // rgb: sheen colour, w: sheen roughness
    sheen: vec4<f32>,
    // x: transmission factor, y: volume thickness, z: attenuation distance (0: none)
    transmission: vec4<f32>,
    // rgb: attenuation colour (KHR_materials_volume); w unused
    attenuation: vec4<f32>,
    // x: iridescence factor, y: film IOR, z, w: film thickness minimum, maximum (nm)
    iridescence: vec4<f32>,
    // x: anisotropy strength, y, z: cos and sin of its rotation; w unused
    anisotropy: vec4<f32>,
    base_color_tex: TextureSlot,
    metallic_roughness_tex: TextureSlot,
    normal_tex: TextureSlot,
    occlusion_tex: TextureSlot,
    emissive_tex: TextureSlot,
    specular_tex: TextureSlot,
    specular_color_tex: TextureSlot,
    clearcoat_tex: TextureSlot,
    clearcoat_roughness_tex: TextureSlot,
    clearcoat_normal_tex: TextureSlot,
    sheen_color_tex: TextureSlot,
    sheen_roughness_tex: TextureSlot,
    transmission_tex: TextureSlot,
    thickness_tex: TextureSlot,
    iridescence_tex: TextureSlot,
    iridescence_thickness_tex: TextureSlot,
    anisotropy_tex: TextureSlot,
}

// One punctual light (KHR_lights_punctual) in world space; Rust twin GpuLight.
struct Light {
    // xyz: position (world, metres); w: kind (0 directional, 1 point, 2 spot)
    position: vec4<f32>,
    // xyz: unit direction the light shines along (world); w: range in metres (0: infinite)
    direction: vec4<f32>,
    // rgb: colour × intensity (candela for point and spot, lux for directional)
    color: vec4<f32>,
    // x: spot cone scale, y: spot cone offset (see light_at)
    cone: vec4<f32>,
}

// The frame's punctual lights (group 0, binding 3): `count.x` of `lights` in use.
struct Lights {
    count: vec4<u32>,
    lights: array<Light, 16>,
}

// Where light `l` comes from at world point `p`, and how much of it arrives: xyz the unit
// direction towards the light, w the falloff to multiply `l.color` by (so `color * w` is
// the illuminance on a surface facing the light: lux). As KHR_lights_punctual says:
// point and spot lights fall off as 1/d², windowed to zero at `range` by
// clamp(1 - (d/range)^4, 0, 1); a spot's cone is the spec's sample code,
// saturate(cos_angle * scale + offset)², scale = 1 / max(0.001, cos inner - cos outer),
// offset = -cos outer * scale. Directional lights do not fall off.
fn light_at(l: Light, p: vec3<f32>) -> vec4<f32> {
    let kind = u32(l.position.w + 0.5);
    if (kind == 0u) {
        return vec4<f32>(-l.direction.xyz, 1.0);
    }
    let to_light = l.position.xyz - p;
    let d2 = max(dot(to_light, to_light), 1e-8);
    let towards = to_light * inverseSqrt(d2);
    var falloff = 1.0 / d2;
    if (l.direction.w > 0.0) {
        let r2 = d2 / (l.direction.w * l.direction.w);
        falloff *= clamp(1.0 - r2 * r2, 0.0, 1.0);
    }
    if (kind == 2u) {
        let cone = saturate(dot(l.direction.xyz, -towards) * l.cone.x + l.cone.y);
        falloff *= cone * cone;
    }
    return vec4<f32>(towards, falloff);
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

// sRGB encoding to linear (data views write their value through an sRGB target).
fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((max(c, vec3<f32>(0.0)) + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// Tone curves, linear sRGB in and out, exposure applied first. All but the first follow
// three.js r187 (tonemapping_pars_fragment); matrices are column by column, as there.

// Krzysztof Narkowicz's ACES fit (puppetry's default curve).
fn tonemap_narkowicz(x: vec3<f32>) -> vec3<f32> {
    return saturate((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14));
}

// three.js ACESFilmicToneMapping: Stephen Hill's RRT + ODT fit, exposure over 0.6.
fn tonemap_aces(c: vec3<f32>) -> vec3<f32> {
    // sRGB -> XYZ -> D65 to D60 -> AP1 -> RRT saturation
    let to_ap1 = mat3x3<f32>(
        vec3<f32>(0.59719, 0.07600, 0.02840),
        vec3<f32>(0.35458, 0.90834, 0.13383),
        vec3<f32>(0.04823, 0.01566, 0.83777));
    // ODT saturation -> XYZ -> D60 to D65 -> sRGB
    let from_ap1 = mat3x3<f32>(
        vec3<f32>(1.60475, -0.10208, -0.00327),
        vec3<f32>(-0.53108, 1.10813, -0.07276),
        vec3<f32>(-0.07367, -0.00605, 1.07602));
    let v = to_ap1 * (c / 0.6);
    let a = v * (v + 0.0245786) - 0.000090537;
    let b = v * (0.983729 * v + 0.4329510) + 0.238081;
    return saturate(from_ap1 * (a / b));
}

// three.js NeutralToneMapping (Khronos PBR Neutral).
fn tonemap_neutral(c: vec3<f32>) -> vec3<f32> {
    let start = 0.8 - 0.04;
    let desaturation = 0.15;
    let x = min(c.r, min(c.g, c.b));
    let offset = select(0.04, x - 6.25 * x * x, x < 0.08);
    var color = c - offset;
    let peak = max(color.r, max(color.g, color.b));
    if (peak < start) {
        return color;
    }
    let d = 1.0 - start;
    let new_peak = 1.0 - d * d / (peak + d - start);
    color *= new_peak / peak;
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(color, vec3<f32>(new_peak), g);
}

// three.js AgXToneMapping: Filament's AgX in Rec. 2020 primaries, no look, clipped.
fn tonemap_agx(c: vec3<f32>) -> vec3<f32> {
    let srgb_to_rec2020 = mat3x3<f32>(
        vec3<f32>(0.6274, 0.0691, 0.0164),
        vec3<f32>(0.3293, 0.9195, 0.0880),
        vec3<f32>(0.0433, 0.0113, 0.8956));
    let rec2020_to_srgb = mat3x3<f32>(
        vec3<f32>(1.6605, -0.1246, -0.0182),
        vec3<f32>(-0.5876, 1.1329, -0.1006),
        vec3<f32>(-0.0728, -0.0083, 1.1187));
    let inset = mat3x3<f32>(
        vec3<f32>(0.856627153315983, 0.137318972929847, 0.11189821299995),
        vec3<f32>(0.0951212405381588, 0.761241990602591, 0.0767994186031903),
        vec3<f32>(0.0482516061458583, 0.101439036467562, 0.811302368396859));
    let outset = mat3x3<f32>(
        vec3<f32>(1.1271005818144368, -0.1413297634984383, -0.14132976349843826),
        vec3<f32>(-0.11060664309660323, 1.157823702216272, -0.11060664309660294),
        vec3<f32>(-0.016493938717834573, -0.016493938717834257, 1.2519364065950405));
    // log2(2^-10 * 0.18) and log2(2^6.5 * 0.18)
    let min_ev = -12.47393;
    let max_ev = 4.026069;
    var v = inset * (srgb_to_rec2020 * c);
    v = saturate((log2(max(v, vec3<f32>(1e-10))) - min_ev) / (max_ev - min_ev));
    // Sigmoid: a polynomial fit of AgX's default contrast curve.
    let v2 = v * v;
    let v4 = v2 * v2;
    v = 15.5 * v4 * v2 - 40.14 * v4 * v + 31.96 * v4 - 6.868 * v2 * v + 0.4298 * v2
        + 0.1191 * v - 0.00232;
    v = pow(max(outset * v, vec3<f32>(0.0)), vec3<f32>(2.2));
    return saturate(rec2020_to_srgb * v);
}

// The frame's tone curve (Frame::modes.x, ToneMapping::shader_code) and whether the shader
// sRGB-encodes its output (Frame::flags.x), as override constants of the pipelines that
// draw lit colour (crates/render/src/pass/frame.rs, FrameFeatures): lavapipe runs every
// case of a switch on a uniform, so each pixel paid for all five curves.
override TONE_CURVE: u32 = 0u;
override ENCODE_SRGB: bool = false;
// The pass draws the scene behind transmissive surfaces (crates/render/src/pass/behind.rs)
// into a half-float target: linear radiance as is, without exposure, tone curve, clipping
// or encoding (three.js r187 renders its transmission target with NoToneMapping).
override HDR_OUTPUT: bool = false;

// The tone curve `curve` after `exposure`.
fn tone_map(c: vec3<f32>, exposure: f32, curve: u32) -> vec3<f32> {
    let x = c * exposure;
    switch curve {
        case 1u: { return tonemap_aces(x); }
        case 2u: { return saturate(tonemap_neutral(x)); }
        case 3u: { return tonemap_agx(x); }
        case 4u: { return saturate(x); }
        default: { return tonemap_narkowicz(x); }
    }
}

// Fraction of key light reaching a world-space point: 3x3 PCF over the shadow map — the
// mean of nine bilinear comparisons one texel apart, which weighs the 4x4 texels around
// the point by (1 - f, 1, 1, f) along each axis (f its position between texel centres).
// Read as four 2x2 gathers of comparisons and weighed here: the same value as the nine
// filtered taps (up to rounding) from 16 texel reads instead of 36, which on lavapipe
// made CesiumMan's default frame 15 % faster at 1024². Points outside the light's
// frustum are lit.
fn shadow_factor(map: texture_depth_2d, cmp: sampler_comparison, light_view_proj: mat4x4<f32>,
                 world: vec3<f32>, bias: f32) -> f32 {
    let clip = light_view_proj * vec4<f32>(world, 1.0);
    let ndc = clip.xyz / clip.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    let size = vec2<f32>(textureDimensions(map));
    let p = uv * size - 0.5;
    let base = floor(p);
    let f = p - base;
    let depth = ndc.z - bias;
    // Each gather at a texel corner compares the 2x2 texels around it: x (min u, max v),
    // y (max u, max v), z (max u, min v), w (min u, min v). Corners `base` and `base + 2`
    // cover columns and rows base - 1 ..= base + 2.
    let a = textureGatherCompare(map, cmp, base / size, depth);
    let b = textureGatherCompare(map, cmp, (base + vec2<f32>(2.0, 0.0)) / size, depth);
    let c = textureGatherCompare(map, cmp, (base + vec2<f32>(0.0, 2.0)) / size, depth);
    let d = textureGatherCompare(map, cmp, (base + vec2<f32>(2.0)) / size, depth);
    let g = 1.0 - f;
    let top = a.w * g.x + a.z + b.w + b.z * f.x;
    let upper = a.x * g.x + a.y + b.x + b.y * f.x;
    let lower = c.w * g.x + c.z + d.w + d.z * f.x;
    let bottom = c.x * g.x + c.y + d.x + d.y * f.x;
    let lit = top * g.y + upper + lower + bottom * f.y;
    let inside = all(uv >= vec2<f32>(0.0)) && all(uv <= vec2<f32>(1.0)) && ndc.z <= 1.0;
    return select(1.0, lit / 9.0, inside);
}

// Final colour for the target: exposed and tone mapped, and sRGB-encoded here when the
// target format does not do it.
fn output_color(linear: vec3<f32>, frame: Frame) -> vec3<f32> {
    if (HDR_OUTPUT) {
        return max(linear, vec3<f32>(0.0));
    }
    return output_unmapped(tone_map(linear, frame.floor.w, TONE_CURVE), frame);
}

// A linear colour for the target without exposure or tone curve, clipped to 0..=1.
fn output_unmapped(linear: vec3<f32>, frame: Frame) -> vec3<f32> {
    if (HDR_OUTPUT) {
        return max(linear, vec3<f32>(0.0));
    }
    let c = saturate(linear);
    if (ENCODE_SRGB) {
        return linear_to_srgb(c);
    }
    return c;
}

// A 0..=1 value written into the image as is (byte = round(255 * value)), whatever the
// target's encoding.
fn output_data(value: vec3<f32>, frame: Frame) -> vec3<f32> {
    let v = saturate(value);
    if (ENCODE_SRGB) {
        return v;
    }
    return srgb_to_linear(v);
}

// Equirectangular environment maps, three.js's layout: u = 0.5 looks towards +X, u grows
// towards +Z; v = 0 is the top row (+Y).
fn equirect_uv(d: vec3<f32>) -> vec2<f32> {
    let u = atan2(d.z, d.x) * (0.5 / PI) + 0.5;
    let v = 0.5 - asin(clamp(d.y, -1.0, 1.0)) / PI;
    return vec2<f32>(u, v);
}

// The unit direction at `uv` of an equirectangular map.
fn equirect_dir(uv: vec2<f32>) -> vec3<f32> {
    let phi = (uv.x - 0.5) * 2.0 * PI;
    let lat = (0.5 - uv.y) * PI;
    return vec3<f32>(cos(lat) * cos(phi), sin(lat), cos(lat) * sin(phi));
}

// A world direction turned into the environment map's frame: the map is turned by the
// angle whose cosine and sine are `cs` about +Y, so the direction turns back by it.
fn env_dir(d: vec3<f32>, cs: vec2<f32>) -> vec3<f32> {
    return vec3<f32>(cs.x * d.x - cs.y * d.z, d.y, cs.y * d.x + cs.x * d.z);
}
