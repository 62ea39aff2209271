//! Instances and primitives on the GPU. Per mesh instance: its joint-matrix and
//! morph-weight buffers (rewritten per frame). Per drawn primitive of an instance: the
//! skinning inputs, the skinned output buffer, the static attributes, the indices and the
//! bind groups of the skinning and mesh-line passes.
//!
//! ```text
//!  Primitive ─▶ triangle_indices ─▶ tangents (file's, else generated when normal-mapped)
//!    ─▶ base vertices, morph deltas, influences ─▶ storage buffers ─┐
//!    ─▶ skin params (rigid model matrix per frame) ─────────────────┼─▶ skinning bind group
//!       instance joint matrices + morph weights ────────────────────┘      │
//!    ─▶ skinned vertices (STORAGE | VERTEX) ◀──────────────────────────────┘
//!    ─▶ static attributes (uv0, uv1, colour), indices (INDEX | STORAGE)
//!    ─▶ diagnostic vec4 per vertex (zeros; the skin views write it, see `diagnostics`)
//! ```

use super::geometry::{generate_tangents, triangle_indices};
use super::{UploadContext, UploadError};
use crate::gpu_types::{GpuInfluence, GpuJointDq, GpuSkinParams, GpuVertex};
use glam::{Mat4, Vec3, Vec4};
use puppetry_gltf::{Asset, MeshInstance, Primitive};
use wgpu::util::DeviceExt;

/// Per mesh instance GPU state.
#[derive(Debug)]
pub(crate) struct GpuInstance {
    pub joint: usize,
    pub skin: Option<usize>,
    pub joint_buffer: wgpu::Buffer,
    /// The joints split for dual-quaternion skinning (`GpuJointDq`), written per frame
    /// only while the model skins with dual quaternions.
    pub joint_dq_buffer: wgpu::Buffer,
    pub weight_buffer: wgpu::Buffer,
    pub target_count: usize,
    /// Rigid instance whose world matrix mirrors (winding flips). Updated per frame.
    pub mirrored: bool,
    /// World-space centre of the instance, for sorting blended draws. Updated per frame.
    pub world_center: Vec3,
    pub local_center: Vec3,
}

/// One drawn primitive of one instance.
#[derive(Debug)]
pub(crate) struct GpuPrimitive {
    pub instance: usize,
    pub vertex_count: u32,
    pub skinned_by_joints: bool,
    pub params: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
    pub skinned: wgpu::Buffer,
    pub attributes: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    pub material: usize,
    /// The skin views' data per vertex (`diagnostics::VertexDiagnostic`), zeros until a
    /// skin view is drawn.
    pub diagnostic: wgpu::Buffer,
    /// A CPU copy of the skinning pass's influences, for the skin views.
    pub influences: Vec<GpuInfluence>,
    /// Influence slots per vertex (0: rigid).
    pub influences_per_vertex: u32,
    /// Skinned vertices and indices for the wireframe and normals layers, when the
    /// adapter can draw them.
    pub lines: Option<wgpu::BindGroup>,
}

/// Per-vertex static attributes (slot 1 of the draw passes). 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct StaticAttributes {
    pub uv0: [f32; 2],
    pub uv1: [f32; 2],
    pub color: [f32; 4],
}

/// The buffers of one mesh instance, and its centre in its own space.
pub(super) fn upload_instance(
    device: &wgpu::Device,
    asset: &Asset,
    inst: &MeshInstance,
) -> GpuInstance {
    let mesh = &asset.meshes[inst.mesh];
    let target_count = mesh
        .primitives
        .iter()
        .map(|p| p.targets.len())
        .max()
        .unwrap_or(0)
        .max(mesh.weights.len());
    let joints = inst.skin.map_or(1, |s| asset.skins[s].joints.len().max(1));
    let joint_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("joint matrices"),
        size: (joints * 64) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let joint_dq_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("joint dual quaternions"),
        size: (joints * size_of::<GpuJointDq>()) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let weight_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("morph weights"),
        size: (target_count.max(1) * 4).next_multiple_of(16) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let (lo, hi) = mesh
        .primitives
        .iter()
        .flat_map(|p| p.positions.iter())
        .fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
    let local_center = if lo.x <= hi.x {
        (lo + hi) * 0.5
    } else {
        Vec3::ZERO
    };
    GpuInstance {
        joint: inst.joint.get(),
        skin: inst.skin,
        joint_buffer,
        joint_dq_buffer,
        weight_buffer,
        target_count,
        mirrored: false,
        world_center: Vec3::ZERO,
        local_center,
    }
}

