//! glTF 2.0 import: bytes → [`Asset`].
//!
//! ```text
//!  bytes ─▶ GLB split / JSON ─▶ schema (serde) ─▶ buffers (URIs checked, sizes checked)
//!        ─▶ hierarchy (forest check) ─▶ Skeleton ─▶ meshes, skins, materials, images, clips
//! ```
//!
//! Every size from the file is compared with the bytes really present before anything is
//! allocated, and all decoded data counts against [`ImportOptions::max_decoded_bytes`].
//! Nothing here panics on file data.

use crate::accessor::{Comp, dims, to_f32, to_u32};
use crate::asset::{
    AlphaMode, Asset, Filter, Image, Material, Mesh, MeshInstance, MorphTarget, Primitive, Sampler,
    SceneInfo, Skin, Texture, TextureRef, TextureTransform, Topology, Wrap,
};
use crate::error::{ImportError, ImportErrorKind as K};
use crate::{glb, json, uri};
use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use puppetry_anim::{Clip, Interpolation, Track, WeightsTrack};
use puppetry_rig::skinning::Influences;
use puppetry_rig::{JointIndex, RawJoint, RawSkeleton, Skeleton, Transform};
use std::borrow::Cow;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Extensions whose presence in `extensionsRequired` is accepted.
pub const SUPPORTED_EXTENSIONS: [&str; 3] = [
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
];

/// How to import.
#[derive(Clone, Debug)]
pub struct ImportOptions {
    /// Scene to import; `None`: the file's default `scene`, else scene 0, else (a file
    /// without scenes) every node that has no parent.
    pub scene: Option<usize>,
    /// Upper bound on all bytes read from external files and decoded (buffers, vertex
    /// data, images, keys), in bytes. Default 1 GiB.
    pub max_decoded_bytes: u64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            scene: None,
            max_decoded_bytes: 1 << 30,
        }
    }
}

/// Imports a `.gltf` or `.glb` file (told apart by the GLB magic, not the extension).
/// External URIs resolve inside the file's folder only.
///
/// # Errors
/// Any I/O failure or invalid content, as an [`ImportError`] naming the file, the JSON
/// pointer and the problem.
pub fn import(path: &Path, options: &ImportOptions) -> Result<Asset, ImportError> {
    let err = |kind| ImportError {
        file: path.to_path_buf(),
        pointer: String::new(),
        kind,
    };
    let io = |source| {
        err(K::Io {
            path: path.to_path_buf(),
            source,
        })
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    if len > options.max_decoded_bytes {
        return Err(err(K::TooLarge {
            requested: len,
            limit: options.max_decoded_bytes,
        }));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(len).read_to_end(&mut bytes).map_err(io)?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    import_slice(&bytes, Some(&base), path, options)
}

/// Imports glTF JSON or GLB bytes. `base_dir` is the folder external URIs resolve in
/// (`None`: only embedded and `data:` buffers are allowed); `source_name` names the file
/// in errors and in [`Asset::source`].
///
/// # Errors
/// Invalid content, as an [`ImportError`] naming `source_name`, the JSON pointer and the
/// problem.
pub fn import_slice(
    bytes: &[u8],
    base_dir: Option<&Path>,
    source_name: &Path,
    options: &ImportOptions,
) -> Result<Asset, ImportError> {
    let mut budget = Budget {
        used: 0,
        limit: options.max_decoded_bytes,
    };
    run(bytes, base_dir, source_name, options, &mut budget).map_err(|f| ImportError {
        file: source_name.to_path_buf(),
        pointer: f.pointer,
        kind: f.kind,
    })
}

/// An error before the file name is attached.
struct Fail {
    pointer: String,
    kind: K,
}

type R<T> = Result<T, Fail>;

fn fail(pointer: impl Into<String>, kind: K) -> Fail {
    Fail {
        pointer: pointer.into(),
        kind,
    }
}

fn invalid(pointer: impl Into<String>, msg: impl Into<String>) -> Fail {
    fail(pointer, K::Invalid(msg.into()))
}

fn bounds(pointer: impl Into<String>, msg: impl Into<String>) -> Fail {
    fail(pointer, K::Bounds(msg.into()))
}

fn check_index(
    pointer: impl Into<String>,
    what: &'static str,
    index: usize,
    count: usize,
) -> R<usize> {
    if index < count {
        Ok(index)
    } else {
        Err(fail(pointer, K::Index { what, index, count }))
    }
}

fn finite(pointer: &str, what: &str, values: &[f32]) -> R<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(fail(
            pointer,
            K::NotFinite(format!(
                "{what}: value {i} ({})",
                values.get(i).copied().unwrap_or(0.0)
            )),
        )),
    }
}

struct Budget {
    used: u64,
    limit: u64,
}

impl Budget {
    fn take(&mut self, bytes: u64, pointer: &str) -> R<()> {
        let requested = self.used.saturating_add(bytes);
        if requested > self.limit {
            return Err(fail(
                pointer,
                K::TooLarge {
                    requested,
                    limit: self.limit,
                },
            ));
        }
        self.used = requested;
        Ok(())
    }

    fn remaining(&self) -> u64 {
        self.limit.saturating_sub(self.used)
    }
}

/// What an accessor holds, after validation.
#[derive(Clone, Copy)]
struct Meta {
    count: usize,
    comps: usize,
    comp: Comp,
    normalized: bool,
}

struct Ctx<'a> {
    doc: &'a json::Root,
    buffers: Vec<Cow<'a, [u8]>>,
    budget: &'a mut Budget,
    base_dir: Option<&'a Path>,
}

