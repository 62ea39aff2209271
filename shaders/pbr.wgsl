// PBR pass: glTF metallic-roughness shading (GGX distribution, height-correlated Smith
// visibility, Schlick Fresnel) of skinned world-space vertices, lit by a shadowed key
// light and a fill light (the studio rig) or the file's KHR_lights_punctual lights (Lights,
// group 0 binding 3: light_at in common.wgsl), and a hemisphere ambient, exposed and tone
// mapped (Frame::modes.x); with an environment (Frame::env), its split-sum image-based
// light replaces the hemisphere ambient;
// KHR_materials_unlit materials show their base colour, exposed and tone mapped. The
// KHR_materials_* layers follow three.js r187's MeshPhysicalMaterial (the reference the
// tests measure against): ior and specular set the dielectric's F0/F90; clearcoat is a
// GGX layer (F0 0.04) on the geometry's or its own normal; sheen a Charlie layer with
// three.js r187's albedo fit and energy compensation; iridescence a thin film (Belcour-Barla 2017) mixed into the
// Fresnel term; anisotropy the anisotropic GGX for lights and a bent normal for the
// environment; transmission replaces the diffuse by what lies behind: the opaque scene
// (model, floor, sky or background) drawn before into `behind` (group 0 binding 9,
// crates/render/src/pass/behind.rs), read where the ray refracted once through the
// volume's thickness leaves it (thin-walled without a thickness), blurred by the
// roughness, attenuated by the volume (KHR_materials_volume: Beer-Lambert over the
// thickness), as three.js r187's transmission pass. Or one
// debug view (Frame::modes.y, ShadingView::shader_code) instead of the lighting; the skin
// views read the per-vertex skin data (weight of the shown joint, influence count, error
// flag) that crates/render/src/model/diagnostics.rs writes from the skinning inputs.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
// The file's punctual lights (--lights scene); count 0 otherwise.
@group(0) @binding(3) var<uniform> lights: Lights;
// Image-based lighting (--environment; used when ENVIRONMENT, frame.env.x > 0): diffuse irradiance,
// GGX-prefiltered specular levels and the split-sum BRDF table (ibl.wgsl).
@group(0) @binding(4) var env_irradiance: texture_2d<f32>;
@group(0) @binding(5) var env_specular: texture_2d<f32>;
@group(0) @binding(6) var env_brdf: texture_2d<f32>;
@group(0) @binding(7) var env_sampler: sampler;
// The opaque scene behind transmissive surfaces (premultiplied linear radiance, full mip
// chain; 1x1 transparent when the model has none) and its clamping sampler.
@group(0) @binding(9) var behind: texture_2d<f32>;
@group(0) @binding(10) var behind_sampler: sampler;

// The layers this pipeline runs (crates/render/src/model/materials.rs, LayerFeatures): a
// material without a layer gets a pipeline without its code, which lavapipe would otherwise
// run on every pixel (it executes both sides of a branch on a uniform).
override LAYER_TEXTURES: bool = true;
// The core textures the material binds (each fetched only then).
override BASE_TEXTURE: bool = true;
override MR_TEXTURE: bool = true;
override NORMAL_TEXTURE: bool = true;
override OCCLUSION_TEXTURE: bool = true;
override EMISSIVE_TEXTURE: bool = true;
override CLEARCOAT: bool = true;
override SHEEN: bool = true;
override IRIDESCENCE: bool = true;
override ANISOTROPY: bool = true;
override TRANSMISSION: bool = true;
// The material's alpha mode (0 opaque, 1 mask, 2 blend) and KHR_materials_unlit.
override ALPHA_MODE: u32 = 0u;
override UNLIT: bool = false;
// The frame's switches (crates/render/src/pass/frame.rs, FrameFeatures, from the same
// values as the Frame uniform): the shading view (Frame::modes.y), the key light's shadow
// map (flags.y), the environment (env.x > 0), the file's punctual lights (Lights::count),
// a perspective camera (eye.w).
override SHADING_VIEW: u32 = 0u;
override KEY_SHADOW: bool = true;
override ENVIRONMENT: bool = true;
override SCENE_LIGHTS: bool = true;
override PERSPECTIVE: bool = true;