/// Which instance a primitive is uploaded for.
pub(super) struct InstanceRef<'a> {
    /// Its index in the model.
    pub index: usize,
    /// As imported.
    pub asset: &'a MeshInstance,
    /// Its buffers.
    pub gpu: &'a GpuInstance,
}

/// Uploads primitive `pi` of `inst`'s mesh; `None` for one that is not drawn (points,
/// lines, or nothing to draw). `default_material` stands in where it has none.
///
/// # Errors
/// [`UploadError::TooLarge`] when its vertices (times its morph targets) exceed the
/// device's storage binding limit.
pub(super) fn upload_primitive(
    cx: &UploadContext<'_>,
    asset: &Asset,
    inst: &InstanceRef<'_>,
    pi: usize,
    p: &Primitive,
    default_material: usize,
) -> Result<Option<GpuPrimitive>, UploadError> {
    let device = cx.device;
    let mesh = inst.asset.mesh;
    let Some(indices) = triangle_indices(p) else {
        log::warn!("mesh {mesh} primitive {pi}: {:?} is not drawn", p.topology);
        return Ok(None);
    };
    if indices.is_empty() || p.positions.is_empty() {
        return Ok(None);
    }
    let n = p.positions.len();
    let bytes = (n * size_of::<GpuVertex>() * p.targets.len().max(1)) as u64;
    let limit = device.limits().max_storage_buffer_binding_size;
    if bytes > limit {
        return Err(UploadError::TooLarge {
            mesh,
            primitive: pi,
            bytes,
            limit,
        });
    }
    let material = p.material.unwrap_or(default_material);
    let tangents = tangents(asset, p, material, &indices);
    let base = base_vertices(p, tangents.as_deref());
    let deltas = morph_deltas(p);
    let skin = inst
        .asset
        .skin
        .filter(|_| p.influences.as_ref().is_some_and(|i| i.per_vertex > 0));
    let (influences, k) = influences(skin, p);
    let attributes = static_attributes(p);

    let label = format!("mesh {mesh} primitive {pi}");
    let inputs = [
        bytemuck::cast_slice(&base),
        bytemuck::cast_slice(&influences),
        bytemuck::cast_slice(&deltas),
    ]
    .map(|bytes| storage_or_dummy(device, &label, bytes, wgpu::BufferUsages::empty()));
    let skinned = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("skinned vertices"),
        size: (n * size_of::<GpuVertex>()) as u64,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::VERTEX
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    // A read-only storage buffer, not a uniform one: see shaders/skinning.wgsl.
    let params = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("skin params"),
        size: size_of::<GpuSkinParams>() as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind_group = skinning_bind_group(cx, &params, &inputs, inst.gpu, &skinned);
    // Static parameters now; the rigid model matrix is rewritten per frame.
    let sp = GpuSkinParams {
        model: Mat4::IDENTITY.to_cols_array_2d(),
        vertex_count: n as u32,
        influences_per_vertex: k,
        target_count: p.targets.len() as u32,
        joint_count: skin.map_or(0, |s| asset.skins[s].joints.len() as u32),
        ..GpuSkinParams::default()
    };
    cx.queue.write_buffer(&params, 0, bytemuck::bytes_of(&sp));
    let index_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("indices"),
        contents: bytemuck::cast_slice(&indices),
        usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::STORAGE,
    });
    let lines = cx.mesh_lines.and_then(|m| {
        m.primitive_bind_group(device, &skinned, n as u32, &index_buf, indices.len() as u32)
    });
    let diagnostic = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("skin view data"),
        size: (n * size_of::<super::diagnostics::VertexDiagnostic>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    Ok(Some(GpuPrimitive {
        instance: inst.index,
        vertex_count: n as u32,
        skinned_by_joints: k > 0,
        params,
        bind_group,
        skinned,
        attributes: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("static attributes"),
            contents: bytemuck::cast_slice(&attributes),
            usage: wgpu::BufferUsages::VERTEX,
        }),
        index_count: indices.len() as u32,
        indices: index_buf,
        material,
        diagnostic,
        influences,
        influences_per_vertex: k,
        lines,
    }))
}

impl GpuPrimitive {
    /// The most non-zero weights on one of its vertices.
    pub fn max_influences(&self) -> u32 {
        let k = self.influences_per_vertex as usize;
        if k == 0 {
            // A rigid mesh: its node moves every vertex (the skin views show one influence).
            return u32::from(self.vertex_count > 0);
        }
        self.influences
            .chunks_exact(k)
            .map(|s| s.iter().filter(|i| i.weight != 0.0).count() as u32)
            .max()
            .unwrap_or(0)
    }
}

