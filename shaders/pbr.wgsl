// PBR pass: glTF metallic-roughness shading (GGX distribution, height-correlated Smith
// visibility, Schlick Fresnel) of skinned world-space vertices, lit by a shadowed key
// light and a fill light (the studio rig) or the file's KHR_lights_punctual lights (Lights,
// group 0 binding 3: light_at in common.wgsl), and a hemisphere ambient, exposed and tone
// mapped (Frame::modes.x); with an environment (Frame::env), its split-sum image-based
// light replaces the hemisphere ambient;
// KHR_materials_unlit materials show their base colour, exposed and tone mapped. Or one
// debug view (Frame::modes.y, ShadingView::shader_code) instead of the lighting; the skin
// views read the per-vertex skin data (weight of the shown joint, influence count, error
// flag) that crates/render/src/model/diagnostics.rs writes from the skinning inputs.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
// The file's punctual lights (--lights scene); count 0 otherwise.
@group(0) @binding(3) var<uniform> lights: Lights;
// Image-based lighting (--environment; used when frame.env.x > 0): diffuse irradiance,
// GGX-prefiltered specular levels and the split-sum BRDF table (ibl.wgsl).
@group(0) @binding(4) var env_irradiance: texture_2d<f32>;
@group(0) @binding(5) var env_specular: texture_2d<f32>;
@group(0) @binding(6) var env_brdf: texture_2d<f32>;
@group(0) @binding(7) var env_sampler: sampler;

@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var base_color_texture: texture_2d<f32>;
@group(1) @binding(2) var metallic_roughness_texture: texture_2d<f32>;
@group(1) @binding(3) var normal_texture: texture_2d<f32>;
@group(1) @binding(4) var occlusion_texture: texture_2d<f32>;
@group(1) @binding(5) var emissive_texture: texture_2d<f32>;
@group(1) @binding(6) var base_color_sampler: sampler;
@group(1) @binding(7) var metallic_roughness_sampler: sampler;
@group(1) @binding(8) var normal_sampler: sampler;
@group(1) @binding(9) var occlusion_sampler: sampler;
@group(1) @binding(10) var emissive_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
    // x: weight of the shown joint, y: non-zero influences, z: 1 for bad weights
    @location(6) skin: vec4<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv0: vec2<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
    @location(6) skin: vec4<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = frame.view_proj * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.tangent = v.tangent;
    out.uv0 = v.uv0;
    out.uv1 = v.uv1;
    out.color = v.color;
    out.skin = v.skin;
    return out;
}

// Shading views (ShadingView::shader_code); 0 is lit.
const VIEW_BASE_COLOR: u32 = 1u;
const VIEW_NORMALS: u32 = 2u;
const VIEW_TANGENTS: u32 = 3u;
const VIEW_UV0: u32 = 4u;
const VIEW_METALLIC: u32 = 5u;
const VIEW_ROUGHNESS: u32 = 6u;
const VIEW_OCCLUSION: u32 = 7u;
const VIEW_EMISSIVE: u32 = 8u;
const VIEW_WEIGHTS: u32 = 9u;
const VIEW_INFLUENCES: u32 = 10u;
const VIEW_WEIGHT_ERRORS: u32 = 11u;

// The skin views' colours as written into the image; the same tables as
// crates/render/src/shading.rs (WEIGHT_STOPS, INFLUENCE_COLORS, WEIGHT_ERROR_COLOR,
// WEIGHT_OK_COLOR).
const WEIGHT_STOPS = array<vec3<f32>, 5>(
    vec3<f32>(0.05, 0.05, 0.45),
    vec3<f32>(0.0, 0.45, 1.0),
    vec3<f32>(0.1, 0.8, 0.25),
    vec3<f32>(1.0, 0.85, 0.0),
    vec3<f32>(0.9, 0.05, 0.05));