@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var base_color_texture: texture_2d<f32>;
@group(1) @binding(2) var metallic_roughness_texture: texture_2d<f32>;
@group(1) @binding(3) var normal_texture: texture_2d<f32>;
@group(1) @binding(4) var occlusion_texture: texture_2d<f32>;
@group(1) @binding(5) var emissive_texture: texture_2d<f32>;
@group(1) @binding(6) var specular_texture: texture_2d<f32>;
@group(1) @binding(7) var specular_color_texture: texture_2d<f32>;
@group(1) @binding(8) var clearcoat_texture: texture_2d<f32>;
@group(1) @binding(9) var clearcoat_roughness_texture: texture_2d<f32>;
@group(1) @binding(10) var clearcoat_normal_texture: texture_2d<f32>;
@group(1) @binding(11) var sheen_color_texture: texture_2d<f32>;
@group(1) @binding(12) var sheen_roughness_texture: texture_2d<f32>;
@group(1) @binding(13) var transmission_texture: texture_2d<f32>;
@group(1) @binding(14) var thickness_texture: texture_2d<f32>;
@group(1) @binding(15) var iridescence_texture: texture_2d<f32>;
@group(1) @binding(16) var iridescence_thickness_texture: texture_2d<f32>;
@group(1) @binding(17) var anisotropy_texture: texture_2d<f32>;
@group(1) @binding(18) var base_color_sampler: sampler;
@group(1) @binding(19) var metallic_roughness_sampler: sampler;
@group(1) @binding(20) var normal_sampler: sampler;
@group(1) @binding(21) var occlusion_sampler: sampler;
@group(1) @binding(22) var emissive_sampler: sampler;
// One sampler for every layer texture (the first layer texture's; see materials.rs).
@group(1) @binding(23) var layer_sampler: sampler;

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

// A layer texture's texel, or white (the factor alone) without one. Reads of the uniform
// material keep the control flow uniform, as implicit-LOD sampling needs.
fn layer_tex(t: texture_2d<f32>, s: TextureSlot, uv0: vec2<f32>, uv1: vec2<f32>) -> vec4<f32> {
    if (LAYER_TEXTURES && has(s)) {
        return textureSample(t, layer_sampler, slot_uv(s, uv0, uv1));
    }
    return vec4<f32>(1.0);
}

// Everything about a shaded point that the lights need.
struct Surface {
    n: vec3<f32>,
    v: vec3<f32>,
    n_v: f32,
    // base × (1 - metallic)
    diffuse: vec3<f32>,
    f0: vec3<f32>,
    f90: vec3<f32>,
    roughness: f32,
    alpha: f32,
    // Iridescence weight and the film's Fresnel at n·v.
    irid: f32,
    irid_fresnel: vec3<f32>,
    // Anisotropy strength, direction (t) and its perpendicular (b) in the tangent plane,
    // and the roughness along t (alpha along b).
    aniso: f32,
    aniso_t: vec3<f32>,
    aniso_b: vec3<f32>,
    alpha_t: f32,
    clearcoat: f32,
    cc_n: vec3<f32>,
    cc_alpha: f32,
    sheen_color: vec3<f32>,
    sheen_roughness: f32,
    // The sheen's directional albedo towards the viewer (sheen_albedo at n·v), once per
    // pixel: every light and the environment use it.
    sheen_albedo_v: f32,
}

// What one light or the environment adds to each layer.
struct Lit {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
    sheen: vec3<f32>,
    clearcoat: vec3<f32>,
}

fn schlick(f0: vec3<f32>, f90: vec3<f32>, c: f32) -> vec3<f32> {
    return f0 + (f90 - f0) * pow(1.0 - clamp(c, 0.0, 1.0), 5.0);
}

fn d_ggx(n_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let dd = n_h * n_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * dd * dd);
}

// Height-correlated Smith visibility (G / (4 n·l n·v)).
fn vis_smith(n_l: f32, n_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    return 0.5 / max(n_l * sqrt(n_v * n_v * (1.0 - a2) + a2) + n_v * sqrt(n_l * n_l * (1.0 - a2) + a2), 1e-6);
}

// Anisotropic GGX distribution and visibility (Kulla-Conty / Filament, as three.js).
fn d_ggx_aniso(at: f32, ab: f32, n_h: f32, t_h: f32, b_h: f32) -> f32 {
    let a2 = at * ab;
    let d = vec3<f32>(ab * t_h, at * b_h, a2 * n_h);
    let w2 = a2 / max(dot(d, d), 1e-12);
    return a2 * w2 * w2 / PI;
}

fn vis_aniso(at: f32, ab: f32, t_v: f32, b_v: f32, t_l: f32, b_l: f32, n_v: f32, n_l: f32) -> f32 {
    let gv = n_l * length(vec3<f32>(at * t_v, ab * b_v, n_v));
    let gl = n_v * length(vec3<f32>(at * t_l, ab * b_l, n_l));
    return clamp(0.5 / max(gv + gl, 1e-6), 0.0, 1.0);
}

