// Shadow pass: depth only, skinned world-space vertices seen from the key light.

@group(0) @binding(0) var<uniform> frame: Frame;

@vertex
fn vs_shadow(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return frame.light_view_proj * vec4<f32>(position, 1.0);
}
