// Skinning pass: morph targets, then linear blend skinning or (params.skinning == 1)
// dual-quaternion skinning with any number of influences, one invocation per vertex. Rigid instances (influences_per_vertex == 0) are moved by
// `params.model` instead. Output is world space, read by the draw passes as a vertex buffer.
//
// Matches puppetry_rig::skinning::{apply_morph, skin}: weights that do not sum to 1 are
// renormalised; a vertex whose weights are all zero, or that names a joint past the skin,
// keeps its (morphed) input; normals use the inverse-transpose of the blended matrix.
// The dual-quaternion path matches puppetry_rig::skinning::skin_dual_quaternion: each
// joint's rotation is flipped to the hemisphere of the vertex's first influence, the dual
// quaternions are blended and normalised, and the linearly blended scale/shear part of the
// joints is applied first.

// A read-only storage buffer rather than a uniform: lavapipe (Mesa 22.3) inlines uniforms
// that steer loops and branches into a respecialised shader each time they are bound,
// which cost more than the whole skinning of CesiumMan's 3,273 vertices (its default
// frame: 20 % faster with the parameters in storage, alternating A/B runs).
@group(0) @binding(0) var<storage, read> params: SkinParams;
@group(0) @binding(1) var<storage, read> base_vertices: array<Vertex>;
// influences_per_vertex slots per vertex, vertex-major
@group(0) @binding(2) var<storage, read> influences: array<Influence>;
// target-major: delta of vertex v in target t at t * vertex_count + v
@group(0) @binding(3) var<storage, read> deltas: array<Vertex>;
@group(0) @binding(4) var<storage, read> morph_weights: array<f32>;
// world-space joint matrices: world[joint] * inverse_bind
@group(0) @binding(5) var<storage, read> joint_matrices: array<mat4x4<f32>>;
@group(0) @binding(6) var<storage, read_write> out_vertices: array<Vertex>;
// the same joints split for dual-quaternion skinning (written only when params.skinning == 1)
@group(0) @binding(7) var<storage, read> joint_dqs: array<JointDq>;

// q v q^-1 for a unit quaternion q.
fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

// A vertex's dual-quaternion blend, applied to p, n and t.xyz: the one skinned vertex.
struct DqResult {
    moved: bool,
    position: vec3<f32>,
    normal: vec3<f32>,
    tangent: vec3<f32>,
}

fn skin_dual_quaternion(v: u32, p: vec3<f32>, n: vec3<f32>, t: vec3<f32>) -> DqResult {
    var r = DqResult(false, p, n, t);
    let k = params.influences_per_vertex;
    var real = vec4<f32>(0.0);
    var dual = vec4<f32>(0.0);
    var scale = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    var pivot = vec4<f32>(0.0);
    var have_pivot = false;
    var sum = 0.0;
    for (var s = 0u; s < k; s++) {
        let inf = influences[v * k + s];
        if (inf.weight != 0.0) {
            if (inf.joint >= params.joint_count) {
                return r;
            }
            let dq = joint_dqs[inf.joint];
            if (!have_pivot) {
                pivot = dq.real;
                have_pivot = true;
            }
            var w = inf.weight;
            if (dot(dq.real, pivot) < 0.0) {
                w = -w;
            }
            real += dq.real * w;
            dual += dq.dual * w;
            scale += dq.scale * inf.weight;
            sum += inf.weight;
        }
    }
    let len = length(real);
    if (!(sum > 0.0) || !(len > 0.0)) {
        return r;
    }
    if (abs(sum - 1.0) > 1e-6) {
        scale = scale * (1.0 / sum);
    }
    real = real / len;
    dual = dual / len;
    // t = 2 (d r^-1).xyz
    let translation = 2.0 * (dual.xyz * real.w - real.xyz * dual.w + cross(real.xyz, dual.xyz));
    r.moved = true;
    r.position = quat_rotate(real, scale * p) + translation;
    r.normal = normalize_or_zero(quat_rotate(real, inverse_transpose(scale) * n));
    r.tangent = normalize_or_zero(quat_rotate(real, scale * t));
    return r;
}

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

    var out: Vertex;
    if (params.influences_per_vertex > 0u && params.skinning == 1u) {
        let dq = skin_dual_quaternion(v, p, n, t.xyz);
        if (dq.moved) {
            out.position = vec4<f32>(dq.position, 1.0);
            out.normal = vec4<f32>(dq.normal, 0.0);
            out.tangent = vec4<f32>(dq.tangent, t.w);
        } else {
            out.position = vec4<f32>(p, 1.0);
            out.normal = vec4<f32>(n, 0.0);
            out.tangent = t;
        }
        out_vertices[v] = out;
        return;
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