// Charlie sheen distribution (Estevez-Kulla) and Neubelt visibility.
fn d_charlie(roughness: f32, n_h: f32) -> f32 {
    let inv = 1.0 / (roughness * roughness);
    let sin2 = max(1.0 - n_h * n_h, 0.0078125);
    return (2.0 + inv) * pow(sin2, inv * 0.5) / (2.0 * PI);
}

fn vis_neubelt(n_v: f32, n_l: f32) -> f32 {
    return clamp(1.0 / (4.0 * (n_l + n_v - n_l * n_v)), 0.0, 1.0);
}

// Directional albedo of the Charlie sheen at n·v (three.js r187's IBLSheenBRDF: a curve
// fit of the Estevez-Kulla sheen integrated over the hemisphere): the share of uniform
// light the layer reflects, and takes from the layers below it.
fn sheen_albedo(n_v: f32, r: f32) -> f32 {
    let r2 = r * r;
    let r_inv = 1.0 / (r + 0.1);
    let a = -1.9362 + 1.0678 * r + 0.4573 * r2 - 0.8469 * r_inv;
    let b = -0.6014 + 0.5538 * r - 0.4670 * r2 - 0.1255 * r_inv;
    return clamp(exp(a * n_v + b), 0.0, 1.0);
}

// Thin-film iridescence (Belcour & Barla 2017, "A Practical Extension to Microfacet
// Theory for the Modeling of Varying Iridescence"; as the Khronos Sample Viewer and
// three.js evaluate it): the Fresnel reflectance of a film of `film_ior` and
// `thickness` nm over a base of reflectance `base_f0`, seen at cos θ = `cos1` from air.
fn iridescence_fresnel(film_ior_in: f32, cos1: f32, thickness: f32, base_f0: vec3<f32>) -> vec3<f32> {
    // The film fades to air as it gets thinner than 30 nm.
    let film_ior = mix(1.0, film_ior_in, smoothstep(0.0, 0.03, thickness));
    let sin2_sq = (1.0 / (film_ior * film_ior)) * (1.0 - cos1 * cos1);
    let cos2_sq = 1.0 - sin2_sq;
    if (cos2_sq < 0.0) {
        return vec3<f32>(1.0);
    }
    let cos2 = sqrt(cos2_sq);
    // First interface (air | film).
    let r0 = pow((film_ior - 1.0) / (film_ior + 1.0), 2.0);
    let r12 = r0 + (1.0 - r0) * pow(1.0 - cos1, 5.0);
    let t121 = 1.0 - r12;
    let phi12 = select(0.0, PI, film_ior < 1.0);
    let phi21 = PI - phi12;
    // Second interface (film | base): the base's IOR from its F0.
    let sq = sqrt(clamp(base_f0, vec3<f32>(0.0), vec3<f32>(0.9999)));
    let base_ior = (vec3<f32>(1.0) + sq) / (vec3<f32>(1.0) - sq);
    let r1 = pow((base_ior - vec3<f32>(film_ior)) / (base_ior + vec3<f32>(film_ior)), vec3<f32>(2.0));
    let r23 = r1 + (vec3<f32>(1.0) - r1) * pow(1.0 - cos2, 5.0);
    let phi23 = select(vec3<f32>(0.0), vec3<f32>(PI), base_ior < vec3<f32>(film_ior));
    // Phase shift and the compound terms.
    let opd = 2.0 * film_ior * thickness * cos2;
    let phi = vec3<f32>(phi21) + phi23;
    // (The lower clamp keeps the square root finite; at 1e-5, as the Sample Viewer has it, a
    // vanished film still added 0.006 to a 0.04 reflectance.)
    let r123 = clamp(r12 * r23, vec3<f32>(1e-12), vec3<f32>(0.9999));
    let sr123 = sqrt(r123);
    let rs = t121 * t121 * r23 / (vec3<f32>(1.0) - r123);
    var i = vec3<f32>(r12) + rs;
    var cm = rs - vec3<f32>(t121);
    for (var m = 1; m <= 2; m++) {
        cm *= sr123;
        i += cm * 2.0 * film_sensitivity(f32(m) * opd, f32(m) * phi);
    }
    return max(i, vec3<f32>(0.0));
}