fn run(
    bytes: &[u8],
    base_dir: Option<&Path>,
    source_name: &Path,
    options: &ImportOptions,
    budget: &mut Budget,
) -> R<Asset> {
    let (json_bytes, bin) = if glb::is_glb(bytes) {
        glb::split(bytes).map_err(|(p, m)| fail(p, K::Glb(m)))?
    } else {
        let first = bytes
            .strip_prefix(b"\xEF\xBB\xBF")
            .unwrap_or(bytes)
            .iter()
            .find(|b| !b.is_ascii_whitespace());
        if first != Some(&b'{') {
            return Err(fail(
                "",
                K::NotGltf {
                    start: bytes.iter().take(4).copied().collect(),
                },
            ));
        }
        (bytes, None)
    };
    let doc = json::parse(json_bytes).map_err(|(p, m)| fail(p, K::Json(m)))?;
    if !doc.asset.version.starts_with("2.") {
        return Err(fail(
            "/asset/version",
            K::Version {
                version: doc.asset.version.clone(),
            },
        ));
    }
    for (i, ext) in doc.extensions_required.iter().enumerate() {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(fail(
                format!("/extensionsRequired/{i}"),
                K::UnsupportedExtension { name: ext.clone() },
            ));
        }
    }
    let mut ctx = Ctx {
        doc: &doc,
        buffers: Vec::new(),
        budget,
        base_dir,
    };
    ctx.load_buffers(bin)?;
    ctx.check_views()?;

    // Hierarchy and the scene's skeleton.
    let parents = parents(&doc)?;
    let (scene_index, roots) = choose_scene(&doc, options, &parents)?;
    let mut order = Vec::new();
    let mut stack: Vec<usize> = roots.iter().rev().copied().collect();
    while let Some(n) = stack.pop() {
        order.push(n);
        if let Some(node) = doc.nodes.get(n) {
            stack.extend(node.children.iter().rev());
        }
    }
    let mut raw_of_node = vec![None; doc.nodes.len()];
    for (r, &n) in order.iter().enumerate() {
        if let Some(slot) = raw_of_node.get_mut(n) {
            *slot = Some(r);
        }
    }
    let mut raw = RawSkeleton::default();
    for &n in &order {
        let Some(node) = doc.nodes.get(n) else {
            continue;
        };
        raw.joints.push(RawJoint {
            name: node.name.clone(),
            parent: parents
                .get(n)
                .copied()
                .flatten()
                .and_then(|p| raw_of_node.get(p).copied().flatten()),
            rest: node_rest(node, n)?,
        });
    }
    let (skeleton, raw_to_joint) =
        Skeleton::build(&raw).map_err(|e| fail("/nodes", K::Hierarchy(e.to_string())))?;
    let mut node_of_joint = vec![0usize; order.len()];
    let mut joint_of_node: Vec<Option<JointIndex>> = vec![None; doc.nodes.len()];
    for (r, &n) in order.iter().enumerate() {
        let j = raw_to_joint.get(r).copied().unwrap_or_default();
        if let Some(slot) = node_of_joint.get_mut(j.get()) {
            *slot = n;
        }
        if let Some(slot) = joint_of_node.get_mut(n) {
            *slot = Some(j);
        }
    }

    let mut meshes = Vec::with_capacity(doc.meshes.len());
    for i in 0..doc.meshes.len() {
        meshes.push(ctx.mesh(i)?);
    }

    // Instances, in skeleton order; which skins the scene uses.
    let mut instances = Vec::new();
    let mut skin_used = vec![false; doc.skins.len()];
    for (j, &n) in node_of_joint.iter().enumerate() {
        let Some(node) = doc.nodes.get(n) else {
            continue;
        };
        let Some(m) = node.mesh else { continue };
        let m = check_index(format!("/nodes/{n}/mesh"), "mesh", m, meshes.len())?;
        let skin = match node.skin {
            Some(s) => {
                let s = check_index(format!("/nodes/{n}/skin"), "skin", s, doc.skins.len())?;
                if let Some(u) = skin_used.get_mut(s) {
                    *u = true;
                }
                Some(s)
            }
            None => None,
        };
        let mesh = meshes.get(m).ok_or_else(|| invalid("", "mesh vanished"))?;
        let weights = match &node.weights {
            Some(w) => {
                let ptr = format!("/nodes/{n}/weights");
                if w.len() != mesh.weights.len() {
                    return Err(invalid(
                        ptr,
                        format!(
                            "{} weights but mesh {m} has {} morph targets",
                            w.len(),
                            mesh.weights.len()
                        ),
                    ));
                }
                finite(&ptr, "weight", w)?;
                Some(w.clone())
            }
            None => None,
        };
        instances.push(MeshInstance {
            joint: JointIndex(j as u32),
            mesh: m,
            skin,
            weights,
        });
    }

    let mut skins = Vec::with_capacity(doc.skins.len());
    for s in 0..doc.skins.len() {
        let used = skin_used.get(s).copied().unwrap_or(false);
        skins.push(ctx.skin(s, used, &joint_of_node, scene_index)?);
    }
    for inst in &instances {
        let (Some(s), Some(mesh)) = (inst.skin, meshes.get(inst.mesh)) else {
            continue;
        };
        let joint_count = skins.get(s).map_or(0, |s| s.joints.len());
        for (k, prim) in mesh.primitives.iter().enumerate() {
            let ptr = format!("/meshes/{}/primitives/{k}/attributes", inst.mesh);
            let Some(inf) = &prim.influences else {
                return Err(invalid(
                    ptr,
                    format!(
                        "mesh {} is drawn with skin {s} but has no JOINTS_0/WEIGHTS_0",
                        inst.mesh
                    ),
                ));
            };
            for (slot, (&jt, &w)) in inf.joints.iter().zip(&inf.weights).enumerate() {
                if w != 0.0 && usize::from(jt) >= joint_count {
                    let per = inf.per_vertex.max(1);
                    return Err(fail(
                        format!("{ptr}/JOINTS_{}", (slot % per) / 4),
                        K::Index {
                            what: "skin joint",
                            index: usize::from(jt),
                            count: joint_count,
                        },
                    ));
                }
            }
        }
    }

    let images = (0..doc.images.len())
        .map(|i| ctx.image(i))
        .collect::<R<Vec<_>>>()?;
    let textures = doc
        .textures
        .iter()
        .enumerate()
        .map(|(i, t)| texture(&doc, i, t, images.len()))
        .collect::<R<Vec<_>>>()?;
    let materials = doc
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| material(i, m, textures.len()))
        .collect::<R<Vec<_>>>()?;
    let mut clips = Vec::with_capacity(doc.animations.len());
    for a in 0..doc.animations.len() {
        clips.push(ctx.animation(a, &joint_of_node, &meshes)?);
    }

    Ok(Asset {
        source: source_name.to_path_buf(),
        scene: scene_index.unwrap_or(0),
        scenes: doc
            .scenes
            .iter()
            .map(|s| SceneInfo {
                name: s.name.clone(),
                roots: s.nodes.clone(),
            })
            .collect(),
        skeleton,
        node_of_joint,
        joint_of_node,
        node_names: doc.nodes.iter().map(|n| n.name.clone()).collect(),
        skins,
        meshes,
        instances,
        materials,
        textures,
        images,
        clips,
        extensions_used: doc.extensions_used.clone(),
        extensions_required: doc.extensions_required.clone(),
    })
}

/// Parent of every node; errors for out-of-range children, two parents and cycles.
fn parents(doc: &json::Root) -> R<Vec<Option<usize>>> {
    let n = doc.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for (i, node) in doc.nodes.iter().enumerate() {
        for (k, &c) in node.children.iter().enumerate() {
            let ptr = format!("/nodes/{i}/children/{k}");
            check_index(&ptr, "node", c, n)?;
            if c == i {
                return Err(fail(
                    ptr,
                    K::Hierarchy(format!("node {i} is its own child")),
                ));
            }
            let slot = parent
                .get_mut(c)
                .ok_or_else(|| invalid(&ptr, "node vanished"))?;
            if let Some(p) = *slot {
                return Err(fail(
                    ptr,
                    K::Hierarchy(format!("node {c} has two parents: node {p} and node {i}")),
                ));
            }
            *slot = Some(i);
        }
    }
    // Every node has at most one parent, so a cycle is a loop when walking up.
    let mut walk_of = vec![usize::MAX; n];
    for start in 0..n {
        if walk_of.get(start) != Some(&usize::MAX) {
            continue;
        }
        let mut j = start;
        loop {
            match walk_of.get(j) {
                Some(&w) if w == start => {
                    return Err(fail(
                        format!("/nodes/{j}/children"),
                        K::Hierarchy(format!("the node hierarchy has a cycle through node {j}")),
                    ));
                }
                Some(&w) if w != usize::MAX => break,
                _ => {}
            }
            if let Some(w) = walk_of.get_mut(j) {
                *w = start;
            }
            match parent.get(j).copied().flatten() {
                Some(p) => j = p,
                None => break,
            }
        }
    }
    Ok(parent)
}

fn choose_scene(
    doc: &json::Root,
    options: &ImportOptions,
    parents: &[Option<usize>],
) -> R<(Option<usize>, Vec<usize>)> {
    let index = match (options.scene, doc.scene) {
        (Some(s), _) => Some(check_index("/scenes", "scene", s, doc.scenes.len())?),
        (None, Some(s)) => Some(check_index("/scene", "scene", s, doc.scenes.len())?),
        (None, None) if !doc.scenes.is_empty() => Some(0),
        (None, None) => None,
    };
    let Some(index) = index else {
        let roots = (0..doc.nodes.len())
            .filter(|&n| parents.get(n).copied().flatten().is_none())
            .collect();
        return Ok((None, roots));
    };
    let scene = doc
        .scenes
        .get(index)
        .ok_or_else(|| invalid("/scenes", "scene vanished"))?;
    let mut seen = vec![false; doc.nodes.len()];
    for (k, &r) in scene.nodes.iter().enumerate() {
        let ptr = format!("/scenes/{index}/nodes/{k}");
        check_index(&ptr, "node", r, doc.nodes.len())?;
        if let Some(p) = parents.get(r).copied().flatten() {
            return Err(fail(
                ptr,
                K::Hierarchy(format!("scene root node {r} is a child of node {p}")),
            ));
        }
        if let Some(s) = seen.get_mut(r) {
            if *s {
                return Err(fail(ptr, K::Hierarchy(format!("node {r} is listed twice"))));
            }
            *s = true;
        }
    }
    Ok((Some(index), scene.nodes.clone()))
}