const INFLUENCE_COLORS = array<vec3<f32>, 9>(
    vec3<f32>(0.2, 0.2, 0.2),
    vec3<f32>(0.0, 0.35, 1.0),
    vec3<f32>(0.0, 0.75, 0.75),
    vec3<f32>(0.15, 0.8, 0.15),
    vec3<f32>(1.0, 0.85, 0.0),
    vec3<f32>(1.0, 0.5, 0.0),
    vec3<f32>(0.9, 0.05, 0.05),
    vec3<f32>(0.85, 0.0, 0.85),
    vec3<f32>(1.0, 1.0, 1.0));
const WEIGHT_ERROR_COLOR = vec3<f32>(1.0, 0.0, 0.0);
const WEIGHT_OK_COLOR = vec3<f32>(128.0 / 255.0);

// The colour of a skin view (`view` one of VIEW_WEIGHTS, VIEW_INFLUENCES,
// VIEW_WEIGHT_ERRORS) for the interpolated skin data.
fn skin_view_color(view: u32, skin: vec4<f32>) -> vec3<f32> {
    if (view == VIEW_WEIGHTS) {
        let x = clamp(skin.x, 0.0, 1.0) * 4.0;
        let i = min(u32(floor(x)), 3u);
        var stops = WEIGHT_STOPS;
        return mix(stops[i], stops[i + 1u], x - f32(i));
    }
    if (view == VIEW_INFLUENCES) {
        var colors = INFLUENCE_COLORS;
        return colors[min(u32(round(max(skin.y, 0.0))), 8u)];
    }
    return select(WEIGHT_OK_COLOR, WEIGHT_ERROR_COLOR, skin.z > 0.5);
}

fn slot_uv(s: TextureSlot, uv0: vec2<f32>, uv1: vec2<f32>) -> vec2<f32> {
    let uv = vec3<f32>(select(uv0, uv1, s.row0.w > 0.5), 1.0);
    return vec2<f32>(dot(s.row0.xyz, uv), dot(s.row1.xyz, uv));
}

fn has(s: TextureSlot) -> bool {
    return s.row1.w > 0.5;
}

