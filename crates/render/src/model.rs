//! An [`Asset`] on the GPU: per drawn primitive its static vertex data, skinning inputs
//! and skinned output buffer; per material its constants and textures; and the per-frame
//! update that uploads joint matrices and morph weights.
//!
//! ```text
//!  Asset ──GpuModel::new (validate, triangulate, tangents, upload)──▶ GpuModel
//!  Pose (world matrix per joint, morph weights per instance) ──write_pose──▶ joint/morph buffers
//!  encode_skinning ──▶ one dispatch per primitive ──▶ skinned vertex buffers (world space)
//! ```

use crate::gpu_types::{GpuInfluence, GpuMaterial, GpuSkinParams, GpuTextureSlot, GpuVertex};
use crate::mesh_lines::MeshLines;
use crate::skinning::{self, SkinningPipeline};
use crate::texture::{self, MipmapGenerator};
use glam::{Mat4, Vec2, Vec3, Vec4};
use puppetry_gltf::{AlphaMode, Asset, Material, Primitive, Topology};
use puppetry_rig::Skeleton;
use thiserror::Error;
use wgpu::util::DeviceExt;

/// Why an [`Asset`] could not be uploaded.
#[derive(Debug, Error, PartialEq)]
pub enum UploadError {
    /// A vertex attribute's length differs from the position count.
    #[error(
        "mesh {mesh} primitive {primitive}: {attribute} has {len} entries, POSITION has {positions}"
    )]
    AttributeLength {
        /// Mesh index.
        mesh: usize,
        /// Primitive index.
        primitive: usize,
        /// Attribute name.
        attribute: &'static str,
        /// Its length.
        len: usize,
        /// Position count.
        positions: usize,
    },
    /// An index past the vertex count.
    #[error("mesh {mesh} primitive {primitive}: index {index} >= vertex count {vertices}")]
    IndexOutOfRange {
        /// Mesh index.
        mesh: usize,
        /// Primitive index.
        primitive: usize,
        /// The bad index.
        index: u32,
        /// Vertex count.
        vertices: usize,
    },
    /// A reference to a mesh, skin, material, texture or image that does not exist.
    #[error("{what} {index} does not exist (there are {count})")]
    BadReference {
        /// What kind of object.
        what: &'static str,
        /// The index.
        index: usize,
        /// How many there are.
        count: usize,
    },
    /// An image whose pixel data does not match its size.
    #[error("image {name:?}: {len} bytes for {width}x{height} RGBA8")]
    ImageSize {
        /// Image name.
        name: String,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Bytes present.
        len: usize,
    },
    /// A primitive larger than a storage buffer binding allows.
    #[error(
        "mesh {mesh} primitive {primitive}: {bytes} bytes exceeds the device's storage binding limit {limit}"
    )]
    TooLarge {
        /// Mesh index.
        mesh: usize,
        /// Primitive index.
        primitive: usize,
        /// Bytes needed.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
}

/// Why a frame's pose does not fit the model.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum PoseError {
    /// Fewer world matrices than skeleton joints.
    #[error("pose has {got} joint matrices, the skeleton has {want} joints")]
    JointCount {
        /// Matrices given.
        got: usize,
        /// Skeleton joints.
        want: usize,
    },
    /// Morph weights given for a different number of instances.
    #[error(
        "pose has morph weights for {got} instances, the model has {want} (pass none for defaults)"
    )]
    InstanceCount {
        /// Weight lists given.
        got: usize,
        /// Instances in the model.
        want: usize,
    },
}

/// One frame's pose of a model.
#[derive(Clone, Copy, Debug)]
pub struct Pose<'a> {
    /// World (model) matrix of every skeleton joint, by joint index (from
    /// `puppetry_rig::local_to_model`); metres.
    pub joint_world: &'a [Mat4],
    /// Morph weights per mesh instance (index into `Asset::instances`). Empty: the mesh's
    /// default weights for every instance; an empty list for one instance: its defaults.
    pub morph_weights: &'a [Vec<f32>],
}

/// Per mesh instance GPU state.
#[derive(Debug)]
pub(crate) struct GpuInstance {
    pub joint: usize,
    pub skin: Option<usize>,
    pub joint_buffer: wgpu::Buffer,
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
    /// Skinned vertices and indices for the wireframe and normals layers, when the
    /// adapter can draw them.
    pub lines: Option<wgpu::BindGroup>,
}

