// Overlay pass: bones, joint-local axes, IK chains and bounds as screen-space quads of a
// given pixel width, joints and targets as round dots, joint names as pixel rectangles. Drawn twice after the model: once
// where it is hidden (depth test GREATER, faded, OCCLUDED = true), once where it is visible
// (LESS_EQUAL), so the rig reads without ever vanishing behind the mesh.

override OCCLUDED: bool = false;

@group(0) @binding(0) var<uniform> frame: Frame;

struct SegmentIn {
    @location(0) a: vec3<f32>,
    @location(1) b: vec3<f32>,
    @location(2) color: vec4<f32>,
    // y: 0 for a line (x: width in pixels), 1 for a dot (a == b; x: diameter), 2 for a
    // screen rectangle anchored at a (b = x, y, width and style.x = height, pixels, y up),
    // 3 for the same anchored at the image's top-left corner, in front of everything
    @location(3) style: vec2<f32>,
}

struct OverlayOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
    // quad-local coordinates in [-1, 1], for round dots
    @location(1) local: vec2<f32>,
    @location(2) @interpolate(flat) dot_flag: f32,
}

@vertex
fn vs_overlay(@builtin(vertex_index) i: u32, s: SegmentIn) -> OverlayOut {
    // quad corners: (end, side), two triangles
    var ends = array<f32, 6>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0);
    var sides = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let end = ends[i];
    let side = sides[i];
    let ca = frame.view_proj * vec4<f32>(s.a, 1.0);
    if (s.style.y > 1.5) {
        // Snap the anchor to a pixel corner so text stays crisp.
        var w = max(ca.w, 1e-5);
        var anchor = floor(ca.xy / w * frame.viewport.xy * 0.5);
        var z = ca.z;
        let on_screen = s.style.y > 2.5;
        if (on_screen) {
            w = 1.0;
            anchor = vec2<f32>(-0.5, 0.5) * frame.viewport.xy;
            z = 0.0;
        }
        let corner = anchor + vec2<f32>(s.b.x + end * s.b.z, s.b.y - (side * 0.5 + 0.5) * s.style.x);
        var rect: OverlayOut;
        rect.clip = vec4<f32>(corner * frame.viewport.zw * 2.0 * w, z, w);
        if (ca.w <= 0.0 && !on_screen) {
            rect.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0); // behind the eye: outside the view
        }
        rect.color = s.color;
        rect.local = vec2<f32>(0.0, 0.0);
        rect.dot_flag = 2.0;
        return rect;
    }
    let cb = frame.view_proj * vec4<f32>(s.b, 1.0);
    let wa = max(ca.w, 1e-5);
    let wb = max(cb.w, 1e-5);
    let pa = ca.xy / wa * frame.viewport.xy * 0.5;
    let pb = cb.xy / wb * frame.viewport.xy * 0.5;
    var dir = pb - pa;
    if (s.style.y > 0.5 || dot(dir, dir) < 1e-8) {
        dir = vec2<f32>(1.0, 0.0);
    } else {
        dir = normalize(dir);
    }
    let perp = vec2<f32>(-dir.y, dir.x);
    let half_w = s.style.x * 0.5;
    var offset = perp * side * half_w;
    var local = vec2<f32>(end * 2.0 - 1.0, side);
    if (s.style.y > 0.5) {
        // a square around the point: end picks -x / +x
        offset += dir * (end * 2.0 - 1.0) * half_w;
    }
    let c = select(ca, cb, end > 0.5);
    let w = select(wa, wb, end > 0.5);
    var out: OverlayOut;
    out.clip = vec4<f32>(c.xy + offset * frame.viewport.zw * 2.0 * w, c.z, c.w);
    out.color = s.color;
    out.local = local;
    out.dot_flag = s.style.y;
    return out;
}

@fragment
fn fs_overlay(in: OverlayOut) -> @location(0) vec4<f32> {
    if (abs(in.dot_flag - 1.0) < 0.5 && dot(in.local, in.local) > 1.0) {
        discard;
    }
    var a = in.color.a;
    if (OCCLUDED) {
        a *= 0.3;
    }
    var rgb = in.color.rgb;
    if (frame.flags.x == 1u) {
        rgb = linear_to_srgb(rgb);
    }
    return vec4<f32>(rgb, a);
}
