// Skinning pass: morph targets, then linear blend skinning with any number of influences,
// one invocation per vertex. Rigid instances (influences_per_vertex == 0) are moved by
// `params.model` instead. Output is world space, read by the draw passes as a vertex buffer.
//
// Matches puppetry_rig::skinning::{apply_morph, skin}: weights that do not sum to 1 are
// renormalised; a vertex whose weights are all zero, or that names a joint past the skin,
// keeps its (morphed) input; normals use the inverse-transpose of the blended matrix.

@group(0) @binding(0) var<uniform> params: SkinParams;
@group(0) @binding(1) var<storage, read> base_vertices: array<Vertex>;
// influences_per_vertex slots per vertex, vertex-major
@group(0) @binding(2) var<storage, read> influences: array<Influence>;
// target-major: delta of vertex v in target t at t * vertex_count + v
@group(0) @binding(3) var<storage, read> deltas: array<Vertex>;
@group(0) @binding(4) var<storage, read> morph_weights: array<f32>;
// world-space joint matrices: world[joint] * inverse_bind
@group(0) @binding(5) var<storage, read> joint_matrices: array<mat4x4<f32>>;
@group(0) @binding(6) var<storage, read_write> out_vertices: array<Vertex>;

// (M^-1)^T of a 3x3 matrix, or zero when M is singular.
fn inverse_transpose(m: mat3x3<f32>) -> mat3x3<f32> {
    let c0 = cross(m[1], m[2]);
    let c1 = cross(m[2], m[0]);
    let c2 = cross(m[0], m[1]);
    let det = dot(m[0], c0);
    if (det == 0.0) {
        return mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    }
    return mat3x3<f32>(c0, c1, c2) * (1.0 / det);
}

@compute @workgroup_size(64)
fn skin_main(@builtin(global_invocation_id) id: vec3<u32>) {
    let v = id.x;
    let n_verts = params.vertex_count;
    if (v >= n_verts) {
        return;
    }
    let src = base_vertices[v];
    var p = src.position.xyz;
    var n = src.normal.xyz;
    var t = src.tangent;
    for (var i = 0u; i < params.target_count; i++) {
        let w = morph_weights[i];
        if (w != 0.0) {
            let d = deltas[i * n_verts + v];
            p += d.position.xyz * w;
            n += d.normal.xyz * w;
            t = vec4<f32>(t.xyz + d.tangent.xyz * w, t.w);
        }
    }

    var m = params.model;
    var moved = true;
    let k = params.influences_per_vertex;
    if (k > 0u) {
        var acc = mat4x4<f32>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
        var sum = 0.0;
        for (var s = 0u; s < k; s++) {
            let inf = influences[v * k + s];
            if (inf.weight != 0.0) {
                if (inf.joint >= params.joint_count) {
                    moved = false;
                }
                let j = min(inf.joint, params.joint_count - 1u);
                acc += joint_matrices[j] * inf.weight;
                sum += inf.weight;
            }
        }
        if (!(sum > 0.0)) {
            moved = false;
        }
        if (abs(sum - 1.0) > 1e-6) {
            acc = acc * (1.0 / sum);
        }
        m = acc;
    }

    var out: Vertex;
    if (moved) {
        let linear = mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz);
        out.position = vec4<f32>((m * vec4<f32>(p, 1.0)).xyz, 1.0);
        out.normal = vec4<f32>(normalize_or_zero(inverse_transpose(linear) * n), 0.0);
        out.tangent = vec4<f32>(normalize_or_zero(linear * t.xyz), t.w);
    } else {
        out.position = vec4<f32>(p, 1.0);
        out.normal = vec4<f32>(n, 0.0);
        out.tangent = t;
    }
    out_vertices[v] = out;
}