fn node_rest(node: &json::Node, n: usize) -> R<Transform> {
    if let Some(m) = &node.matrix {
        let ptr = format!("/nodes/{n}/matrix");
        finite(&ptr, "matrix", m)?;
        let row3 = [m[3], m[7], m[11], m[15]];
        if row3[0].abs() > 1e-6
            || row3[1].abs() > 1e-6
            || row3[2].abs() > 1e-6
            || (row3[3] - 1.0).abs() > 1e-6
        {
            return Err(invalid(
                ptr,
                format!("matrix is not affine: last row is {row3:?}, expected [0, 0, 0, 1]"),
            ));
        }
        let mat = Mat4::from_cols_array(m);
        let t = Transform::from_mat4(mat);
        if t.is_finite() {
            return Ok(t);
        }
        // A singular matrix (zero scale) has no rotation to recover.
        return Ok(Transform::from_trs(
            mat.w_axis.truncate(),
            Quat::IDENTITY,
            Vec3::new(
                mat.x_axis.truncate().length(),
                mat.y_axis.truncate().length(),
                mat.z_axis.truncate().length(),
            ),
        ));
    }
    let t = node.translation.unwrap_or([0.0; 3]);
    let r = node.rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let s = node.scale.unwrap_or([1.0; 3]);
    finite(&format!("/nodes/{n}/translation"), "translation", &t)?;
    finite(&format!("/nodes/{n}/rotation"), "rotation", &r)?;
    finite(&format!("/nodes/{n}/scale"), "scale", &s)?;
    let q = unit_quat(Quat::from_array(r)).ok_or_else(|| {
        invalid(
            format!("/nodes/{n}/rotation"),
            format!("rotation {r:?} has length 0, not a unit quaternion"),
        )
    })?;
    Ok(Transform::from_trs(
        Vec3::from_array(t),
        q,
        Vec3::from_array(s),
    ))
}

/// Normalizes in f64, so that huge (squares past f32) and tiny finite quaternions become
/// unit ones too; `None` for a zero quaternion.
fn unit_quat(q: Quat) -> Option<Quat> {
    let v = q.to_array().map(f64::from);
    let len = v.iter().map(|c| c * c).sum::<f64>().sqrt();
    if !(len > 1e-30 && len.is_finite()) {
        return None;
    }
    // Already unit to f32 precision: keep the bits, so export → import → export is stable.
    if (len - 1.0).abs() < 1e-6 {
        return Some(q);
    }
    let u = v.map(|c| (c / len) as f32);
    Some(Quat::from_array(u))
}