// The spectral sensitivity of the film's interference, as Gaussian fits of the CIE XYZ
// curves in Fourier space, to linear Rec. 709.
fn film_sensitivity(opd: f32, shift: vec3<f32>) -> vec3<f32> {
    let phase = 2.0 * PI * opd * 1e-9;
    let val = vec3<f32>(5.4856e-13, 4.4201e-13, 5.2481e-13);
    let pos = vec3<f32>(1.6810e+06, 1.7953e+06, 2.2084e+06);
    let vr = vec3<f32>(4.3278e+09, 9.3046e+09, 6.6121e+09);
    var xyz = val * sqrt(2.0 * PI * vr) * cos(pos * phase + shift) * exp(-phase * phase * vr);
    xyz.x += 9.7470e-14 * sqrt(2.0 * PI * 4.5282e+09) * cos(2.2399e+06 * phase + shift.x)
        * exp(-4.5282e+09 * phase * phase);
    xyz /= 1.0685e-7;
    let to_rgb = mat3x3<f32>(
        vec3<f32>(3.2404542, -0.9692660, 0.0556434),
        vec3<f32>(-1.5371385, 1.8760108, -0.2040259),
        vec3<f32>(-0.4985314, 0.0415560, 1.0572252));
    return to_rgb * xyz;
}

// One light arriving along `l` with `radiance` (already shadowed).
fn direct(s: Surface, l: vec3<f32>, radiance: vec3<f32>) -> Lit {
    var out: Lit;
    let n_l = max(dot(s.n, l), 0.0);
    let h = normalize(l + s.v);
    let n_v = max(s.n_v, 1e-4);
    let n_h = max(dot(s.n, h), 0.0);
    let v_h = max(dot(s.v, h), 0.0);
    var f = schlick(s.f0, s.f90, v_h);
    f = mix(f, s.irid_fresnel, s.irid);
    var dv: f32;
    if (ANISOTROPY && s.aniso > 0.0) {
        dv = d_ggx_aniso(s.alpha_t, s.alpha, n_h, dot(s.aniso_t, h), dot(s.aniso_b, h))
            * vis_aniso(s.alpha_t, s.alpha, dot(s.aniso_t, s.v), dot(s.aniso_b, s.v),
                        dot(s.aniso_t, l), dot(s.aniso_b, l), n_v, n_l);
    } else {
        dv = d_ggx(n_h, s.alpha) * vis_smith(n_l, n_v, s.alpha);
    }
    let e = radiance * n_l;
    out.diffuse = (vec3<f32>(1.0) - f) * s.diffuse / PI * e;
    out.specular = f * dv * e;
    out.sheen = vec3<f32>(0.0);
    let sheen_max = max(s.sheen_color.r, max(s.sheen_color.g, s.sheen_color.b));
    if (SHEEN && sheen_max > 0.0) {
        out.sheen = s.sheen_color * d_charlie(s.sheen_roughness, n_h) * vis_neubelt(n_v, n_l) * e;
        // What the sheen reflects the layers below do not get (the larger of its albedo
        // towards the viewer and towards the light, as three.js r187).
        let albedo = max(s.sheen_albedo_v, sheen_albedo(n_l, s.sheen_roughness));
        let comp = 1.0 - sheen_max * albedo;
        out.diffuse *= comp;
        out.specular *= comp;
    }
    out.clearcoat = vec3<f32>(0.0);
    if (CLEARCOAT && s.clearcoat > 0.0) {
        let cn_l = max(dot(s.cc_n, l), 0.0);
        let cn_v = max(dot(s.cc_n, s.v), 1e-4);
        let cn_h = max(dot(s.cc_n, h), 0.0);
        let fc = schlick(vec3<f32>(0.04), vec3<f32>(1.0), v_h);
        out.clearcoat = fc * d_ggx(cn_h, s.cc_alpha) * vis_smith(cn_l, cn_v, s.cc_alpha) * radiance * cn_l;
    }
    return out;
}

// The environment's radiance towards `d` at `roughness` (its prefiltered level), or the
// hemisphere's without an environment.
fn radiance_from(d: vec3<f32>, roughness: f32) -> vec3<f32> {
    if (ENVIRONMENT) {
        // Levels 0 … env.w − 1 hold roughness 0, 0.2, …, 0.8; roughness 1 is the irradiance
        // map over π: for V = N the GGX lobe at α = 1 is the cosine lobe (its half-vectors
        // are cosine-distributed, so the light directions are uniform over the sphere and
        // weighted by n·l), and the irradiance map holds it at 32×16 where a sixth level
        // would have been 8×4 texels (too coarse: rough metals were 12 % off three.js).
        let uv = equirect_uv(env_dir(d, frame.env.yz));
        let top = frame.env.w - 1.0;
        let lod = roughness * frame.env.w;
        var c = textureSampleLevel(env_specular, env_sampler, uv, min(lod, top)).rgb;
        let t = clamp(lod - top, 0.0, 1.0);
        if (t > 0.0) {
            c = mix(c, textureSampleLevel(env_irradiance, env_sampler, uv, 0.0).rgb / PI, t);
        }
        return c * frame.env.x;
    }
    return mix(frame.ground_color.rgb, frame.sky_color.rgb, d.y * 0.5 + 0.5);
}