/// The file's tangents, else generated ones when `material` is normal-mapped and the
/// primitive has normals and the normal map's UV set; else none.
fn tangents(asset: &Asset, p: &Primitive, material: usize, indices: &[u32]) -> Option<Vec<Vec4>> {
    let needs_tangents = asset
        .materials
        .get(material)
        .is_some_and(|m| m.normal_texture.is_some());
    match (&p.tangents, &p.normals) {
        (Some(t), _) => Some(t.clone()),
        (None, Some(nrm)) if needs_tangents => {
            let set = asset.materials[material]
                .normal_texture
                .map_or(0, |t| t.tex_coord.min(1) as usize);
            p.uvs[set]
                .as_ref()
                .map(|uv| generate_tangents(&p.positions, nrm, uv, indices))
        }
        _ => None,
    }
}

/// The skinning pass's input vertices: position (w = 1), normal (zero when absent),
/// tangent (+X, w = 1 when absent).
fn base_vertices(p: &Primitive, tangents: Option<&[Vec4]>) -> Vec<GpuVertex> {
    (0..p.positions.len())
        .map(|v| GpuVertex {
            position: p.positions[v].extend(1.0).to_array(),
            normal: p
                .normals
                .as_ref()
                .map_or(Vec4::ZERO, |nr| nr[v].extend(0.0))
                .to_array(),
            tangent: tangents
                .map_or(Vec4::new(1.0, 0.0, 0.0, 1.0), |t| t[v])
                .to_array(),
        })
        .collect()
}

/// Every morph target's deltas, target after target (zero where a target lacks one).
fn morph_deltas(p: &Primitive) -> Vec<GpuVertex> {
    let n = p.positions.len();
    let mut deltas = Vec::with_capacity(n * p.targets.len());
    for t in &p.targets {
        for v in 0..n {
            let get = |a: &Option<Vec<Vec3>>| a.as_ref().map_or(Vec3::ZERO, |d| d[v]);
            deltas.push(GpuVertex {
                position: get(&t.positions).extend(0.0).to_array(),
                normal: get(&t.normals).extend(0.0).to_array(),
                tangent: get(&t.tangents).extend(0.0).to_array(),
            });
        }
    }
    deltas
}

/// The joint influences and their count per vertex, when `skin` is some; else none, 0.
fn influences(skin: Option<usize>, p: &Primitive) -> (Vec<GpuInfluence>, u32) {
    match (skin, &p.influences) {
        (Some(_), Some(inf)) => (
            (0..p.positions.len() * inf.per_vertex)
                .map(|s| GpuInfluence {
                    joint: u32::from(inf.joints[s]),
                    weight: inf.weights[s],
                })
                .collect::<Vec<_>>(),
            inf.per_vertex as u32,
        ),
        _ => (Vec::new(), 0),
    }
}

/// UV sets 0 and 1 (zero when absent) and vertex colour (white when absent).
fn static_attributes(p: &Primitive) -> Vec<StaticAttributes> {
    (0..p.positions.len())
        .map(|v| StaticAttributes {
            uv0: p.uvs[0].as_ref().map_or([0.0; 2], |u| u[v].to_array()),
            uv1: p.uvs[1].as_ref().map_or([0.0; 2], |u| u[v].to_array()),
            color: p.colors.as_ref().map_or([1.0; 4], |c| c[v].to_array()),
        })
        .collect()
}

fn storage_or_dummy(
    device: &wgpu::Device,
    label: &str,
    bytes: &[u8],
    extra: wgpu::BufferUsages,
) -> wgpu::Buffer {
    // Bindings must not be empty: a zero-length input becomes one zeroed 48-byte element.
    let dummy = [0u8; 64];
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: if bytes.is_empty() { &dummy } else { bytes },
        usage: wgpu::BufferUsages::STORAGE | extra,
    })
}

/// The skinning pass's group 0 for one primitive: `params`, the `[base, influences,
/// deltas]` inputs, the instance's morph weights and joint matrices, the output, the
/// instance's joint dual quaternions.
fn skinning_bind_group(
    cx: &UploadContext<'_>,
    params: &wgpu::Buffer,
    [base, influences, deltas]: &[wgpu::Buffer; 3],
    instance: &GpuInstance,
    skinned: &wgpu::Buffer,
) -> wgpu::BindGroup {
    let resources = [
        params,
        base,
        influences,
        deltas,
        &instance.weight_buffer,
        &instance.joint_buffer,
        skinned,
        &instance.joint_dq_buffer,
    ];
    let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
        .iter()
        .zip(0..)
        .map(|(buffer, binding)| wgpu::BindGroupEntry {
            binding,
            resource: buffer.as_entire_binding(),
        })
        .collect();
    cx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("skinning bind group"),
        layout: &cx.skinning.layout,
        entries: &entries,
    })
}