fn vec3s(v: &[f32]) -> Vec<Vec3> {
    v.chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

fn vec4s(v: &[f32]) -> Vec<Vec4> {
    v.chunks_exact(4)
        .map(|c| Vec4::new(c[0], c[1], c[2], c[3]))
        .collect()
}

fn vec2s(v: &[f32]) -> Vec<Vec2> {
    v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()
}

/// Allowed component encodings of an attribute: `(component, must be normalized)`;
/// `None` for the normalized flag means either.
type Allowed = &'static [(Comp, Option<bool>)];

const FLOAT: Allowed = &[(Comp::F32, None)];
const POSITION_COMPS: Allowed = &[
    (Comp::F32, None),
    (Comp::I8, None),
    (Comp::U8, None),
    (Comp::I16, None),
    (Comp::U16, None),
];
const NORMAL_COMPS: Allowed = &[
    (Comp::F32, None),
    (Comp::I8, Some(true)),
    (Comp::I16, Some(true)),
];
const DELTA_COMPS: Allowed = &[(Comp::F32, None), (Comp::I8, None), (Comp::I16, None)];
const UNORM_COMPS: Allowed = &[
    (Comp::F32, None),
    (Comp::U8, Some(true)),
    (Comp::U16, Some(true)),
];
const ANY_NORM_COMPS: Allowed = &[
    (Comp::F32, None),
    (Comp::I8, Some(true)),
    (Comp::U8, Some(true)),
    (Comp::I16, Some(true)),
    (Comp::U16, Some(true)),
];
const JOINT_COMPS: Allowed = &[(Comp::U8, Some(false)), (Comp::U16, Some(false))];
const INDEX_COMPS: Allowed = &[
    (Comp::U8, Some(false)),
    (Comp::U16, Some(false)),
    (Comp::U32, Some(false)),
];

impl<'a> Ctx<'a> {
    fn load_buffers(&mut self, bin: Option<&'a [u8]>) -> R<()> {
        let doc = self.doc;
        let mut out: Vec<Cow<'a, [u8]>> = Vec::with_capacity(doc.buffers.len());
        for (i, b) in doc.buffers.iter().enumerate() {
            let ptr = format!("/buffers/{i}");
            let len = b.byte_length;
            match &b.uri {
                None => {
                    let Some(bin) = bin.filter(|_| i == 0) else {
                        return Err(invalid(
                            ptr,
                            "buffer has no uri and is not the GLB BIN chunk (only buffer 0 of a GLB may omit it)",
                        ));
                    };
                    if len > bin.len() as u64 {
                        return Err(bounds(
                            format!("{ptr}/byteLength"),
                            format!(
                                "byteLength {len} but the GLB BIN chunk has {} bytes",
                                bin.len()
                            ),
                        ));
                    }
                    out.push(Cow::Borrowed(bin.get(..len as usize).unwrap_or(&[])));
                }
                Some(u) => {
                    self.budget.take(len, &format!("{ptr}/byteLength"))?;
                    let resolved = uri::resolve(
                        u,
                        self.base_dir,
                        self.budget.remaining().saturating_add(len),
                    )
                    .map_err(|(uri, reason)| fail(format!("{ptr}/uri"), K::Uri { uri, reason }))?;
                    let data = match resolved {
                        uri::Resolved::Data(d) => d,
                        uri::Resolved::File(path) => read_at_most(&path, len, &ptr)?,
                    };
                    if (data.len() as u64) < len {
                        return Err(bounds(
                            format!("{ptr}/byteLength"),
                            format!(
                                "byteLength {len} but the data has only {} bytes",
                                data.len()
                            ),
                        ));
                    }
                    let mut data = data;
                    data.truncate(len as usize);
                    out.push(Cow::Owned(data));
                }
            }
        }
        self.buffers = out;
        Ok(())
    }

    fn check_views(&self) -> R<()> {
        for (i, v) in self.doc.buffer_views.iter().enumerate() {
            let ptr = format!("/bufferViews/{i}");
            check_index(
                format!("{ptr}/buffer"),
                "buffer",
                v.buffer,
                self.buffers.len(),
            )?;
            let blen = self.buffers.get(v.buffer).map_or(0, |b| b.len() as u64);
            let end = v.byte_offset.checked_add(v.byte_length);
            if end.is_none_or(|e| e > blen) {
                return Err(bounds(
                    ptr,
                    format!(
                        "byteOffset {} + byteLength {} is past the end of buffer {} ({blen} bytes)",
                        v.byte_offset, v.byte_length, v.buffer
                    ),
                ));
            }
            if let Some(s) = v.byte_stride
                && (!(4..=252).contains(&s) || !s.is_multiple_of(4))
            {
                return Err(invalid(
                    format!("{ptr}/byteStride"),
                    format!("byteStride {s} is not a multiple of 4 in 4..=252"),
                ));
            }
        }
        Ok(())
    }

    /// The bytes of a buffer view and its stride.
    fn view(&self, index: usize, pointer: &str) -> R<(&[u8], Option<usize>)> {
        view_of(self.doc, &self.buffers, index, pointer)
    }

    /// Validates accessor `index` (referenced from `from`) against the allowed types.
    fn meta(
        &self,
        index: usize,
        from: &str,
        what: &str,
        kinds: &[&str],
        allowed: Allowed,
    ) -> R<(Meta, usize, usize)> {
        let acc = self.doc.accessors.get(index).ok_or_else(|| {
            fail(
                from,
                K::Index {
                    what: "accessor",
                    index,
                    count: self.doc.accessors.len(),
                },
            )
        })?;
        let ptr = format!("/accessors/{index}");
        let comp = Comp::from_code(acc.component_type).ok_or_else(|| {
            invalid(
                format!("{ptr}/componentType"),
                format!(
                    "componentType {} is not one of 5120, 5121, 5122, 5123, 5125, 5126",
                    acc.component_type
                ),
            )
        })?;
        let (cols, rows) = dims(&acc.kind).ok_or_else(|| {
            invalid(
                format!("{ptr}/type"),
                format!("type {:?} is not SCALAR, VECn or MATn", acc.kind),
            )
        })?;
        if acc.normalized && matches!(comp, Comp::F32 | Comp::U32) {
            return Err(invalid(
                format!("{ptr}/normalized"),
                format!("normalized is not allowed for {}", comp.name()),
            ));
        }
        if !kinds.contains(&acc.kind.as_str()) {
            return Err(invalid(
                from,
                format!(
                    "{what} must be {} but accessor {index} is {}",
                    kinds.join(" or "),
                    acc.kind
                ),
            ));
        }
        let ok = allowed
            .iter()
            .any(|&(c, n)| c == comp && n.is_none_or(|n| n == acc.normalized));
        if !ok {
            let list: Vec<String> = allowed
                .iter()
                .map(|(c, n)| match n {
                    Some(true) => format!("normalized {}", c.name()),
                    Some(false) => format!("unnormalized {}", c.name()),
                    None => c.name().to_owned(),
                })
                .collect();
            return Err(invalid(
                from,
                format!(
                    "{what} must be {} but accessor {index} is {}{}",
                    list.join(", "),
                    if acc.normalized { "normalized " } else { "" },
                    comp.name()
                ),
            ));
        }
        if acc.count == 0 {
            return Err(invalid(
                format!("{ptr}/count"),
                "count 0 (must be at least 1)",
            ));
        }
        let count = usize::try_from(acc.count)
            .ok()
            .filter(|&c| c <= u32::MAX as usize)
            .ok_or_else(|| {
                bounds(
                    format!("{ptr}/count"),
                    format!("count {} is too large", acc.count),
                )
            })?;
        Ok((
            Meta {
                count,
                comps: cols * rows,
                comp,
                normalized: acc.normalized,
            },
            cols,
            rows,
        ))
    }

    /// Decodes an accessor (base data and sparse substitution) after [`Self::meta`].
    fn decode<T: Copy + Default>(
        &mut self,
        index: usize,
        from: &str,
        what: &str,
        kinds: &[&str],
        allowed: Allowed,
        conv: fn(Comp, bool, &[u8]) -> T,
    ) -> R<(Meta, Vec<T>)> {
        let (meta, cols, rows) = self.meta(index, from, what, kinds, allowed)?;
        let doc = self.doc;
        let acc = doc
            .accessors
            .get(index)
            .ok_or_else(|| invalid(from, "accessor vanished"))?;
        let ptr = format!("/accessors/{index}");
        let csize = meta.comp.size();
        // Matrix columns are padded to 4 bytes.
        let col_stride = if cols > 1 {
            (rows * csize).div_ceil(4) * 4
        } else {
            rows * csize
        };
        let elem = cols * col_stride;
        let total = meta.count * meta.comps;
        let out_bytes = (total as u64).saturating_mul(std::mem::size_of::<T>() as u64);
        let mut out: Vec<T>;
        match acc.buffer_view {
            Some(bv) => {
                let budget_ptr = format!("{ptr}/count");
                let (data, stride) = view_of(doc, &self.buffers, bv, &format!("{ptr}/bufferView"))?;
                let stride = stride.unwrap_or(elem);
                if stride < elem {
                    return Err(invalid(
                        format!("/bufferViews/{bv}/byteStride"),
                        format!(
                            "byteStride {stride} is smaller than the {elem}-byte elements of accessor {index}"
                        ),
                    ));
                }
                let offset = acc.byte_offset;
                let needed = (meta.count as u64 - 1)
                    .checked_mul(stride as u64)
                    .and_then(|x| x.checked_add(elem as u64))
                    .and_then(|x| x.checked_add(offset));
                if needed.is_none_or(|n| n > data.len() as u64) {
                    return Err(bounds(
                        ptr,
                        format!(
                            "byteOffset {offset} + count {} × stride {stride} needs {} bytes but bufferView {bv} has {}",
                            meta.count,
                            needed.map_or_else(|| "more than 2^64".to_owned(), |n| n.to_string()),
                            data.len()
                        ),
                    ));
                }
                self.budget.take(out_bytes, &budget_ptr)?;
                out = Vec::with_capacity(total);
                let offset = offset as usize;
                for i in 0..meta.count {
                    let base = offset + i * stride;
                    for c in 0..cols {
                        for r in 0..rows {
                            let o = base + c * col_stride + r * csize;
                            let b = data.get(o..o + csize).ok_or_else(|| {
                                bounds(&ptr, format!("element {i} is outside bufferView {bv}"))
                            })?;
                            out.push(conv(meta.comp, meta.normalized, b));
                        }
                    }
                }
            }
            None => {
                if acc.sparse.is_none() {
                    return Err(invalid(
                        ptr,
                        "accessor has neither bufferView nor sparse data (an all-zero attribute is not supported)",
                    ));
                }
                self.budget.take(out_bytes, &format!("{ptr}/count"))?;
                out = vec![T::default(); total];
            }
        }
        if let Some(sp) = &acc.sparse {
            let sptr = format!("{ptr}/sparse");
            if sp.count == 0 || sp.count > meta.count as u64 {
                return Err(invalid(
                    format!("{sptr}/count"),
                    format!("sparse count {} is not in 1..={}", sp.count, meta.count),
                ));
            }
            let n = sp.count as usize;
            let icomp = Comp::from_code(sp.indices.component_type)
                .filter(|c| matches!(c, Comp::U8 | Comp::U16 | Comp::U32))
                .ok_or_else(|| {
                    invalid(
                        format!("{sptr}/indices/componentType"),
                        format!(
                            "componentType {} is not 5121, 5123 or 5125",
                            sp.indices.component_type
                        ),
                    )
                })?;
            let (idata, _) = view_of(
                doc,
                &self.buffers,
                sp.indices.buffer_view,
                &format!("{sptr}/indices/bufferView"),
            )?;
            let (vdata, _) = view_of(
                doc,
                &self.buffers,
                sp.values.buffer_view,
                &format!("{sptr}/values/bufferView"),
            )?;
            let need_i = (n as u64)
                .checked_mul(icomp.size() as u64)
                .and_then(|x| x.checked_add(sp.indices.byte_offset));
            if need_i.is_none_or(|x| x > idata.len() as u64) {
                return Err(bounds(
                    format!("{sptr}/indices"),
                    format!(
                        "byteOffset {} + count {n} × {} bytes is past the {} bytes of bufferView {}",
                        sp.indices.byte_offset,
                        icomp.size(),
                        idata.len(),
                        sp.indices.buffer_view
                    ),
                ));
            }
            let need_v = (n as u64)
                .checked_mul(elem as u64)
                .and_then(|x| x.checked_add(sp.values.byte_offset));
            if need_v.is_none_or(|x| x > vdata.len() as u64) {
                return Err(bounds(
                    format!("{sptr}/values"),
                    format!(
                        "byteOffset {} + count {n} × {elem} bytes is past the {} bytes of bufferView {}",
                        sp.values.byte_offset,
                        vdata.len(),
                        sp.values.buffer_view
                    ),
                ));
            }
            let ioff = sp.indices.byte_offset as usize;
            let voff = sp.values.byte_offset as usize;
            let mut previous: Option<u32> = None;
            for k in 0..n {
                let o = ioff + k * icomp.size();
                let b = idata
                    .get(o..o + icomp.size())
                    .ok_or_else(|| bounds(format!("{sptr}/indices"), "outside its bufferView"))?;
                let target = to_u32(icomp, false, b);
                if previous.is_some_and(|p| target <= p) {
                    return Err(invalid(
                        format!("{sptr}/indices"),
                        format!("sparse index {k} ({target}) is not greater than the one before"),
                    ));
                }
                if target as usize >= meta.count {
                    return Err(bounds(
                        format!("{sptr}/indices"),
                        format!(
                            "sparse index {k} ({target}) is past the accessor's count {}",
                            meta.count
                        ),
                    ));
                }
                previous = Some(target);
                let base = voff + k * elem;
                let mut slot = target as usize * meta.comps;
                for c in 0..cols {
                    for r in 0..rows {
                        let o = base + c * col_stride + r * csize;
                        let b = vdata.get(o..o + csize).ok_or_else(|| {
                            bounds(format!("{sptr}/values"), "outside its bufferView")
                        })?;
                        if let Some(dst) = out.get_mut(slot) {
                            *dst = conv(meta.comp, meta.normalized, b);
                        }
                        slot += 1;
                    }
                }
            }
        }
        Ok((meta, out))
    }

    fn floats(
        &mut self,
        index: usize,
        from: &str,
        what: &str,
        kinds: &[&str],
        allowed: Allowed,
    ) -> R<(Meta, Vec<f32>)> {
        let (meta, v) = self.decode(index, from, what, kinds, allowed, to_f32)?;
        finite(&format!("/accessors/{index}"), what, &v)?;
        Ok((meta, v))
    }

    fn ints(
        &mut self,
        index: usize,
        from: &str,
        what: &str,
        kinds: &[&str],
        allowed: Allowed,
    ) -> R<(Meta, Vec<u32>)> {
        self.decode(index, from, what, kinds, allowed, to_u32)
    }

    fn mesh(&mut self, i: usize) -> R<Mesh> {
        let doc = self.doc;
        let m = doc
            .meshes
            .get(i)
            .ok_or_else(|| invalid("/meshes", "mesh vanished"))?;
        if m.primitives.is_empty() {
            return Err(invalid(
                format!("/meshes/{i}/primitives"),
                "mesh has no primitives",
            ));
        }
        let mut primitives = Vec::with_capacity(m.primitives.len());
        for (k, p) in m.primitives.iter().enumerate() {
            primitives.push(self.primitive(i, k, p)?);
        }
        let targets = primitives.first().map_or(0, |p| p.targets.len());
        for (k, p) in primitives.iter().enumerate() {
            if p.targets.len() != targets {
                return Err(invalid(
                    format!("/meshes/{i}/primitives/{k}/targets"),
                    format!(
                        "{} morph targets but primitive 0 has {targets}",
                        p.targets.len()
                    ),
                ));
            }
        }
        let weights = match &m.weights {
            Some(w) => {
                let ptr = format!("/meshes/{i}/weights");
                if w.len() != targets {
                    return Err(invalid(
                        ptr,
                        format!(
                            "{} weights but the primitives have {targets} morph targets",
                            w.len()
                        ),
                    ));
                }
                finite(&ptr, "weight", w)?;
                w.clone()
            }
            None => vec![0.0; targets],
        };
        let target_names = m
            .extras
            .as_ref()
            .and_then(|e| e.get("targetNames"))
            .and_then(|t| t.as_array())
            .and_then(|a| {
                a.iter()
                    .map(|v| v.as_str().map(str::to_owned))
                    .collect::<Option<Vec<_>>>()
            })
            .unwrap_or_default();
        Ok(Mesh {
            name: m.name.clone(),
            primitives,
            weights,
            target_names,
        })
    }

    fn primitive(&mut self, mi: usize, k: usize, p: &json::Primitive) -> R<Primitive> {
        let ptr = format!("/meshes/{mi}/primitives/{k}");
        let attr = |name: &str| p.attributes.get(name).copied();
        let aptr = |name: &str| format!("{ptr}/attributes/{name}");
        let pos = attr("POSITION")
            .ok_or_else(|| invalid(format!("{ptr}/attributes"), "primitive has no POSITION"))?;
        let (pm, pv) = self.floats(
            pos,
            &aptr("POSITION"),
            "POSITION",
            &["VEC3"],
            POSITION_COMPS,
        )?;
        let n = pm.count;
        let check_count = |name: &str, m: &Meta| -> R<()> {
            if m.count == n {
                Ok(())
            } else {
                Err(invalid(
                    aptr(name),
                    format!("{name} has count {} but POSITION has {n}", m.count),
                ))
            }
        };
        let get = |ctx: &mut Self,
                   name: &str,
                   kinds: &[&str],
                   allowed: Allowed|
         -> R<Option<(Meta, Vec<f32>)>> {
            let Some(a) = attr(name) else { return Ok(None) };
            let (m, v) = ctx.floats(a, &aptr(name), name, kinds, allowed)?;
            check_count(name, &m)?;
            Ok(Some((m, v)))
        };
        let normals = get(self, "NORMAL", &["VEC3"], NORMAL_COMPS)?.map(|(_, v)| vec3s(&v));
        let tangents = get(self, "TANGENT", &["VEC4"], NORMAL_COMPS)?.map(|(_, v)| vec4s(&v));
        let uv0 = get(self, "TEXCOORD_0", &["VEC2"], POSITION_COMPS)?.map(|(_, v)| vec2s(&v));
        let uv1 = get(self, "TEXCOORD_1", &["VEC2"], POSITION_COMPS)?.map(|(_, v)| vec2s(&v));
        let colors = get(self, "COLOR_0", &["VEC3", "VEC4"], UNORM_COMPS)?.map(|(m, v)| {
            if m.comps == 3 {
                vec3s(&v).into_iter().map(|c| c.extend(1.0)).collect()
            } else {
                vec4s(&v)
            }
        });

        // JOINTS_n / WEIGHTS_n sets, which must pair up and run 0, 1, 2, ...
        let set_numbers = |prefix: &str| -> Vec<usize> {
            let mut v: Vec<usize> = p
                .attributes
                .keys()
                .filter_map(|k| k.strip_prefix(prefix).and_then(|s| s.parse().ok()))
                .collect();
            v.sort_unstable();
            v
        };
        let jsets = set_numbers("JOINTS_");
        let wsets = set_numbers("WEIGHTS_");
        if jsets != wsets || jsets.iter().enumerate().any(|(i, &s)| i != s) {
            return Err(invalid(
                format!("{ptr}/attributes"),
                format!(
                    "JOINTS sets {jsets:?} and WEIGHTS sets {wsets:?} must both be 0, 1, 2, ..."
                ),
            ));
        }
        let influences = if jsets.is_empty() {
            None
        } else {
            let sets = jsets.len();
            let mut joint_sets = Vec::with_capacity(sets);
            let mut weight_sets = Vec::with_capacity(sets);
            for s in 0..sets {
                let jn = format!("JOINTS_{s}");
                let wn = format!("WEIGHTS_{s}");
                let ja = attr(&jn).ok_or_else(|| invalid(aptr(&jn), "missing"))?;
                let (jm, jv) = self.ints(ja, &aptr(&jn), &jn, &["VEC4"], JOINT_COMPS)?;
                check_count(&jn, &jm)?;
                let (_, wv) = get(self, &wn, &["VEC4"], UNORM_COMPS)?
                    .ok_or_else(|| invalid(aptr(&wn), "missing"))?;
                joint_sets.push(jv);
                weight_sets.push(wv);
            }
            let per_vertex = 4 * sets;
            self.budget
                .take((n * per_vertex * 6) as u64, &format!("{ptr}/attributes"))?;
            let mut joints = Vec::with_capacity(n * per_vertex);
            let mut weights = Vec::with_capacity(n * per_vertex);
            for v in 0..n {
                for (js, ws) in joint_sets.iter().zip(&weight_sets) {
                    for c in 0..4 {
                        let j = js.get(v * 4 + c).copied().unwrap_or(0);
                        joints.push(u16::try_from(j).unwrap_or(u16::MAX));
                        weights.push(ws.get(v * 4 + c).copied().unwrap_or(0.0));
                    }
                }
            }
            Some(Influences {
                per_vertex,
                joints,
                weights,
            })
        };

        let indices = match p.indices {
            Some(a) => {
                let from = format!("{ptr}/indices");
                let (_, v) = self.ints(a, &from, "indices", &["SCALAR"], INDEX_COMPS)?;
                if let Some((pos, &bad)) = v.iter().enumerate().find(|&(_, &x)| x as usize >= n) {
                    return Err(bounds(
                        from,
                        format!("index {pos} is {bad}, past the {n} vertices"),
                    ));
                }
                Some(v)
            }
            None => None,
        };
        let topology = match p.mode.unwrap_or(4) {
            0 => Topology::Points,
            1 => Topology::Lines,
            2 => Topology::LineLoop,
            3 => Topology::LineStrip,
            4 => Topology::Triangles,
            5 => Topology::TriangleStrip,
            6 => Topology::TriangleFan,
            m => {
                return Err(invalid(
                    format!("{ptr}/mode"),
                    format!("mode {m} is not in 0..=6"),
                ));
            }
        };
        let material = match p.material {
            Some(m) => Some(check_index(
                format!("{ptr}/material"),
                "material",
                m,
                self.doc.materials.len(),
            )?),
            None => None,
        };
        let mut targets = Vec::with_capacity(p.targets.len());
        for (t, target) in p.targets.iter().enumerate() {
            let one = |ctx: &mut Self, name: &str| -> R<Option<Vec<Vec3>>> {
                let Some(&a) = target.get(name) else {
                    return Ok(None);
                };
                let from = format!("{ptr}/targets/{t}/{name}");
                let (m, v) = ctx.floats(a, &from, name, &["VEC3"], DELTA_COMPS)?;
                if m.count != n {
                    return Err(invalid(
                        from,
                        format!("{name} has count {} but POSITION has {n}", m.count),
                    ));
                }
                Ok(Some(vec3s(&v)))
            };
            targets.push(MorphTarget {
                positions: one(self, "POSITION")?,
                normals: one(self, "NORMAL")?,
                tangents: one(self, "TANGENT")?,
            });
        }
        Ok(Primitive {
            topology,
            positions: vec3s(&pv),
            normals,
            tangents,
            uvs: [uv0, uv1],
            colors,
            influences,
            indices,
            material,
            targets,
        })
    }

    fn skin(
        &mut self,
        s: usize,
        used: bool,
        joint_of_node: &[Option<JointIndex>],
        scene: Option<usize>,
    ) -> R<Skin> {
        let doc = self.doc;
        let skin = doc
            .skins
            .get(s)
            .ok_or_else(|| invalid("/skins", "skin vanished"))?;
        let ptr = format!("/skins/{s}");
        if skin.joints.is_empty() {
            return Err(invalid(format!("{ptr}/joints"), "skin has no joints"));
        }
        let scene_name = scene.map_or_else(
            || "the imported root nodes".to_owned(),
            |s| format!("scene {s}"),
        );
        let mut joints = Vec::with_capacity(skin.joints.len());
        for (k, &n) in skin.joints.iter().enumerate() {
            let jptr = format!("{ptr}/joints/{k}");
            check_index(&jptr, "node", n, doc.nodes.len())?;
            match joint_of_node.get(n).copied().flatten() {
                Some(j) => joints.push(j),
                None if used => {
                    return Err(fail(
                        jptr,
                        K::Hierarchy(format!("joint node {n} of skin {s} is not in {scene_name}")),
                    ));
                }
                None => {
                    log::warn!(
                        "skin {s} has joints outside {scene_name} and no node of it uses it; it is left empty"
                    );
                    return Ok(Skin {
                        name: skin.name.clone(),
                        ..Skin::default()
                    });
                }
            }
        }
        let inverse_bind = match skin.inverse_bind_matrices {
            Some(a) => {
                let from = format!("{ptr}/inverseBindMatrices");
                let (m, v) = self.floats(a, &from, "inverseBindMatrices", &["MAT4"], FLOAT)?;
                if m.count < joints.len() {
                    return Err(invalid(
                        from,
                        format!(
                            "accessor {a} has {} matrices but the skin has {} joints",
                            m.count,
                            joints.len()
                        ),
                    ));
                }
                v.chunks_exact(16)
                    .take(joints.len())
                    .map(|c| {
                        let mut a = [0.0; 16];
                        a.copy_from_slice(c);
                        Mat4::from_cols_array(&a)
                    })
                    .collect()
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        let skeleton_root = match skin.skeleton {
            Some(n) => {
                let sptr = format!("{ptr}/skeleton");
                check_index(&sptr, "node", n, doc.nodes.len())?;
                match joint_of_node.get(n).copied().flatten() {
                    Some(j) => Some(j),
                    None if used => {
                        return Err(fail(
                            sptr,
                            K::Hierarchy(format!(
                                "skeleton node {n} of skin {s} is not in {scene_name}"
                            )),
                        ));
                    }
                    None => None,
                }
            }
            None => None,
        };
        Ok(Skin {
            name: skin.name.clone(),
            joints,
            inverse_bind,
            skeleton_root,
        })
    }

    fn image(&mut self, i: usize) -> R<Image> {
        let doc = self.doc;
        let im = doc
            .images
            .get(i)
            .ok_or_else(|| invalid("/images", "image vanished"))?;
        let ptr = format!("/images/{i}");
        let (bytes, name): (Cow<'_, [u8]>, String) = match (&im.uri, im.buffer_view) {
            (Some(u), _) => {
                let resolved = uri::resolve(u, self.base_dir, self.budget.remaining())
                    .map_err(|(uri, reason)| fail(format!("{ptr}/uri"), K::Uri { uri, reason }))?;
                let data = match resolved {
                    uri::Resolved::Data(d) => d,
                    uri::Resolved::File(path) => {
                        let len = std::fs::metadata(&path)
                            .map_err(|source| {
                                fail(
                                    format!("{ptr}/uri"),
                                    K::Io {
                                        path: path.clone(),
                                        source,
                                    },
                                )
                            })?
                            .len();
                        self.budget.take(len, &format!("{ptr}/uri"))?;
                        read_at_most(&path, len, &ptr)?
                    }
                };
                let name = if im.name.is_empty() && !u.starts_with("data:") {
                    u.clone()
                } else {
                    im.name.clone()
                };
                (Cow::Owned(data), name)
            }
            (None, Some(bv)) => {
                let (data, _) = self.view(bv, &format!("{ptr}/bufferView"))?;
                (Cow::Owned(data.to_vec()), im.name.clone())
            }
            (None, None) => return Err(invalid(ptr, "image has neither uri nor bufferView")),
        };
        let _ = &im.mime_type;
        let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes[..]))
            .with_guessed_format()
            .map_err(|e| fail(&ptr, K::Image(e.to_string())))?;
        let format = reader.format();
        if !matches!(
            format,
            Some(image::ImageFormat::Png | image::ImageFormat::Jpeg)
        ) {
            return Err(fail(
                &ptr,
                K::Image(format!("format {format:?} is not PNG or JPEG")),
            ));
        }
        reader.limits(limits_for(self.budget.remaining()));
        let decoded = reader
            .decode()
            .map_err(|e| fail(&ptr, K::Image(e.to_string())))?;
        let (w, h) = (decoded.width(), decoded.height());
        self.budget.take(u64::from(w) * u64::from(h) * 4, &ptr)?;
        let rgba = decoded.to_rgba8();
        Ok(Image {
            name,
            width: rgba.width(),
            height: rgba.height(),
            rgba8: rgba.into_raw(),
        })
    }

    fn animation(
        &mut self,
        a: usize,
        joint_of_node: &[Option<JointIndex>],
        meshes: &[Mesh],
    ) -> R<Clip> {
        let doc = self.doc;
        let anim = doc
            .animations
            .get(a)
            .ok_or_else(|| invalid("/animations", "animation vanished"))?;
        let mut clip = Clip {
            name: anim.name.clone(),
            ..Clip::default()
        };
        let mut duration = 0.0f32;
        for (c, ch) in anim.channels.iter().enumerate() {
            let cptr = format!("/animations/{a}/channels/{c}");
            let s = check_index(
                format!("{cptr}/sampler"),
                "sampler",
                ch.sampler,
                anim.samplers.len(),
            )?;
            let Some(node) = ch.target.node else { continue };
            check_index(format!("{cptr}/target/node"), "node", node, doc.nodes.len())?;
            let Some(joint) = joint_of_node.get(node).copied().flatten() else {
                log::debug!(
                    "animation {a} channel {c} targets node {node}, outside the scene: dropped"
                );
                continue;
            };
            let path = ch.target.path.as_str();
            if !matches!(path, "translation" | "rotation" | "scale" | "weights") {
                log::debug!("animation {a} channel {c}: path {path:?} is not supported: dropped");
                continue;
            }
            let sampler = anim
                .samplers
                .get(s)
                .ok_or_else(|| invalid(&cptr, "sampler vanished"))?;
            let sptr = format!("/animations/{a}/samplers/{s}");
            let interpolation = match sampler.interpolation.as_deref().unwrap_or("LINEAR") {
                "LINEAR" => Interpolation::Linear,
                "STEP" => Interpolation::Step,
                "CUBICSPLINE" => Interpolation::CubicSpline,
                other => {
                    return Err(invalid(
                        format!("{sptr}/interpolation"),
                        format!("interpolation {other:?} is not LINEAR, STEP or CUBICSPLINE"),
                    ));
                }
            };
            let (_, times) = self.floats(
                sampler.input,
                &format!("{sptr}/input"),
                "animation input",
                &["SCALAR"],
                FLOAT,
            )?;
            for k in 1..times.len() {
                let (t0, t1) = (
                    times.get(k - 1).copied().unwrap_or(0.0),
                    times.get(k).copied().unwrap_or(0.0),
                );
                if t1 <= t0 {
                    return Err(invalid(
                        format!("/accessors/{}", sampler.input),
                        format!(
                            "key {k} time {t1} is not after key {} time {t0} (times must increase)",
                            k - 1
                        ),
                    ));
                }
            }
            let per_key = if interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
            let width = if path == "weights" {
                let w = doc
                    .nodes
                    .get(node)
                    .and_then(|n| n.mesh)
                    .and_then(|m| meshes.get(m))
                    .map_or(0, |m| m.weights.len());
                if w == 0 {
                    return Err(invalid(
                        format!("{cptr}/target"),
                        format!(
                            "weights channel targets node {node}, which has no mesh with morph targets"
                        ),
                    ));
                }
                w
            } else {
                1
            };
            let optr = format!("{sptr}/output");
            let (kinds, allowed): (&[&str], Allowed) = match path {
                "rotation" => (&["VEC4"], ANY_NORM_COMPS),
                "weights" => (&["SCALAR"], ANY_NORM_COMPS),
                _ => (&["VEC3"], POSITION_COMPS),
            };
            let (om, values) = self.floats(sampler.output, &optr, path, kinds, allowed)?;
            let expected = times.len() * per_key * width;
            if om.count != expected {
                return Err(invalid(
                    optr,
                    format!(
                        "output accessor {} has {} elements but {} keys × {per_key} × width {width} need {expected}",
                        sampler.output,
                        om.count,
                        times.len()
                    ),
                ));
            }
            duration = duration.max(times.last().copied().unwrap_or(0.0));
            match path {
                "translation" | "scale" => {
                    let track = Track {
                        joint,
                        interpolation,
                        times,
                        values: vec3s(&values),
                    };
                    if path == "translation" {
                        clip.translations.push(track);
                    } else {
                        clip.scales.push(track);
                    }
                }
                "rotation" => {
                    let mut quats = Vec::with_capacity(values.len() / 4);
                    for (k, q) in values.chunks_exact(4).enumerate() {
                        let q = Quat::from_xyzw(q[0], q[1], q[2], q[3]);
                        let is_value = per_key == 1 || k % 3 == 1;
                        if is_value {
                            let unit = unit_quat(q).ok_or_else(|| {
                                invalid(
                                    format!("/accessors/{}", sampler.output),
                                    format!("rotation key {} is a zero quaternion", k / per_key),
                                )
                            })?;
                            quats.push(unit);
                        } else {
                            quats.push(q);
                        }
                    }
                    clip.rotations.push(Track {
                        joint,
                        interpolation,
                        times,
                        values: quats,
                    });
                }
                _ => clip.weights.push(WeightsTrack {
                    joint,
                    interpolation,
                    times,
                    width,
                    values,
                }),
            }
        }
        clip.duration = duration;
        Ok(clip)
    }
}

/// The bytes of a buffer view (checked by `check_views`) and its stride.
fn view_of<'b>(
    doc: &json::Root,
    buffers: &'b [Cow<'_, [u8]>],
    index: usize,
    pointer: &str,
) -> R<(&'b [u8], Option<usize>)> {
    let v = doc.buffer_views.get(index).ok_or_else(|| {
        fail(
            pointer,
            K::Index {
                what: "bufferView",
                index,
                count: doc.buffer_views.len(),
            },
        )
    })?;
    let buf = buffers.get(v.buffer).map_or(&[][..], |b| &b[..]);
    let start = usize::try_from(v.byte_offset).unwrap_or(usize::MAX);
    let end = start.saturating_add(usize::try_from(v.byte_length).unwrap_or(usize::MAX));
    let data = buf
        .get(start..end)
        .ok_or_else(|| bounds(format!("/bufferViews/{index}"), "outside its buffer"))?;
    Ok((data, v.byte_stride.map(|s| s as usize)))
}