/// Material state on the GPU.
#[derive(Debug)]
pub(crate) struct GpuMaterialState {
    pub bind_group: wgpu::BindGroup,
    pub alpha: AlphaMode,
    pub double_sided: bool,
}

/// Per-vertex static attributes (slot 1 of the draw passes). 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct StaticAttributes {
    pub uv0: [f32; 2],
    pub uv1: [f32; 2],
    pub color: [f32; 4],
}

/// An [`Asset`] uploaded to the GPU, ready to be posed and drawn by a
/// [`crate::Renderer`]. Immutable apart from the per-frame pose buffers.
#[derive(Debug)]
pub struct GpuModel {
    pub(crate) skeleton: Skeleton,
    pub(crate) skins: Vec<puppetry_gltf::Skin>,
    /// Morph weights per instance when the pose gives none (node weights, else mesh weights).
    pub(crate) default_weights: Vec<Vec<f32>>,
    pub(crate) instances: Vec<GpuInstance>,
    pub(crate) primitives: Vec<GpuPrimitive>,
    pub(crate) materials: Vec<GpuMaterialState>,
    scratch_joints: Vec<Mat4>,
    scratch_weights: Vec<f32>,
}

/// The shared GPU objects an upload needs from the renderer.
pub(crate) struct UploadContext<'a> {
    pub device: &'a wgpu::Device,
    pub queue: &'a wgpu::Queue,
    pub skinning: &'a SkinningPipeline,
    pub mipmaps: &'a MipmapGenerator,
    pub material_layout: &'a wgpu::BindGroupLayout,
    pub white: &'a wgpu::TextureView,
    pub flat_normal: &'a wgpu::TextureView,
    pub default_sampler: &'a wgpu::Sampler,
    pub mesh_lines: Option<&'a MeshLines>,
}

/// Triangle-list indices of a primitive, or `None` for points and lines (not drawn).
fn triangle_indices(p: &Primitive) -> Option<Vec<u32>> {
    let n = p.positions.len() as u32;
    let src: Vec<u32> = p.indices.clone().unwrap_or_else(|| (0..n).collect());
    match p.topology {
        Topology::Triangles => Some(src[..src.len() / 3 * 3].to_vec()),
        Topology::TriangleStrip => Some(
            (0..src.len().saturating_sub(2))
                .flat_map(|i| {
                    if i % 2 == 0 {
                        [src[i], src[i + 1], src[i + 2]]
                    } else {
                        [src[i + 1], src[i], src[i + 2]]
                    }
                })
                .collect(),
        ),
        Topology::TriangleFan => Some(
            (1..src.len().saturating_sub(1))
                .flat_map(|i| [src[0], src[i], src[i + 1]])
                .collect(),
        ),
        Topology::Points | Topology::Lines | Topology::LineLoop | Topology::LineStrip => None,
    }
}

/// Per-vertex tangents from positions, normals and UVs (Lengyel's method: accumulate
/// each triangle's UV-aligned tangent frame, then Gram–Schmidt against the normal).
#[must_use]
pub fn generate_tangents(
    positions: &[Vec3],
    normals: &[Vec3],
    uvs: &[Vec2],
    triangles: &[u32],
) -> Vec<Vec4> {
    let n = positions.len();
    let mut tan = vec![Vec3::ZERO; n];
    let mut bit = vec![Vec3::ZERO; n];
    for t in triangles.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        if a >= n || b >= n || c >= n {
            continue;
        }
        let e1 = positions[b] - positions[a];
        let e2 = positions[c] - positions[a];
        let d1 = uvs[b] - uvs[a];
        let d2 = uvs[c] - uvs[a];
        let det = d1.x * d2.y - d2.x * d1.y;
        if det.abs() < 1e-20 {
            continue;
        }
        let r = 1.0 / det;
        let sdir = (e1 * d2.y - e2 * d1.y) * r;
        let tdir = (e2 * d1.x - e1 * d2.x) * r;
        for &v in &[a, b, c] {
            tan[v] += sdir;
            bit[v] += tdir;
        }
    }
    (0..n)
        .map(|v| {
            let nrm = normals[v];
            let t = (tan[v] - nrm * nrm.dot(tan[v])).normalize_or_zero();
            let t = if t == Vec3::ZERO {
                nrm.any_orthonormal_vector()
            } else {
                t
            };
            // glTF's V axis points down the image while a normal map's green points up it,
            // so the bitangent (n × t · w) must run against increasing V.
            let w = if nrm.cross(t).dot(bit[v]) > 0.0 {
                -1.0
            } else {
                1.0
            };
            t.extend(w)
        })
        .collect()
}

