// Mesh lines: the wireframe (every triangle edge) and the vertex normals of the skinned
// mesh, pulled straight from the skinning pass's output and the index buffer, drawn as
// screen-space quads of a given pixel width over the shaded model.
//   wireframe: one instance per triangle, 18 vertices (3 edges × 2 triangles)
//   normals:   one instance per vertex, 6 vertices (one line, position → position + n·len)

override NORMALS: bool = false;

@group(0) @binding(0) var<uniform> frame: Frame;

struct LineParams {
    wire_color: vec4<f32>,
    normal_color: vec4<f32>,
    // x: normal length (metres); y: line width (pixels)
    sizes: vec4<f32>,
}

@group(1) @binding(0) var<uniform> params: LineParams;
@group(2) @binding(0) var<storage, read> vertices: array<Vertex>;
@group(2) @binding(1) var<storage, read> indices: array<u32>;

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
}

// One corner of a quad `width` pixels wide around the screen-space segment a → b.
fn line_corner(a: vec3<f32>, b: vec3<f32>, corner: u32, width: f32) -> vec4<f32> {
    var ends = array<f32, 6>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0);
    var sides = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let ca = frame.view_proj * vec4<f32>(a, 1.0);
    let cb = frame.view_proj * vec4<f32>(b, 1.0);
    let wa = max(ca.w, 1e-5);
    let wb = max(cb.w, 1e-5);
    let pa = ca.xy / wa * frame.viewport.xy * 0.5;
    let pb = cb.xy / wb * frame.viewport.xy * 0.5;
    var dir = pb - pa;
    if (dot(dir, dir) < 1e-8) {
        dir = vec2<f32>(1.0, 0.0);
    } else {
        dir = normalize(dir);
    }
    let perp = vec2<f32>(-dir.y, dir.x);
    let offset = perp * sides[corner] * width * 0.5;
    let end = ends[corner] > 0.5;
    let c = select(ca, cb, end);
    let w = select(wa, wb, end);
    // Pulled a little towards the eye so lines on the surface win the depth test.
    return vec4<f32>(c.xy + offset * frame.viewport.zw * 2.0 * w, c.z - 2e-4 * c.w, c.w);
}

@vertex
fn vs_lines(@builtin(vertex_index) i: u32, @builtin(instance_index) n: u32) -> LineOut {
    var out: LineOut;
    let width = params.sizes.y;
    if (NORMALS) {
        let v = vertices[n];
        let p = v.position.xyz;
        out.clip = line_corner(p, p + v.normal.xyz * params.sizes.x, i, width);
        out.color = params.normal_color;
    } else {
        let edge = i / 6u;
        let a = indices[3u * n + edge];
        let b = indices[3u * n + (edge + 1u) % 3u];
        out.clip = line_corner(vertices[a].position.xyz, vertices[b].position.xyz, i % 6u, width);
        out.color = params.wire_color;
    }
    return out;
}

@fragment
fn fs_lines(in: LineOut) -> @location(0) vec4<f32> {
    var rgb = in.color.rgb;
    if (frame.flags.x == 1u) {
        rgb = linear_to_srgb(rgb);
    }
    return vec4<f32>(rgb, in.color.a);
}