// The direction a GGX lobe of `roughness` about `n` reflects the most light from towards `v`:
// the mirror direction bent towards the normal by α = roughness² (Filament's
// getSpecularDominantDirection; three.js r187 bends by roughness⁴). A rough lobe's energy
// comes from nearer the normal than the mirror direction, most of all at grazing angles,
// where the mirror direction dips below the horizon. Against three.js
// (docs/threejs-comparison.md) it took RecursiveSkeletons' rough white metal from 0.236 to
// 0.116 mean FLIP and every other case but the Fox closer; roughness⁴ was closer on the Fox
// only.
fn dominant_direction(v: vec3<f32>, n: vec3<f32>, roughness: f32) -> vec3<f32> {
    return normalize(mix(reflect(-v, n), n, roughness * roughness));
}

// The split-sum table (scale, bias) at n·v and roughness.
fn env_brdf_at(n_v: f32, roughness: f32) -> vec2<f32> {
    // Clamped to the table's texel centres: the sampler wraps u.
    let lut_uv = clamp(vec2<f32>(n_v, roughness), vec2<f32>(0.5 / 64.0), vec2<f32>(1.0 - 0.5 / 64.0));
    return textureSampleLevel(env_brdf, env_sampler, lut_uv, 0.0).rg;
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
    var base_tex = vec4<f32>(1.0);
    if (BASE_TEXTURE) {
        base_tex = textureSample(base_color_texture, base_color_sampler,
                                 slot_uv(material.base_color_tex, in.uv0, in.uv1));
    }
    var mr_tex = vec4<f32>(1.0);
    if (MR_TEXTURE) {
        mr_tex = textureSample(metallic_roughness_texture, metallic_roughness_sampler,
                               slot_uv(material.metallic_roughness_tex, in.uv0, in.uv1));
    }
    var normal_tex = vec4<f32>(0.5, 0.5, 1.0, 1.0);
    if (NORMAL_TEXTURE) {
        normal_tex = textureSample(normal_texture, normal_sampler, n_uv);
    }
    var occlusion_tex = vec4<f32>(1.0);
    if (OCCLUSION_TEXTURE) {
        occlusion_tex = textureSample(occlusion_texture, occlusion_sampler,
                                      slot_uv(material.occlusion_tex, in.uv0, in.uv1));
    }
    var emissive_tex = vec4<f32>(1.0);
    if (EMISSIVE_TEXTURE) {
        emissive_tex = textureSample(emissive_texture, emissive_sampler,
                                     slot_uv(material.emissive_tex, in.uv0, in.uv1));
    }
    let specular_tex = layer_tex(specular_texture, material.specular_tex, in.uv0, in.uv1);
    let specular_color_tex = layer_tex(specular_color_texture, material.specular_color_tex, in.uv0, in.uv1);
    let clearcoat_tex = layer_tex(clearcoat_texture, material.clearcoat_tex, in.uv0, in.uv1);
    let clearcoat_roughness_tex = layer_tex(clearcoat_roughness_texture, material.clearcoat_roughness_tex, in.uv0, in.uv1);
    let clearcoat_normal_tex = layer_tex(clearcoat_normal_texture, material.clearcoat_normal_tex, in.uv0, in.uv1);
    let sheen_color_tex = layer_tex(sheen_color_texture, material.sheen_color_tex, in.uv0, in.uv1);
    let sheen_roughness_tex = layer_tex(sheen_roughness_texture, material.sheen_roughness_tex, in.uv0, in.uv1);
    let transmission_tex = layer_tex(transmission_texture, material.transmission_tex, in.uv0, in.uv1);
    let thickness_tex = layer_tex(thickness_texture, material.thickness_tex, in.uv0, in.uv1);
    let iridescence_tex = layer_tex(iridescence_texture, material.iridescence_tex, in.uv0, in.uv1);
    let iridescence_thickness_tex = layer_tex(iridescence_thickness_texture, material.iridescence_thickness_tex, in.uv0, in.uv1);
    let anisotropy_tex = layer_tex(anisotropy_texture, material.anisotropy_tex, in.uv0, in.uv1);

    var base = material.base_color * in.color;
    if (BASE_TEXTURE) {
        base *= base_tex;
    }
    var alpha = base.a;
    if (ALPHA_MODE == 1u) {
        if (alpha < material.alpha.y) {
            discard;
        }
        alpha = 1.0;
    } else if (ALPHA_MODE == 0u) {
        alpha = 1.0;
    }
    let view = SHADING_VIEW;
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
    if (MR_TEXTURE) {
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
    let geo_n = n;
    // The tangent frame (for the normal maps and anisotropy): the mesh's tangents, or
    // from screen-space derivatives of the normal texture's coordinates.
    var tt = normalize_or_zero(t - n * dot(n, t));
    var bt = cross(n, tt) * handed;
    let needs_frame = NORMAL_TEXTURE || has(material.clearcoat_normal_tex)
        || material.anisotropy.x > 0.0;
    if (dot(tt, tt) == 0.0 && needs_frame) {
        let det = duv_dx.x * duv_dy.y - duv_dy.x * duv_dx.y;
        let tg = (dp_dx * duv_dy.y - dp_dy * duv_dx.y) * select(1.0, 1.0 / det, abs(det) > 1e-20);
        tt = normalize_or_zero(tg - n * dot(n, tg));
        bt = cross(n, tt);
    }
    var shade_t = normalize_or_zero(t - n * dot(n, t));
    if (NORMAL_TEXTURE) {
        shade_t = tt;
        var tn = normal_tex.xyz * 2.0 - vec3<f32>(1.0);
        tn = vec3<f32>(tn.xy * material.params.z, tn.z);
        let mapped = normalize_or_zero(tt * tn.x + bt * tn.y + n * tn.z);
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
    if (OCCLUSION_TEXTURE) {
        occlusion = 1.0 + material.params.w * (occlusion_tex.r - 1.0);
    }
    if (view == VIEW_OCCLUSION) {
        return vec4<f32>(output_data(vec3<f32>(occlusion), frame), alpha);
    }
    var emissive = material.emissive.rgb;
    if (EMISSIVE_TEXTURE) {
        emissive *= emissive_tex.rgb;
    }
    if (view == VIEW_EMISSIVE) {
        return vec4<f32>(output_unmapped(emissive, frame), alpha);
    }
    if (UNLIT) {
        // KHR_materials_unlit
        return vec4<f32>(output_color(base.rgb, frame), alpha);
    }

    var s: Surface;
    if (PERSPECTIVE) {
        s.v = normalize(frame.eye.xyz - in.world);
    } else {
        s.v = -frame.view_dir.xyz;
    }
    let v = s.v;
    s.n = n;
    s.n_v = max(dot(n, v), 0.0);
    s.diffuse = base.rgb * (1.0 - metallic);
    // KHR_materials_ior and _specular: the dielectric's F0 is the IOR's, tinted by the
    // specular colour (at most 1) and scaled with F90 by the specular factor.
    let spec_weight = material.specular.w * specular_tex.a;
    let dielectric_f0 = min(vec3<f32>(material.ior.x) * material.specular.rgb * specular_color_tex.rgb,
                            vec3<f32>(1.0)) * spec_weight;
    s.f0 = mix(dielectric_f0, base.rgb, metallic);
    s.f90 = mix(vec3<f32>(spec_weight), vec3<f32>(1.0), metallic);
    s.roughness = roughness;
    s.alpha = roughness * roughness;
    // KHR_materials_iridescence
    s.irid = material.iridescence.x * iridescence_tex.r;
    s.irid_fresnel = s.f0;
    if (IRIDESCENCE && s.irid > 0.0) {
        var film = material.iridescence.w;
        if (has(material.iridescence_thickness_tex)) {
            film = mix(material.iridescence.z, material.iridescence.w, iridescence_thickness_tex.g);
        }
        s.irid_fresnel = iridescence_fresnel(material.iridescence.y, s.n_v, film, s.f0);
    }
    // KHR_materials_anisotropy: the direction in the tangent frame, rotated by the
    // material's rotation, its length the strength.
    let a_dir = material.anisotropy.yz;
    var av = a_dir * material.anisotropy.x;
    if (has(material.anisotropy_tex)) {
        let texel = normalize_or_zero(vec3<f32>(anisotropy_tex.rg * 2.0 - vec2<f32>(1.0), 0.0)).xy
            * anisotropy_tex.b;
        av = mat2x2<f32>(a_dir.x, a_dir.y, -a_dir.y, a_dir.x) * texel * material.anisotropy.x;
    }
    s.aniso = clamp(length(av), 0.0, 1.0);
    s.aniso_t = tt;
    s.aniso_b = bt;
    if (ANISOTROPY && s.aniso > 0.0) {
        let d = av / length(av);
        s.aniso_t = normalize_or_zero(tt * d.x + bt * d.y);
        s.aniso_b = normalize_or_zero(bt * d.x - tt * d.y);
        if (dot(s.aniso_t, s.aniso_t) == 0.0) {
            s.aniso = 0.0;
        }
    }
    s.alpha_t = mix(s.alpha, 1.0, s.aniso * s.aniso);
    // KHR_materials_clearcoat: its own normal map, else the geometry's normal.
    s.clearcoat = clamp(material.clearcoat.x * clearcoat_tex.r, 0.0, 1.0);
    let cc_roughness = clamp(material.clearcoat.y * clearcoat_roughness_tex.g, 0.03, 1.0);
    s.cc_alpha = cc_roughness * cc_roughness;
    s.cc_n = geo_n;
    if (has(material.clearcoat_normal_tex)) {
        var tn = clearcoat_normal_tex.xyz * 2.0 - vec3<f32>(1.0);
        tn = vec3<f32>(tn.xy * material.clearcoat.z, tn.z);
        let mapped = normalize_or_zero(tt * tn.x + bt * tn.y + geo_n * tn.z);
        if (dot(mapped, mapped) > 0.0) {
            s.cc_n = mapped;
        }
    }
    // KHR_materials_sheen
    s.sheen_color = max(material.sheen.rgb * sheen_color_tex.rgb, vec3<f32>(0.0));
    s.sheen_roughness = clamp(material.sheen.w * sheen_roughness_tex.a, 0.07, 1.0);
    s.sheen_albedo_v = 0.0;
    if (SHEEN) {
        s.sheen_albedo_v = sheen_albedo(s.n_v, s.sheen_roughness);
    }

    var shadow = 1.0;
    if (KEY_SHADOW) {
        let bias = 0.0015 * (1.0 + 2.0 * (1.0 - max(dot(n, frame.key_dir.xyz), 0.0)));
        shadow = shadow_factor(shadow_map, shadow_sampler, frame.light_view_proj, in.world, bias);
    }
    var lit = direct(s, frame.key_dir.xyz, frame.key_color.rgb * frame.key_dir.w * shadow);
    var add = direct(s, frame.fill_dir.xyz, frame.fill_color.rgb * frame.fill_dir.w);
    lit.diffuse += add.diffuse;
    lit.specular += add.specular;
    lit.sheen += add.sheen;
    lit.clearcoat += add.clearcoat;
    if (SCENE_LIGHTS) {
        for (var i = 0u; i < min(lights.count.x, 16u); i++) {
            let light = lights.lights[i];
            let arriving = light_at(light, in.world);
            add = direct(s, arriving.xyz, light.color.rgb * arriving.w);
            lit.diffuse += add.diffuse;
            lit.specular += add.specular;
            lit.sheen += add.sheen;
            lit.clearcoat += add.clearcoat;
        }
    }

    let n_v = s.n_v;
    let ab = env_brdf_at(n_v, roughness);
    let f0_ibl = mix(s.f0, schlick_to_f0(s.irid_fresnel, n_v), s.irid);
    // The specular share of the environment (split sum), for transmission's (1 - F).
    let fss_ess = f0_ibl * ab.x + s.f90 * ab.y;
    // Anisotropy bends the normal the environment is reflected about towards the
    // highlight's direction.
    var r_n = n;
    if (ANISOTROPY && s.aniso > 0.0) {
        let bent = normalize_or_zero(cross(cross(s.aniso_b, v), s.aniso_b));
        let k = pow(1.0 - s.aniso * (1.0 - roughness), 4.0);
        r_n = normalize_or_zero(mix(bent, n, k));
        if (dot(r_n, r_n) == 0.0) {
            r_n = n;
        }
    }
    let sheen_max = max(s.sheen_color.r, max(s.sheen_color.g, s.sheen_color.b));
    let sheen_on = SHEEN && sheen_max > 0.0;
    // The environment light the sheen reflects, taken from the layers below.
    var sheen_comp = 1.0;
    if (sheen_on) {
        sheen_comp = 1.0 - sheen_max * s.sheen_albedo_v;
    }
    // E / π: the cosine-weighted average radiance around the normal.
    var cosine_irradiance: vec3<f32>;
    if (ENVIRONMENT) {
        let irradiance = textureSampleLevel(env_irradiance, env_sampler,
                                            equirect_uv(env_dir(n, frame.env.yz)), 0.0).rgb;
        cosine_irradiance = irradiance / PI * frame.env.x;
        let prefiltered = radiance_from(dominant_direction(v, r_n, roughness), roughness);
        // Split sum with multiple-scattering compensation (Fdez-Agüera 2019, as three.js's
        // MeshStandardMaterial): the energy single-scattering GGX loses at high roughness
        // comes back as multiply scattered light, so a white metal under uniform light
        // reflects it all at any roughness. The diffuse is not reduced by the specular's
        // share: measured against three.js r187 (docs/threejs-comparison.md), reducing it
        // made every case 0.01-0.04 FLIP further off.
        let ems = 1.0 - (ab.x + ab.y);
        let f_avg = f0_ibl + (vec3<f32>(1.0) - f0_ibl) * (1.0 / 21.0);
        let fms_ems = ems * fss_ess * f_avg / (vec3<f32>(1.0) - ems * f_avg);
        // Occlusion darkens the environment's specular less than its diffuse where the
        // surface is smooth and seen head-on (Lagarde & de Rousiers 2014, "Moving
        // Frostbite to PBR"; three.js r187's computeSpecularOcclusion).
        let geo_n_v = clamp(dot(geo_n, v), 0.0, 1.0);
        let spec_occlusion = clamp(pow(geo_n_v + occlusion, exp2(-16.0 * roughness - 1.0))
                                   - 1.0 + occlusion, 0.0, 1.0);
        lit.specular += (prefiltered * fss_ess + fms_ems * cosine_irradiance) * spec_occlusion * sheen_comp;
        lit.diffuse += s.diffuse * cosine_irradiance * occlusion * sheen_comp;
    } else {
        cosine_irradiance = mix(frame.ground_color.rgb, frame.sky_color.rgb, n.y * 0.5 + 0.5);
        let spec_ambient = s.f0 + (max(vec3<f32>(1.0 - roughness), s.f0) - s.f0) * pow(1.0 - n_v, 5.0);
        lit.diffuse += cosine_irradiance * s.diffuse * occlusion * sheen_comp;
        lit.specular += cosine_irradiance * spec_ambient * (1.0 - 0.7 * roughness) * occlusion * sheen_comp;
    }
    if (sheen_on) {
        lit.sheen += cosine_irradiance * s.sheen_color * s.sheen_albedo_v * occlusion;
    }
    if (CLEARCOAT && s.clearcoat > 0.0) {
        let cn_v = max(dot(s.cc_n, v), 0.0);
        let cab = env_brdf_at(cn_v, cc_roughness);
        lit.clearcoat += radiance_from(dominant_direction(v, s.cc_n, cc_roughness), cc_roughness)
            * (0.04 * cab.x + cab.y) * occlusion;
    }
    // KHR_materials_transmission (+ _volume): what lies behind replaces the diffuse.
    let transmission = clamp(material.transmission.x * transmission_tex.r, 0.0, 1.0);
    if (TRANSMISSION && transmission > 0.0) {
        let ior = material.ior.y;
        let thickness = material.transmission.y * thickness_tex.g;
        // Where the ray refracted at this surface leaves the volume (thickness in world
        // units: the node's scale is not applied), on the target.
        var exit = in.world;
        if (thickness > 0.0) {
            exit += normalize_or_zero(refract(-v, n, 1.0 / ior)) * thickness;
        }
        let clip = frame.view_proj * vec4<f32>(exit, 1.0);
        let ndc = clip.xy / max(abs(clip.w), 1e-6) * sign(clip.w);
        let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        let t_roughness = roughness * clamp(ior * 2.0 - 2.0, 0.0, 1.0);
        let seen = textureSampleLevel(behind, behind_sampler, uv,
                                      log2(frame.viewport.x) * t_roughness);
        var transmittance = base.rgb * (1.0 - metallic);
        if (material.transmission.z > 0.0 && thickness > 0.0) {
            transmittance *= pow(max(material.attenuation.rgb, vec3<f32>(1e-6)),
                                 vec3<f32>(thickness / material.transmission.z));
        }
        let transmitted = (vec3<f32>(1.0) - fss_ess) * seen.rgb * transmittance;
        lit.diffuse = mix(lit.diffuse, transmitted, transmission);
        // The less gets through, the more the surface covers a transparent background.
        let through = (transmittance.r + transmittance.g + transmittance.b) / 3.0;
        alpha *= mix(1.0, 1.0 - (1.0 - seen.a) * through, transmission);
    }

    var color = lit.diffuse + lit.specular + emissive;
    if (sheen_on) {
        color += lit.sheen;
    }
    if (CLEARCOAT && s.clearcoat > 0.0) {
        let fc = schlick(vec3<f32>(0.04), vec3<f32>(1.0), max(dot(s.cc_n, v), 0.0));
        color = color * (vec3<f32>(1.0) - s.clearcoat * fc) + s.clearcoat * lit.clearcoat;
    }

    return vec4<f32>(output_color(color, frame), alpha);
}

// The F0 that Schlick's curve needs to reach `f` at cos θ = `c` with F90 = 1.
fn schlick_to_f0(f: vec3<f32>, c: f32) -> vec3<f32> {
    let x5 = pow(clamp(1.0 - c, 0.0, 0.9999), 5.0);
    return (f - vec3<f32>(x5)) / (1.0 - x5);
}