fn check_len<T>(
    mesh: usize,
    primitive: usize,
    attribute: &'static str,
    v: Option<&Vec<T>>,
    positions: usize,
) -> Result<(), UploadError> {
    match v {
        Some(v) if v.len() != positions => Err(UploadError::AttributeLength {
            mesh,
            primitive,
            attribute,
            len: v.len(),
            positions,
        }),
        _ => Ok(()),
    }
}

fn validate_primitive(
    mesh: usize,
    pi: usize,
    p: &Primitive,
    asset: &Asset,
) -> Result<(), UploadError> {
    let n = p.positions.len();
    check_len(mesh, pi, "NORMAL", p.normals.as_ref(), n)?;
    check_len(mesh, pi, "TANGENT", p.tangents.as_ref(), n)?;
    check_len(mesh, pi, "TEXCOORD_0", p.uvs[0].as_ref(), n)?;
    check_len(mesh, pi, "TEXCOORD_1", p.uvs[1].as_ref(), n)?;
    check_len(mesh, pi, "COLOR_0", p.colors.as_ref(), n)?;
    if let Some(inf) = &p.influences
        && (inf.vertex_count() < n || inf.weights.len() != inf.joints.len())
    {
        return Err(UploadError::AttributeLength {
            mesh,
            primitive: pi,
            attribute: "JOINTS_n/WEIGHTS_n",
            len: inf.vertex_count(),
            positions: n,
        });
    }
    for t in &p.targets {
        check_len(mesh, pi, "target POSITION", t.positions.as_ref(), n)?;
        check_len(mesh, pi, "target NORMAL", t.normals.as_ref(), n)?;
        check_len(mesh, pi, "target TANGENT", t.tangents.as_ref(), n)?;
    }
    if let Some(&index) = p.indices.iter().flatten().find(|&&i| i as usize >= n) {
        return Err(UploadError::IndexOutOfRange {
            mesh,
            primitive: pi,
            index,
            vertices: n,
        });
    }
    if let Some(m) = p.material
        && m >= asset.materials.len()
    {
        return Err(UploadError::BadReference {
            what: "material",
            index: m,
            count: asset.materials.len(),
        });
    }
    Ok(())
}

fn slot(r: Option<&puppetry_gltf::TextureRef>) -> GpuTextureSlot {
    match r {
        None => GpuTextureSlot {
            row0: [1.0, 0.0, 0.0, 0.0],
            row1: [0.0, 1.0, 0.0, 0.0],
        },
        Some(t) => {
            let m = t.transform.matrix();
            GpuTextureSlot {
                row0: [
                    m.x_axis.x,
                    m.y_axis.x,
                    m.z_axis.x,
                    t.tex_coord.min(1) as f32,
                ],
                row1: [m.x_axis.y, m.y_axis.y, m.z_axis.y, 1.0],
            }
        }
    }
}