fn brdf(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, diffuse: vec3<f32>, f0: vec3<f32>, alpha: f32) -> vec3<f32> {
    let h = normalize(l + v);
    let n_l = max(dot(n, l), 0.0);
    let n_v = max(dot(n, v), 1e-4);
    let n_h = max(dot(n, h), 0.0);
    let v_h = max(dot(v, h), 0.0);
    let a2 = alpha * alpha;
    let dd = n_h * n_h * (a2 - 1.0) + 1.0;
    let d = a2 / (PI * dd * dd);
    let vis = 0.5 / max(n_l * sqrt(n_v * n_v * (1.0 - a2) + a2) + n_v * sqrt(n_l * n_l * (1.0 - a2) + a2), 1e-6);
    let f = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - v_h, 5.0);
    let kd = (vec3<f32>(1.0) - f) * diffuse / PI;
    return (kd + f * d * vis) * n_l;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Everything that needs derivatives or implicit-LOD sampling runs first, in uniform
    // control flow.
    let dp_dx = dpdx(in.world);
    let dp_dy = dpdy(in.world);
    let n_uv = slot_uv(material.normal_tex, in.uv0, in.uv1);
    let duv_dx = dpdx(n_uv);
    let duv_dy = dpdy(n_uv);
    let base_tex = textureSample(base_color_texture, base_color_sampler,
                                 slot_uv(material.base_color_tex, in.uv0, in.uv1));
    let mr_tex = textureSample(metallic_roughness_texture, metallic_roughness_sampler,
                               slot_uv(material.metallic_roughness_tex, in.uv0, in.uv1));
    let normal_tex = textureSample(normal_texture, normal_sampler, n_uv);
    let occlusion_tex = textureSample(occlusion_texture, occlusion_sampler,
                                      slot_uv(material.occlusion_tex, in.uv0, in.uv1));
    let emissive_tex = textureSample(emissive_texture, emissive_sampler,
                                     slot_uv(material.emissive_tex, in.uv0, in.uv1));

    var base = material.base_color * in.color;
    if (has(material.base_color_tex)) {
        base *= base_tex;
    }
    var alpha = base.a;
    let mode = u32(material.alpha.x);
    if (mode == 1u) {
        if (alpha < material.alpha.y) {
            discard;
        }
        alpha = 1.0;
    } else if (mode == 0u) {
        alpha = 1.0;
    }
    let view = frame.modes.y;
    if (view >= VIEW_WEIGHTS && view <= VIEW_WEIGHT_ERRORS) {
        return vec4<f32>(output_data(skin_view_color(view, in.skin), frame), 1.0);
    }
    if (view == VIEW_BASE_COLOR) {
        return vec4<f32>(output_unmapped(base.rgb, frame), alpha);
    }
    if (view == VIEW_UV0) {
        return vec4<f32>(output_data(vec3<f32>(in.uv0, 0.0), frame), alpha);
    }

    var metallic = material.params.x;
    var roughness = material.params.y;
    if (has(material.metallic_roughness_tex)) {
        metallic *= mr_tex.b;
        roughness *= mr_tex.g;
    }
    if (view == VIEW_METALLIC) {
        return vec4<f32>(output_data(vec3<f32>(metallic), frame), alpha);
    }
    if (view == VIEW_ROUGHNESS) {
        return vec4<f32>(output_data(vec3<f32>(roughness), frame), alpha);
    }
    roughness = clamp(roughness, 0.03, 1.0);

    // Geometric normal: the interpolated one, or flat from derivatives when the mesh has
    // none; facing the viewer on back faces of double-sided materials.
    // Framebuffer y points down, so this cross product faces the viewer; it is turned
    // away on back faces so that the flip below turns it back.
    let flat_n = normalize(cross(dp_dy, dp_dx));
    var n = normalize_or_zero(in.normal);
    if (dot(n, n) == 0.0) {
        n = select(-flat_n, flat_n, front);
    }
    var t = in.tangent.xyz;
    var handed = select(1.0, -1.0, in.tangent.w < 0.0);
    if (!front) {
        n = -n;
        t = -t;
        handed = -handed;
    }
    var shade_t = normalize_or_zero(t - n * dot(n, t));
    if (has(material.normal_tex)) {
        var tt = shade_t;
        var b = cross(n, tt) * handed;
        if (dot(tt, tt) == 0.0) {
            // No usable tangent: build the frame from screen-space derivatives.
            let det = duv_dx.x * duv_dy.y - duv_dy.x * duv_dx.y;
            let tg = (dp_dx * duv_dy.y - dp_dy * duv_dx.y) * select(1.0, 1.0 / det, abs(det) > 1e-20);
            tt = normalize_or_zero(tg - n * dot(n, tg));
            b = cross(n, tt);
        }
        shade_t = tt;
        var tn = normal_tex.xyz * 2.0 - vec3<f32>(1.0);
        tn = vec3<f32>(tn.xy * material.params.z, tn.z);
        let mapped = normalize_or_zero(tt * tn.x + b * tn.y + n * tn.z);
        if (dot(mapped, mapped) > 0.0) {
            n = mapped;
        }
    }

    if (view == VIEW_NORMALS) {
        return vec4<f32>(output_data(n * 0.5 + 0.5, frame), alpha);
    }
    if (view == VIEW_TANGENTS) {
        let shown = select(shade_t * 0.5 + 0.5, vec3<f32>(0.0), dot(shade_t, shade_t) == 0.0);
        return vec4<f32>(output_data(shown, frame), alpha);
    }

    var occlusion = 1.0;
    if (has(material.occlusion_tex)) {
        occlusion = 1.0 + material.params.w * (occlusion_tex.r - 1.0);
    }
    if (view == VIEW_OCCLUSION) {
        return vec4<f32>(output_data(vec3<f32>(occlusion), frame), alpha);
    }
    var emissive = material.emissive.rgb;
    if (has(material.emissive_tex)) {
        emissive *= emissive_tex.rgb;
    }
    if (view == VIEW_EMISSIVE) {
        return vec4<f32>(output_unmapped(emissive, frame), alpha);
    }
    if (material.alpha.w > 0.5) {
        // KHR_materials_unlit
        return vec4<f32>(output_color(base.rgb, frame), alpha);
    }

    var v: vec3<f32>;
    if (frame.eye.w > 0.5) {
        v = normalize(frame.eye.xyz - in.world);
    } else {
        v = -frame.view_dir.xyz;
    }

    let diffuse = base.rgb * (1.0 - metallic);
    let f0 = mix(vec3<f32>(0.04), base.rgb, metallic);
    let a = roughness * roughness;

    var shadow = 1.0;
    if (frame.flags.y == 1u) {
        let bias = 0.0015 * (1.0 + 2.0 * (1.0 - max(dot(n, frame.key_dir.xyz), 0.0)));
        shadow = shadow_factor(shadow_map, shadow_sampler, frame.light_view_proj, in.world, bias);
    }
    var color = brdf(n, v, frame.key_dir.xyz, diffuse, f0, a) * frame.key_color.rgb * frame.key_dir.w * shadow;
    color += brdf(n, v, frame.fill_dir.xyz, diffuse, f0, a) * frame.fill_color.rgb * frame.fill_dir.w;
    for (var i = 0u; i < min(lights.count.x, 16u); i++) {
        let light = lights.lights[i];
        let arriving = light_at(light, in.world);
        color += brdf(n, v, arriving.xyz, diffuse, f0, a) * light.color.rgb * arriving.w;
    }

    let n_v = max(dot(n, v), 0.0);
    if (frame.env.x > 0.0) {
        let cs = frame.env.yz;
        let irradiance = textureSampleLevel(env_irradiance, env_sampler,
                                            equirect_uv(env_dir(n, cs)), 0.0).rgb;
        let r = reflect(-v, n);
        let lod = roughness * (frame.env.w - 1.0);
        let prefiltered = textureSampleLevel(env_specular, env_sampler,
                                             equirect_uv(env_dir(r, cs)), lod).rgb;
        // Clamped to the table's texel centres: the sampler wraps u.
        let lut_uv = clamp(vec2<f32>(n_v, roughness), vec2<f32>(0.5 / 64.0), vec2<f32>(1.0 - 0.5 / 64.0));
        let ab = textureSampleLevel(env_brdf, env_sampler, lut_uv, 0.0).rg;
        // Split sum with multiple-scattering compensation (Fdez-Agüera 2019, as three.js's
        // MeshStandardMaterial): the energy single-scattering GGX loses at high roughness
        // comes back as multiply scattered light, so a white metal under uniform light
        // reflects it all at any roughness. The diffuse is not reduced by the specular's
        // share: measured against three.js r187 (docs/threejs-comparison.md), reducing it
        // made every case 0.01-0.04 FLIP further off.
        let fss_ess = f0 * ab.x + ab.y;
        let ems = 1.0 - (ab.x + ab.y);
        let f_avg = f0 + (vec3<f32>(1.0) - f0) * (1.0 / 21.0);
        let fms_ems = ems * fss_ess * f_avg / (vec3<f32>(1.0) - ems * f_avg);
        let total = fss_ess + fms_ems;
        let kd = diffuse;
        let cosine_irradiance = irradiance / PI;
        color += (prefiltered * fss_ess + (fms_ems + kd) * cosine_irradiance)
            * occlusion * frame.env.x;
    } else {
        let hemi = mix(frame.ground_color.rgb, frame.sky_color.rgb, n.y * 0.5 + 0.5);
        let spec_ambient = f0 + (max(vec3<f32>(1.0 - roughness), f0) - f0) * pow(1.0 - n_v, 5.0);
        color += hemi * (diffuse + spec_ambient * (1.0 - 0.7 * roughness)) * occlusion;
    }

    color += emissive;

    return vec4<f32>(output_color(color, frame), alpha);
}
