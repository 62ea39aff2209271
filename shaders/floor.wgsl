// Floor pass: a disc-shaped quad at the model's lowest point with a procedural grid, the
// key light's shadow (or the file's punctual lights, unshadowed) and a soft contact shadow
// under the model's footprint, fading out at its rim. Drawn after opaque geometry, alpha
// blended.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
@group(0) @binding(3) var<uniform> lights: Lights;
// The frame's switches (crates/render/src/pass/frame.rs, FrameFeatures): the key light's
// shadow map (Frame::flags.y) and the file's punctual lights (Lights::count).
override KEY_SHADOW: bool = true;
override SCENE_LIGHTS: bool = true;

struct FloorOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
}

@vertex
fn vs_floor(@builtin(vertex_index) i: u32) -> FloorOut {
    // Two triangles (CCW seen from above) covering the floor square.
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(1.0, -1.0),
    );
    let c = corners[i];
    let world = vec3<f32>(frame.footprint.x + c.x * frame.floor.z, frame.floor.x,
                          frame.footprint.y + c.y * frame.floor.z);
    var out: FloorOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    return out;
}

@fragment
fn fs_floor(in: FloorOut) -> @location(0) vec4<f32> {
    let cell = frame.floor.y;
    let coord = in.world.xz / cell;
    let width = max(fwidth(coord), vec2<f32>(1e-6));
    let dist_to_line = abs(fract(coord - 0.5) - 0.5) / width;
    let line = 1.0 - min(min(dist_to_line.x, dist_to_line.y), 1.0);
    // Major lines every 5 cells.
    let major_coord = coord / 5.0;
    let major_dist = abs(fract(major_coord - 0.5) - 0.5) / max(fwidth(major_coord), vec2<f32>(1e-6));
    let major = 1.0 - min(min(major_dist.x, major_dist.y), 1.0);

    var shadow = 1.0;
    if (KEY_SHADOW) {
        shadow = shadow_factor(shadow_map, shadow_sampler, frame.light_view_proj, in.world, 0.002);
    }
    // Contact shadow: an ellipse a little larger than the footprint, darkest at its centre.
    let rel = (in.world.xz - frame.footprint.xy) / max(frame.footprint.zw * 1.3, vec2<f32>(1e-4));
    let contact = 1.0 - 0.45 * (1.0 - smoothstep(0.0, 1.0, length(rel)));

    let albedo = mix(vec3<f32>(0.36), vec3<f32>(0.22), max(line * 0.6, major * 0.9));
    let up = vec3<f32>(0.0, 1.0, 0.0);
    let key = max(dot(up, frame.key_dir.xyz), 0.0) * frame.key_dir.w * frame.key_color.rgb * shadow;
    let fill = max(dot(up, frame.fill_dir.xyz), 0.0) * frame.fill_dir.w * frame.fill_color.rgb;
    var scene = vec3<f32>(0.0);
    if (SCENE_LIGHTS) {
        for (var i = 0u; i < min(lights.count.x, 16u); i++) {
            let arriving = light_at(lights.lights[i], in.world);
            scene += max(arriving.y, 0.0) * arriving.w * lights.lights[i].color.rgb;
        }
    }
    let color = albedo / PI * (key + fill + scene) + albedo * frame.sky_color.rgb;

    let r = length(in.world.xz - frame.footprint.xy) / frame.floor.z;
    let fade = 1.0 - smoothstep(0.55, 1.0, r);
    return vec4<f32>(output_color(color * contact, frame), fade);
}