/// The uniform block of a material.
#[must_use]
pub(crate) fn material_constants(m: &Material) -> GpuMaterial {
    let (mode, cutoff) = match m.alpha_mode {
        AlphaMode::Opaque => (0.0, 0.5),
        AlphaMode::Mask(c) => (1.0, c),
        AlphaMode::Blend => (2.0, 0.0),
    };
    GpuMaterial {
        base_color: m.base_color.to_array(),
        emissive: m.emissive.extend(0.0).to_array(),
        params: [
            m.metallic.clamp(0.0, 1.0),
            m.roughness.clamp(0.0, 1.0),
            m.normal_texture.map_or(1.0, |t| t.scale),
            m.occlusion_texture.map_or(1.0, |t| t.scale),
        ],
        alpha: [mode, cutoff, if m.double_sided { 1.0 } else { 0.0 }, 0.0],
        slots: [
            slot(m.base_color_texture.as_ref()),
            slot(m.metallic_roughness_texture.as_ref()),
            slot(m.normal_texture.as_ref()),
            slot(m.occlusion_texture.as_ref()),
            slot(m.emissive_texture.as_ref()),
        ],
    }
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

impl GpuModel {
    pub(crate) fn new(cx: &UploadContext<'_>, asset: &Asset) -> Result<Self, UploadError> {
        let device = cx.device;
        let limit = device.limits().max_storage_buffer_binding_size;
        // Validate references first: nothing is allocated for a bad file.
        for inst in &asset.instances {
            if inst.mesh >= asset.meshes.len() {
                return Err(UploadError::BadReference {
                    what: "mesh",
                    index: inst.mesh,
                    count: asset.meshes.len(),
                });
            }
            if let Some(s) = inst.skin
                && s >= asset.skins.len()
            {
                return Err(UploadError::BadReference {
                    what: "skin",
                    index: s,
                    count: asset.skins.len(),
                });
            }
            if inst.joint.get() >= asset.skeleton.len() {
                return Err(UploadError::BadReference {
                    what: "joint",
                    index: inst.joint.get(),
                    count: asset.skeleton.len(),
                });
            }
        }
        for skin in &asset.skins {
            if let Some(j) = skin.joints.iter().find(|j| j.get() >= asset.skeleton.len()) {
                return Err(UploadError::BadReference {
                    what: "joint",
                    index: j.get(),
                    count: asset.skeleton.len(),
                });
            }
            if skin.inverse_bind.len() != skin.joints.len() {
                return Err(UploadError::BadReference {
                    what: "inverse bind matrix",
                    index: skin.inverse_bind.len(),
                    count: skin.joints.len(),
                });
            }
        }
        for (mi, mesh) in asset.meshes.iter().enumerate() {
            for (pi, p) in mesh.primitives.iter().enumerate() {
                validate_primitive(mi, pi, p, asset)?;
            }
        }
        for t in &asset.textures {
            if t.image >= asset.images.len() {
                return Err(UploadError::BadReference {
                    what: "image",
                    index: t.image,
                    count: asset.images.len(),
                });
            }
        }
        for m in &asset.materials {
            let refs = [
                m.base_color_texture,
                m.metallic_roughness_texture,
                m.normal_texture,
                m.occlusion_texture,
                m.emissive_texture,
            ];
            if let Some(r) = refs
                .iter()
                .flatten()
                .find(|r| r.texture >= asset.textures.len())
            {
                return Err(UploadError::BadReference {
                    what: "texture",
                    index: r.texture,
                    count: asset.textures.len(),
                });
            }
        }
        for img in &asset.images {
            if img.rgba8.len() as u64 != u64::from(img.width) * u64::from(img.height) * 4
                || img.width == 0
                || img.height == 0
            {
                return Err(UploadError::ImageSize {
                    name: img.name.clone(),
                    width: img.width,
                    height: img.height,
                    len: img.rgba8.len(),
                });
            }
        }

        let materials = Self::upload_materials(cx, asset);
        let default_material = materials.len() - 1;

        let mut instances = Vec::with_capacity(asset.instances.len());
        for inst in &asset.instances {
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
            instances.push(GpuInstance {
                joint: inst.joint.get(),
                skin: inst.skin,
                joint_buffer,
                weight_buffer,
                target_count,
                mirrored: false,
                world_center: Vec3::ZERO,
                local_center,
            });
        }

        let mut primitives = Vec::new();
        for (ii, inst) in asset.instances.iter().enumerate() {
            let mesh = &asset.meshes[inst.mesh];
            for (pi, p) in mesh.primitives.iter().enumerate() {
                let Some(indices) = triangle_indices(p) else {
                    log::warn!(
                        "mesh {} primitive {pi}: {:?} is not drawn",
                        inst.mesh,
                        p.topology
                    );
                    continue;
                };
                if indices.is_empty() || p.positions.is_empty() {
                    continue;
                }
                let n = p.positions.len();
                let bytes = (n * size_of::<GpuVertex>() * p.targets.len().max(1)) as u64;
                if bytes > limit {
                    return Err(UploadError::TooLarge {
                        mesh: inst.mesh,
                        primitive: pi,
                        bytes,
                        limit,
                    });
                }
                let material = p.material.unwrap_or(default_material);
                let needs_tangents = asset
                    .materials
                    .get(material)
                    .is_some_and(|m| m.normal_texture.is_some());
                let tangents: Option<Vec<Vec4>> = match (&p.tangents, &p.normals) {
                    (Some(t), _) => Some(t.clone()),
                    (None, Some(nrm)) if needs_tangents => {
                        let set = asset.materials[material]
                            .normal_texture
                            .map_or(0, |t| t.tex_coord.min(1) as usize);
                        p.uvs[set]
                            .as_ref()
                            .map(|uv| generate_tangents(&p.positions, nrm, uv, &indices))
                    }
                    _ => None,
                };
                let base: Vec<GpuVertex> = (0..n)
                    .map(|v| GpuVertex {
                        position: p.positions[v].extend(1.0).to_array(),
                        normal: p
                            .normals
                            .as_ref()
                            .map_or(Vec4::ZERO, |nr| nr[v].extend(0.0))
                            .to_array(),
                        tangent: tangents
                            .as_ref()
                            .map_or(Vec4::new(1.0, 0.0, 0.0, 1.0), |t| t[v])
                            .to_array(),
                    })
                    .collect();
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
                let skin = inst
                    .skin
                    .filter(|_| p.influences.as_ref().is_some_and(|i| i.per_vertex > 0));
                let (influences, k) = match (skin, &p.influences) {
                    (Some(_), Some(inf)) => (
                        (0..n * inf.per_vertex)
                            .map(|s| GpuInfluence {
                                joint: u32::from(inf.joints[s]),
                                weight: inf.weights[s],
                            })
                            .collect::<Vec<_>>(),
                        inf.per_vertex as u32,
                    ),
                    _ => (Vec::new(), 0),
                };
                let attributes: Vec<StaticAttributes> = (0..n)
                    .map(|v| StaticAttributes {
                        uv0: p.uvs[0].as_ref().map_or([0.0; 2], |u| u[v].to_array()),
                        uv1: p.uvs[1].as_ref().map_or([0.0; 2], |u| u[v].to_array()),
                        color: p.colors.as_ref().map_or([1.0; 4], |c| c[v].to_array()),
                    })
                    .collect();
                let label = format!("mesh {} primitive {pi}", inst.mesh);
                let base_buf = storage_or_dummy(
                    device,
                    &label,
                    bytemuck::cast_slice(&base),
                    wgpu::BufferUsages::empty(),
                );
                let inf_buf = storage_or_dummy(
                    device,
                    &label,
                    bytemuck::cast_slice(&influences),
                    wgpu::BufferUsages::empty(),
                );
                let delta_buf = storage_or_dummy(
                    device,
                    &label,
                    bytemuck::cast_slice(&deltas),
                    wgpu::BufferUsages::empty(),
                );
                let skinned = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("skinned vertices"),
                    size: (n * size_of::<GpuVertex>()) as u64,
                    usage: wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::VERTEX
                        | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                });
                let params = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("skin params"),
                    size: size_of::<GpuSkinParams>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let gi = &instances[ii];
                let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("skinning bind group"),
                    layout: &cx.skinning.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: params.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: base_buf.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: inf_buf.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: delta_buf.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 4,
                            resource: gi.weight_buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 5,
                            resource: gi.joint_buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 6,
                            resource: skinned.as_entire_binding(),
                        },
                    ],
                });
                // Static parameters now; the rigid model matrix is rewritten per frame.
                let sp = GpuSkinParams {
                    model: Mat4::IDENTITY.to_cols_array_2d(),
                    vertex_count: n as u32,
                    influences_per_vertex: k,
                    target_count: p.targets.len() as u32,
                    joint_count: skin.map_or(0, |s| asset.skins[s].joints.len() as u32),
                };
                cx.queue.write_buffer(&params, 0, bytemuck::bytes_of(&sp));
                let index_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("indices"),
                    contents: bytemuck::cast_slice(&indices),
                    usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::STORAGE,
                });
                let lines = cx.mesh_lines.and_then(|m| {
                    m.primitive_bind_group(
                        device,
                        &skinned,
                        n as u32,
                        &index_buf,
                        indices.len() as u32,
                    )
                });
                primitives.push(GpuPrimitive {
                    instance: ii,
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
                    lines,
                });
            }
        }
        let max_joints = asset
            .skins
            .iter()
            .map(|s| s.joints.len())
            .max()
            .unwrap_or(0);
        let max_targets = instances.iter().map(|i| i.target_count).max().unwrap_or(0);
        Ok(Self {
            skeleton: asset.skeleton.clone(),
            skins: asset.skins.clone(),
            default_weights: asset
                .instances
                .iter()
                .map(|i| {
                    i.weights
                        .clone()
                        .unwrap_or_else(|| asset.meshes[i.mesh].weights.clone())
                })
                .collect(),
            instances,
            primitives,
            materials,
            scratch_joints: Vec::with_capacity(max_joints),
            scratch_weights: Vec::with_capacity(max_targets),
        })
    }

    fn upload_materials(cx: &UploadContext<'_>, asset: &Asset) -> Vec<GpuMaterialState> {
        let device = cx.device;
        // One texture per (image, colour space) actually used.
        let mut views: Vec<[Option<wgpu::TextureView>; 2]> = vec![[None, None]; asset.images.len()];
        let mut samplers: Vec<(puppetry_gltf::Sampler, wgpu::Sampler)> = Vec::new();
        let mut out = Vec::with_capacity(asset.materials.len() + 1);
        let default = Material::default();
        for m in asset.materials.iter().chain(std::iter::once(&default)) {
            let constants = material_constants(m);
            let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("material constants"),
                contents: bytemuck::bytes_of(&constants),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let refs = [
                (m.base_color_texture, true),
                (m.metallic_roughness_texture, false),
                (m.normal_texture, false),
                (m.occlusion_texture, false),
                (m.emissive_texture, true),
            ];
            let mut tex_views = Vec::with_capacity(5);
            let mut tex_samplers = Vec::with_capacity(5);
            for (i, (r, srgb)) in refs.iter().enumerate() {
                match r {
                    Some(r) => {
                        let tex = asset.textures[r.texture];
                        let slot = &mut views[tex.image][usize::from(*srgb)];
                        let view = slot
                            .get_or_insert_with(|| {
                                cx.mipmaps
                                    .upload(device, cx.queue, &asset.images[tex.image], *srgb)
                            })
                            .clone();
                        tex_views.push(view);
                        let s = match samplers.iter().find(|(k, _)| *k == tex.sampler) {
                            Some((_, s)) => s.clone(),
                            None => {
                                let s = texture::sampler(device, &tex.sampler);
                                samplers.push((tex.sampler, s.clone()));
                                s
                            }
                        };
                        tex_samplers.push(s);
                    }
                    None => {
                        tex_views.push(if i == 2 {
                            cx.flat_normal.clone()
                        } else {
                            cx.white.clone()
                        });
                        tex_samplers.push(cx.default_sampler.clone());
                    }
                }
            }
            let mut entries = vec![wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }];
            for (i, v) in tex_views.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry {
                    binding: 1 + i as u32,
                    resource: wgpu::BindingResource::TextureView(v),
                });
            }
            for (i, s) in tex_samplers.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry {
                    binding: 6 + i as u32,
                    resource: wgpu::BindingResource::Sampler(s),
                });
            }
            out.push(GpuMaterialState {
                bind_group: device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("material bind group"),
                    layout: cx.material_layout,
                    entries: &entries,
                }),
                alpha: m.alpha_mode,
                double_sided: m.double_sided,
            });
        }
        out
    }

    /// Number of drawn primitives (instance × triangle primitive).
    #[must_use]
    pub fn primitive_count(&self) -> usize {
        self.primitives.len()
    }

    /// Number of mesh instances.
    #[must_use]
    pub fn instance_count(&self) -> usize {
        self.instances.len()
    }

    /// The skeleton the model was uploaded with.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Uploads one frame's joint matrices, morph weights and rigid instance matrices.
    ///
    /// # Errors
    /// A pose that does not fit the model.
    pub(crate) fn write_pose(
        &mut self,
        queue: &wgpu::Queue,
        pose: &Pose<'_>,
    ) -> Result<(), PoseError> {
        if pose.joint_world.len() < self.skeleton.len() {
            return Err(PoseError::JointCount {
                got: pose.joint_world.len(),
                want: self.skeleton.len(),
            });
        }
        if !pose.morph_weights.is_empty() && pose.morph_weights.len() != self.instances.len() {
            return Err(PoseError::InstanceCount {
                got: pose.morph_weights.len(),
                want: self.instances.len(),
            });
        }
        for (ii, inst) in self.instances.iter_mut().enumerate() {
            let world = pose.joint_world[inst.joint];
            if let Some(s) = inst.skin {
                let skin = &self.skins[s];
                self.scratch_joints.clear();
                self.scratch_joints.extend(
                    skin.joints
                        .iter()
                        .zip(&skin.inverse_bind)
                        .map(|(j, ib)| pose.joint_world[j.get()] * *ib),
                );
                queue.write_buffer(
                    &inst.joint_buffer,
                    0,
                    bytemuck::cast_slice(&self.scratch_joints),
                );
                let n = skin.joints.len().max(1) as f32;
                inst.world_center = skin
                    .joints
                    .iter()
                    .map(|j| pose.joint_world[j.get()].w_axis.truncate())
                    .sum::<Vec3>()
                    / n;
                inst.mirrored = false;
            } else {
                inst.world_center = world.transform_point3(inst.local_center);
                inst.mirrored = world.determinant() < 0.0;
            }
            if inst.target_count > 0 {
                let given = pose.morph_weights.get(ii).filter(|w| !w.is_empty());
                let defaults = &self.default_weights[ii];
                let src = given.unwrap_or(defaults);
                self.scratch_weights.clear();
                self.scratch_weights
                    .extend((0..inst.target_count).map(|t| src.get(t).copied().unwrap_or(0.0)));
                queue.write_buffer(
                    &inst.weight_buffer,
                    0,
                    bytemuck::cast_slice(&self.scratch_weights),
                );
            }
        }
        for p in &self.primitives {
            if !p.skinned_by_joints {
                let world = pose.joint_world[self.instances[p.instance].joint];
                queue.write_buffer(&p.params, 0, bytemuck::cast_slice(&world.to_cols_array()));
            }
        }
        Ok(())
    }

    /// Records the skinning compute pass for every primitive.
    pub(crate) fn encode_skinning(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &SkinningPipeline,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("skinning"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&pipeline.pipeline);
        for p in &self.primitives {
            pass.set_bind_group(0, &p.bind_group, &[]);
            pass.dispatch_workgroups(skinning::workgroups(p.vertex_count), 1, 1);
        }
    }

    /// The skinned vertex buffer of each drawn primitive, with its vertex count (world
    /// space, [`GpuVertex`] layout), for readback in tests and tools.
    pub fn skinned_buffers(&self) -> impl Iterator<Item = (&wgpu::Buffer, u32)> {
        self.primitives.iter().map(|p| (&p.skinned, p.vertex_count))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_triangulate() {
        let mut p = Primitive {
            topology: Topology::TriangleStrip,
            positions: vec![Vec3::ZERO; 5],
            normals: None,
            tangents: None,
            uvs: [None, None],
            colors: None,
            influences: None,
            indices: None,
            material: None,
            targets: vec![],
        };
        assert_eq!(
            triangle_indices(&p).unwrap(),
            vec![0, 1, 2, 2, 1, 3, 2, 3, 4]
        );
        p.topology = Topology::TriangleFan;
        assert_eq!(
            triangle_indices(&p).unwrap(),
            vec![0, 1, 2, 0, 2, 3, 0, 3, 4]
        );
        p.topology = Topology::Lines;
        assert!(triangle_indices(&p).is_none());
    }

    #[test]
    fn tangents_follow_u_direction() {
        // A quad in the XY plane, normal +Z, u along +X, v along -Y (glTF UVs).
        let pos = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let nrm = [Vec3::Z; 4];
        let uv = [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ];
        let t = generate_tangents(&pos, &nrm, &uv, &[0, 1, 2, 0, 2, 3]);
        for v in t {
            assert!((v.truncate() - Vec3::X).length() < 1e-6, "{v}");
            // bitangent = w * (n x t) = w * +Y must point up the image (+Y here, as V
            // grows downwards along -Y).
            assert_eq!(v.w, 1.0);
        }
    }
}