fn limits_for(remaining: u64) -> image::Limits {
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(16384);
    limits.max_image_height = Some(16384);
    limits.max_alloc = Some(remaining.clamp(1 << 20, 1 << 30));
    limits
}

/// Reads up to `len` bytes of a file (an external buffer or image).
fn read_at_most(path: &Path, len: u64, ptr: &str) -> R<Vec<u8>> {
    let io = |source| {
        fail(
            format!("{ptr}/uri"),
            K::Io {
                path: path.to_path_buf(),
                source,
            },
        )
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let have = file.metadata().map_err(io)?.len();
    if have < len {
        return Err(bounds(
            format!("{ptr}/byteLength"),
            format!(
                "byteLength {len} but {} has only {have} bytes",
                path.display()
            ),
        ));
    }
    let mut out = Vec::with_capacity(len as usize);
    file.take(len).read_to_end(&mut out).map_err(io)?;
    Ok(out)
}

fn texture(doc: &json::Root, i: usize, t: &json::Texture, images: usize) -> R<Texture> {
    let ptr = format!("/textures/{i}");
    let image = match t.source {
        Some(s) => check_index(format!("{ptr}/source"), "image", s, images)?,
        None => {
            return Err(invalid(
                ptr,
                "texture has no source (images given only by an extension are not supported)",
            ));
        }
    };
    let sampler = match t.sampler {
        Some(s) => {
            check_index(format!("{ptr}/sampler"), "sampler", s, doc.samplers.len())?;
            let sm = doc
                .samplers
                .get(s)
                .ok_or_else(|| invalid(&ptr, "sampler vanished"))?;
            sampler(s, sm)?
        }
        None => Sampler::default(),
    };
    Ok(Texture { image, sampler })
}

fn sampler(s: usize, sm: &json::Sampler) -> R<Sampler> {
    let ptr = format!("/samplers/{s}");
    let mag = match sm.mag_filter {
        None | Some(9729) => Filter::Linear,
        Some(9728) => Filter::Nearest,
        Some(x) => {
            return Err(invalid(
                format!("{ptr}/magFilter"),
                format!("magFilter {x} is not 9728 or 9729"),
            ));
        }
    };
    let (min, mipmap) = match sm.min_filter {
        None => (Filter::Linear, Some(Filter::Linear)),
        Some(9728) => (Filter::Nearest, None),
        Some(9729) => (Filter::Linear, None),
        Some(9984) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(9985) => (Filter::Linear, Some(Filter::Nearest)),
        Some(9986) => (Filter::Nearest, Some(Filter::Linear)),
        Some(9987) => (Filter::Linear, Some(Filter::Linear)),
        Some(x) => {
            return Err(invalid(
                format!("{ptr}/minFilter"),
                format!("minFilter {x} is not one of 9728, 9729, 9984..=9987"),
            ));
        }
    };
    let wrap = |v: Option<u32>, name: &str| -> R<Wrap> {
        match v {
            None | Some(10497) => Ok(Wrap::Repeat),
            Some(33071) => Ok(Wrap::ClampToEdge),
            Some(33648) => Ok(Wrap::MirroredRepeat),
            Some(x) => Err(invalid(
                format!("{ptr}/{name}"),
                format!("{name} {x} is not 10497, 33071 or 33648"),
            )),
        }
    };
    Ok(Sampler {
        mag,
        min,
        mipmap,
        wrap_s: wrap(sm.wrap_s, "wrapS")?,
        wrap_t: wrap(sm.wrap_t, "wrapT")?,
    })
}

fn texture_ref(
    ptr: String,
    info: Option<&json::TextureInfo>,
    textures: usize,
    kind: u8,
) -> R<Option<TextureRef>> {
    let Some(info) = info else { return Ok(None) };
    let texture = check_index(format!("{ptr}/index"), "texture", info.index, textures)?;
    let mut transform = TextureTransform::default();
    if let Some(tt) = info
        .extensions
        .as_ref()
        .and_then(|e| e.texture_transform.as_ref())
    {
        let tptr = format!("{ptr}/extensions/KHR_texture_transform");
        let offset = tt.offset.unwrap_or([0.0, 0.0]);
        let scale = tt.scale.unwrap_or([1.0, 1.0]);
        let rotation = tt.rotation.unwrap_or(0.0);
        finite(
            &tptr,
            "offset, rotation and scale",
            &[offset[0], offset[1], rotation, scale[0], scale[1]],
        )?;
        transform = TextureTransform {
            offset: Vec2::from_array(offset),
            rotation,
            scale: Vec2::from_array(scale),
            tex_coord: tt.tex_coord,
        };
    }
    let scale = match kind {
        1 => info.scale.unwrap_or(1.0),
        2 => info.strength.unwrap_or(1.0),
        _ => 1.0,
    };
    finite(&ptr, "scale/strength", &[scale])?;
    Ok(Some(TextureRef {
        texture,
        tex_coord: transform.tex_coord.unwrap_or(info.tex_coord),
        transform,
        scale,
    }))
}

fn material(i: usize, m: &json::Material, textures: usize) -> R<Material> {
    let ptr = format!("/materials/{i}");
    let pbr = m.pbr_metallic_roughness.as_ref();
    let pptr = format!("{ptr}/pbrMetallicRoughness");
    let base_color = pbr.and_then(|p| p.base_color_factor).unwrap_or([1.0; 4]);
    let metallic = pbr.and_then(|p| p.metallic_factor).unwrap_or(1.0);
    let roughness = pbr.and_then(|p| p.roughness_factor).unwrap_or(1.0);
    finite(
        &pptr,
        "factors",
        &[
            base_color[0],
            base_color[1],
            base_color[2],
            base_color[3],
            metallic,
            roughness,
        ],
    )?;
    let strength = m
        .extensions
        .as_ref()
        .and_then(|e| e.emissive_strength.as_ref())
        .and_then(|e| e.emissive_strength)
        .unwrap_or(1.0);
    let emissive = m.emissive_factor.unwrap_or([0.0; 3]);
    finite(
        &format!("{ptr}/emissiveFactor"),
        "emissive",
        &[emissive[0], emissive[1], emissive[2], strength],
    )?;
    if strength < 0.0 {
        return Err(invalid(
            format!("{ptr}/extensions/KHR_materials_emissive_strength/emissiveStrength"),
            format!("emissiveStrength {strength} is negative"),
        ));
    }
    let alpha_mode = match m.alpha_mode.as_deref().unwrap_or("OPAQUE") {
        "OPAQUE" => AlphaMode::Opaque,
        "BLEND" => AlphaMode::Blend,
        "MASK" => {
            let c = m.alpha_cutoff.unwrap_or(0.5);
            if !(c.is_finite() && c >= 0.0) {
                return Err(invalid(
                    format!("{ptr}/alphaCutoff"),
                    format!("alphaCutoff {c} is not a finite value ≥ 0"),
                ));
            }
            AlphaMode::Mask(c)
        }
        other => {
            return Err(invalid(
                format!("{ptr}/alphaMode"),
                format!("alphaMode {other:?} is not OPAQUE, MASK or BLEND"),
            ));
        }
    };
    Ok(Material {
        name: m.name.clone(),
        base_color: Vec4::from_array(base_color),
        base_color_texture: texture_ref(
            format!("{pptr}/baseColorTexture"),
            pbr.and_then(|p| p.base_color_texture.as_ref()),
            textures,
            0,
        )?,
        metallic,
        roughness,
        metallic_roughness_texture: texture_ref(
            format!("{pptr}/metallicRoughnessTexture"),
            pbr.and_then(|p| p.metallic_roughness_texture.as_ref()),
            textures,
            0,
        )?,
        normal_texture: texture_ref(
            format!("{ptr}/normalTexture"),
            m.normal_texture.as_ref(),
            textures,
            1,
        )?,
        occlusion_texture: texture_ref(
            format!("{ptr}/occlusionTexture"),
            m.occlusion_texture.as_ref(),
            textures,
            2,
        )?,
        emissive: Vec3::from_array(emissive) * strength,
        emissive_texture: texture_ref(
            format!("{ptr}/emissiveTexture"),
            m.emissive_texture.as_ref(),
            textures,
            0,
        )?,
        alpha_mode,
        double_sided: m.double_sided,
    })
}
