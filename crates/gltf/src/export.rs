//! GLB export: [`Asset`] + clips → one self-contained `.glb`.
//!
//! ```text
//!  skeleton joint j ──▶ node j (name, TRS, children)      scene 0 = the skeleton's roots
//!  instances       ──▶ node.mesh / node.skin / node.weights
//!  meshes, skins, materials, textures (images re-encoded as PNG), clips ──▶ one BIN chunk
//! ```
//!
//! Node `j` of the written file is skeleton joint `j`, so importing the file again gives the
//! same skeleton, joint for joint. Everything is validated before a byte is written.

use crate::asset::{
    AlphaMode, Asset, Filter, LightKind, Material, Primitive, Sampler, TextureRef,
    TextureTransform, Topology, Wrap,
};
use crate::error::ExportError;
use glam::Vec3;
use puppetry_anim::{Clip, Interpolation};
use serde_json::{Map, Value, json};

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;

/// The BIN chunk being assembled, with its buffer views and accessors.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    fn view(&mut self, bytes: &[u8], target: Option<u32>, stride: Option<usize>) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let mut v = Map::new();
        v.insert("buffer".into(), json!(0));
        v.insert("byteOffset".into(), json!(self.data.len()));
        v.insert("byteLength".into(), json!(bytes.len()));
        if let Some(t) = target {
            v.insert("target".into(), json!(t));
        }
        if let Some(s) = stride {
            v.insert("byteStride".into(), json!(s));
        }
        self.data.extend_from_slice(bytes);
        self.views.push(Value::Object(v));
        self.views.len() - 1
    }

    /// A float accessor of `comps`-wide elements; `with_bounds` writes min/max.
    fn floats(
        &mut self,
        values: &[f32],
        kind: &str,
        comps: usize,
        target: Option<u32>,
        with_bounds: bool,
    ) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let stride = (target == Some(ARRAY_BUFFER)).then_some(comps * 4);
        let view = self.view(&bytes, target, stride);
        let count = values.len() / comps.max(1);
        let mut a = Map::new();
        a.insert("bufferView".into(), json!(view));
        a.insert("componentType".into(), json!(FLOAT));
        a.insert("count".into(), json!(count));
        a.insert("type".into(), json!(kind));
        if with_bounds && count > 0 {
            let mut min = vec![f32::INFINITY; comps];
            let mut max = vec![f32::NEG_INFINITY; comps];
            for e in values.chunks_exact(comps) {
                for ((lo, hi), &v) in min.iter_mut().zip(max.iter_mut()).zip(e) {
                    *lo = lo.min(v);
                    *hi = hi.max(v);
                }
            }
            a.insert("min".into(), json!(min));
            a.insert("max".into(), json!(max));
        }
        self.accessors.push(Value::Object(a));
        self.accessors.len() - 1
    }

    fn u16s(&mut self, values: &[u16], kind: &str, comps: usize) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(
            &bytes,
            Some(ARRAY_BUFFER),
            Some(comps * 2).filter(|s| s.is_multiple_of(4)),
        );
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": UNSIGNED_SHORT,
            "count": values.len() / comps.max(1),
            "type": kind,
        }));
        self.accessors.len() - 1
    }

    fn indices(&mut self, values: &[u32]) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER), None);
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": UNSIGNED_INT,
            "count": values.len(),
            "type": "SCALAR",
        }));
        self.accessors.len() - 1
    }
}

/// The `KHR_lights_punctual` lights (values checked as import checks them), each light
/// instance's node given its `light`.
fn lights(asset: &Asset, nodes: &mut [Map<String, Value>]) -> Result<Vec<Value>, ExportError> {
    let mut out = Vec::with_capacity(asset.lights.len());
    for (i, l) in asset.lights.iter().enumerate() {
        let mut values = l.color.to_array().to_vec();
        values.push(l.intensity);
        values.extend(l.range);
        finite_or(|| format!("light {i}"), &values)?;
        let mut o = Map::new();
        if !l.name.is_empty() {
            o.insert("name".into(), json!(l.name));
        }
        o.insert("type".into(), json!(l.kind.name()));
        o.insert("color".into(), json!(l.color.to_array()));
        o.insert("intensity".into(), json!(l.intensity));
        if let (Some(r), false) = (l.range, l.kind == LightKind::Directional) {
            o.insert("range".into(), json!(r));
        }
        if let LightKind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } = l.kind
        {
            finite_or(
                || format!("light {i} cone angles"),
                &[inner_cone_angle, outer_cone_angle],
            )?;
            o.insert(
                "spot".into(),
                json!({ "innerConeAngle": inner_cone_angle, "outerConeAngle": outer_cone_angle }),
            );
        }
        out.push(Value::Object(o));
    }
    let (node_count, light_count) = (nodes.len(), out.len());
    for inst in &asset.light_instances {
        let light = index("light", inst.light, light_count)?;
        let node = nodes.get_mut(inst.joint.get()).ok_or(ExportError::Index {
            what: "joint",
            index: inst.joint.get(),
            count: node_count,
        })?;
        node.insert(
            "extensions".into(),
            json!({ "KHR_lights_punctual": { "light": light } }),
        );
    }
    Ok(out)
}

/// Writes each mapped primitive's `KHR_materials_variants` mappings (one per material,
/// listing its variants) and its own `material`, the default one.
fn variant_mappings(asset: &Asset, meshes: &mut [Value]) -> Result<(), ExportError> {
    for m in &asset.variant_mappings {
        let mut by_material: Vec<(usize, Vec<usize>)> = Vec::new();
        for &(variant, material) in &m.materials {
            index("variant", variant, asset.variants.len())?;
            index("material", material, asset.materials.len())?;
            match by_material.iter_mut().find(|(mat, _)| *mat == material) {
                Some((_, list)) => list.push(variant),
                None => by_material.push((material, vec![variant])),
            }
        }
        let mappings: Vec<Value> = by_material
            .into_iter()
            .map(|(material, variants)| json!({ "material": material, "variants": variants }))
            .collect();
        let mesh_count = meshes.len();
        let prim = meshes
            .get_mut(m.mesh)
            .and_then(|mesh| mesh.get_mut("primitives"))
            .and_then(|p| p.get_mut(m.primitive))
            .and_then(Value::as_object_mut)
            .ok_or(ExportError::Index {
                what: "mesh primitive with variants",
                index: m.mesh,
                count: mesh_count,
            })?;
        match m.default_material {
            Some(d) => {
                prim.insert(
                    "material".into(),
                    json!(index("material", d, asset.materials.len())?),
                );
            }
            None => {
                prim.remove("material");
            }
        }
        prim.insert(
            "extensions".into(),
            json!({ "KHR_materials_variants": { "mappings": mappings } }),
        );
    }
    Ok(())
}

fn flat3(v: &[Vec3]) -> Vec<f32> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

fn finite_or(what: impl FnOnce() -> String, values: &[f32]) -> Result<(), ExportError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ExportError::NotFinite(what()))
    }
}

fn index(what: &'static str, index: usize, count: usize) -> Result<usize, ExportError> {
    if index < count {
        Ok(index)
    } else {
        Err(ExportError::Index { what, index, count })
    }
}

/// Writes the asset's scene and the given clips as one GLB file (glTF 2.0, version 2
/// container, a single embedded buffer).
///
/// Node `j` is skeleton joint `j` (name, rest TRS, children); meshes with all attributes
/// (`JOINTS_n`/`WEIGHTS_n` sets of 4 slots, indices as `UNSIGNED_INT`, morph targets with
/// default weights and `extras.targetNames`); skins with their inverse bind matrices
/// (skins without joints are left out); materials with factors, texture references and
/// `KHR_texture_transform` / `KHR_materials_emissive_strength` where needed; images
/// re-encoded as PNG; each clip as an animation with T/R/S/weights channels keeping its
/// interpolation. Clips are written in the order given and refer to joints of
/// `asset.skeleton`.
///
/// # Errors
/// Inconsistent data (lengths, out-of-range indices, non-finite values, two meshes on one
/// joint), a failed PNG encoding, or a file over 4 GiB.
pub fn export_glb(asset: &Asset, clips: &[Clip]) -> Result<Vec<u8>, ExportError> {
    let skel = &asset.skeleton;
    let joints = skel.len();
    let mut bin = Bin::default();
    let mut used_exts: Vec<&'static str> = Vec::new();

    // Skins without joints (e.g. outside the imported scene) cannot be written.
    let mut skin_map = vec![None; asset.skins.len()];
    let mut skins_json = Vec::new();
    for (s, skin) in asset.skins.iter().enumerate() {
        if skin.joints.is_empty() {
            continue;
        }
        if skin.inverse_bind.len() != skin.joints.len() {
            return Err(ExportError::SkinLength {
                skin: s,
                joints: skin.joints.len(),
                matrices: skin.inverse_bind.len(),
            });
        }
        for j in &skin.joints {
            index("joint", j.get(), joints)?;
        }
        let ibm: Vec<f32> = skin
            .inverse_bind
            .iter()
            .flat_map(|m| m.to_cols_array())
            .collect();
        finite_or(|| format!("skin {s} inverse bind matrices"), &ibm)?;
        let acc = bin.floats(&ibm, "MAT4", 16, None, false);
        let mut o = Map::new();
        if !skin.name.is_empty() {
            o.insert("name".into(), json!(skin.name));
        }
        o.insert("inverseBindMatrices".into(), json!(acc));
        o.insert(
            "joints".into(),
            json!(skin.joints.iter().map(|j| j.get()).collect::<Vec<_>>()),
        );
        if let Some(r) = skin.skeleton_root {
            o.insert("skeleton".into(), json!(index("joint", r.get(), joints)?));
        }
        skin_map[s] = Some(skins_json.len());
        skins_json.push(Value::Object(o));
    }

    // Meshes.
    let mut meshes_json = Vec::with_capacity(asset.meshes.len());
    for (m, mesh) in asset.meshes.iter().enumerate() {
        let mut prims = Vec::with_capacity(mesh.primitives.len());
        for (p, prim) in mesh.primitives.iter().enumerate() {
            prims.push(primitive(&mut bin, asset, m, p, prim)?);
        }
        let mut o = Map::new();
        if !mesh.name.is_empty() {
            o.insert("name".into(), json!(mesh.name));
        }
        o.insert("primitives".into(), Value::Array(prims));
        if !mesh.weights.is_empty() {
            finite_or(|| format!("mesh {m} weights"), &mesh.weights)?;
            o.insert("weights".into(), json!(mesh.weights));
        }
        if !mesh.target_names.is_empty() {
            o.insert("extras".into(), json!({ "targetNames": mesh.target_names }));
        }
        meshes_json.push(Value::Object(o));
    }

    // Nodes: one per joint, with the instances' meshes.
    let mut nodes: Vec<Map<String, Value>> = Vec::with_capacity(joints);
    for j in 0..joints {
        let joint = puppetry_rig::JointIndex(j as u32);
        let rest = skel.rest_pose().get(j).copied().unwrap_or_default();
        let mut trs: Vec<f32> = rest.translation.to_array().to_vec();
        trs.extend(rest.rotation.to_array());
        trs.extend(rest.scale.to_array());
        finite_or(|| format!("rest transform of joint {j}"), &trs)?;
        let mut o = Map::new();
        if !skel.name(joint).is_empty() {
            o.insert("name".into(), json!(skel.name(joint)));
        }
        let children: Vec<usize> = skel.children(joint).map(|c| c.get()).collect();
        if !children.is_empty() {
            o.insert("children".into(), json!(children));
        }
        o.insert("translation".into(), json!(rest.translation.to_array()));
        o.insert("rotation".into(), json!(rest.rotation.to_array()));
        o.insert("scale".into(), json!(rest.scale.to_array()));
        nodes.push(o);
    }
    for inst in &asset.instances {
        let j = index("joint", inst.joint.get(), joints)?;
        index("mesh", inst.mesh, asset.meshes.len())?;
        let node = nodes.get_mut(j).ok_or(ExportError::Index {
            what: "joint",
            index: j,
            count: joints,
        })?;
        if node.contains_key("mesh") {
            return Err(ExportError::TwoMeshesOnJoint { joint: j });
        }
        node.insert("mesh".into(), json!(inst.mesh));
        if let Some(s) = inst.skin {
            index("skin", s, asset.skins.len())?;
            match skin_map.get(s).copied().flatten() {
                Some(written) => {
                    node.insert("skin".into(), json!(written));
                }
                None => {
                    return Err(ExportError::Index {
                        what: "skin with joints",
                        index: s,
                        count: skins_json.len(),
                    });
                }
            }
        }
        if let Some(w) = &inst.weights {
            finite_or(|| format!("weights of the instance on joint {j}"), w)?;
            node.insert("weights".into(), json!(w));
        }
    }
    let roots: Vec<usize> = (0..joints)
        .filter(|&j| skel.parents().get(j).copied().flatten().is_none())
        .collect();
    let lights_json = lights(asset, &mut nodes)?;
    if !lights_json.is_empty() {
        used_exts.push("KHR_lights_punctual");
    }
    if !asset.variants.is_empty() {
        variant_mappings(asset, &mut meshes_json)?;
        used_exts.push("KHR_materials_variants");
    }

    // Images, textures, materials.
    let mut images_json = Vec::with_capacity(asset.images.len());
    for (i, im) in asset.images.iter().enumerate() {
        let expected = im.width as usize * im.height as usize * 4;
        if im.rgba8.len() != expected || im.width == 0 || im.height == 0 {
            return Err(ExportError::ImageSize {
                image: i,
                width: im.width,
                height: im.height,
                expected,
                found: im.rgba8.len(),
            });
        }
        let mut png = Vec::new();
        image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new(&mut png),
            &im.rgba8,
            im.width,
            im.height,
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| ExportError::Png {
            image: i,
            reason: e.to_string(),
        })?;
        let view = bin.view(&png, None, None);
        let mut o = Map::new();
        if !im.name.is_empty() {
            o.insert("name".into(), json!(im.name));
        }
        o.insert("bufferView".into(), json!(view));
        o.insert("mimeType".into(), json!("image/png"));
        images_json.push(Value::Object(o));
    }
    let mut samplers_json = Vec::with_capacity(asset.textures.len());
    let mut textures_json = Vec::with_capacity(asset.textures.len());
    for t in &asset.textures {
        index("image", t.image, asset.images.len())?;
        samplers_json.push(sampler(&t.sampler));
        textures_json.push(json!({ "source": t.image, "sampler": samplers_json.len() - 1 }));
    }
    let mut materials_json = Vec::with_capacity(asset.materials.len());
    for (i, m) in asset.materials.iter().enumerate() {
        materials_json.push(material(i, m, asset.textures.len(), &mut used_exts)?);
    }

    // Animations.
    let mut animations = Vec::with_capacity(clips.len());
    for (c, clip) in clips.iter().enumerate() {
        animations.push(animation(&mut bin, c, clip, joints)?);
    }

    let mut root = Map::new();
    root.insert(
        "asset".into(),
        json!({ "version": "2.0", "generator": concat!("puppetry-gltf ", env!("CARGO_PKG_VERSION")) }),
    );
    used_exts.sort_unstable();
    used_exts.dedup();
    if !used_exts.is_empty() {
        root.insert("extensionsUsed".into(), json!(used_exts));
    }
    let mut root_extensions = Map::new();
    if !lights_json.is_empty() {
        root_extensions.insert(
            "KHR_lights_punctual".into(),
            json!({ "lights": lights_json }),
        );
    }
    if !asset.variants.is_empty() {
        let names: Vec<Value> = asset
            .variants
            .iter()
            .map(|n| json!({ "name": n }))
            .collect();
        root_extensions.insert(
            "KHR_materials_variants".into(),
            json!({ "variants": names }),
        );
    }
    if !root_extensions.is_empty() {
        root.insert("extensions".into(), Value::Object(root_extensions));
    }
    root.insert("scene".into(), json!(0));
    root.insert("scenes".into(), json!([{ "nodes": roots }]));
    root.insert(
        "nodes".into(),
        Value::Array(nodes.into_iter().map(Value::Object).collect()),
    );
    let mut put = |key: &str, v: Vec<Value>| {
        if !v.is_empty() {
            root.insert(key.into(), Value::Array(v));
        }
    };
    put("meshes", meshes_json);
    put("skins", skins_json);
    put("materials", materials_json);
    put("textures", textures_json);
    put("samplers", samplers_json);
    put("images", images_json);
    put("animations", animations);
    let has_bin = !bin.data.is_empty();
    while !bin.data.len().is_multiple_of(4) {
        bin.data.push(0);
    }
    if has_bin {
        root.insert("buffers".into(), json!([{ "byteLength": bin.data.len() }]));
        root.insert(
            "bufferViews".into(),
            Value::Array(std::mem::take(&mut bin.views)),
        );
        root.insert(
            "accessors".into(),
            Value::Array(std::mem::take(&mut bin.accessors)),
        );
    }
    let json_bytes = serde_json::to_vec(&Value::Object(root))
        .map_err(|e| ExportError::NotFinite(e.to_string()))?;
    crate::glb::join(&json_bytes, has_bin.then_some(&bin.data[..]))
        .map_err(|bytes| ExportError::TooLarge { bytes })
}

fn primitive(
    bin: &mut Bin,
    asset: &Asset,
    m: usize,
    p: usize,
    prim: &Primitive,
) -> Result<Value, ExportError> {
    let n = prim.positions.len();
    let len_check = |attribute: &'static str, found: usize| {
        if found == n {
            Ok(())
        } else {
            Err(ExportError::AttributeLength {
                mesh: m,
                primitive: p,
                attribute,
                found,
                expected: n,
            })
        }
    };
    let what = |a: &str| format!("mesh {m} primitive {p} {a}");
    let mut attrs = Map::new();
    let pos = flat3(&prim.positions);
    finite_or(|| what("POSITION"), &pos)?;
    attrs.insert(
        "POSITION".into(),
        json!(bin.floats(&pos, "VEC3", 3, Some(ARRAY_BUFFER), true)),
    );
    if let Some(v) = &prim.normals {
        len_check("NORMAL", v.len())?;
        let f = flat3(v);
        finite_or(|| what("NORMAL"), &f)?;
        attrs.insert(
            "NORMAL".into(),
            json!(bin.floats(&f, "VEC3", 3, Some(ARRAY_BUFFER), false)),
        );
    }
    if let Some(v) = &prim.tangents {
        len_check("TANGENT", v.len())?;
        let f: Vec<f32> = v.iter().flat_map(|t| t.to_array()).collect();
        finite_or(|| what("TANGENT"), &f)?;
        attrs.insert(
            "TANGENT".into(),
            json!(bin.floats(&f, "VEC4", 4, Some(ARRAY_BUFFER), false)),
        );
    }
    for (set, uv) in prim.uvs.iter().enumerate() {
        if let Some(v) = uv {
            len_check("TEXCOORD", v.len())?;
            let f: Vec<f32> = v.iter().flat_map(|t| t.to_array()).collect();
            finite_or(|| what("TEXCOORD"), &f)?;
            attrs.insert(
                format!("TEXCOORD_{set}"),
                json!(bin.floats(&f, "VEC2", 2, Some(ARRAY_BUFFER), false)),
            );
        }
    }
    if let Some(v) = &prim.colors {
        len_check("COLOR_0", v.len())?;
        let f: Vec<f32> = v.iter().flat_map(|t| t.to_array()).collect();
        finite_or(|| what("COLOR_0"), &f)?;
        attrs.insert(
            "COLOR_0".into(),
            json!(bin.floats(&f, "VEC4", 4, Some(ARRAY_BUFFER), false)),
        );
    }
    if let Some(inf) = &prim.influences {
        let per = inf.per_vertex;
        if per == 0 || inf.joints.len() != n * per || inf.weights.len() != n * per {
            return Err(ExportError::AttributeLength {
                mesh: m,
                primitive: p,
                attribute: "JOINTS/WEIGHTS (vertices × per_vertex)",
                found: inf.joints.len().min(inf.weights.len()) / per.max(1),
                expected: n,
            });
        }
        finite_or(|| what("WEIGHTS"), &inf.weights)?;
        let sets = per.div_ceil(4);
        for s in 0..sets {
            let mut js = Vec::with_capacity(n * 4);
            let mut ws = Vec::with_capacity(n * 4);
            for v in 0..n {
                for k in 0..4 {
                    let slot = s * 4 + k;
                    if slot < per {
                        js.push(inf.joints.get(v * per + slot).copied().unwrap_or(0));
                        ws.push(inf.weights.get(v * per + slot).copied().unwrap_or(0.0));
                    } else {
                        js.push(0);
                        ws.push(0.0);
                    }
                }
            }
            attrs.insert(format!("JOINTS_{s}"), json!(bin.u16s(&js, "VEC4", 4)));
            attrs.insert(
                format!("WEIGHTS_{s}"),
                json!(bin.floats(&ws, "VEC4", 4, Some(ARRAY_BUFFER), false)),
            );
        }
    }
    let mut o = Map::new();
    o.insert("attributes".into(), Value::Object(attrs));
    if let Some(ix) = &prim.indices {
        if let Some(&bad) = ix.iter().find(|&&i| i as usize >= n) {
            return Err(ExportError::Index {
                what: "vertex",
                index: bad as usize,
                count: n,
            });
        }
        o.insert("indices".into(), json!(bin.indices(ix)));
    }
    if let Some(mat) = prim.material {
        o.insert(
            "material".into(),
            json!(index("material", mat, asset.materials.len())?),
        );
    }
    let mode = match prim.topology {
        Topology::Points => 0,
        Topology::Lines => 1,
        Topology::LineLoop => 2,
        Topology::LineStrip => 3,
        Topology::Triangles => 4,
        Topology::TriangleStrip => 5,
        Topology::TriangleFan => 6,
    };
    o.insert("mode".into(), json!(mode));
    if !prim.targets.is_empty() {
        let mut targets = Vec::with_capacity(prim.targets.len());
        for (t, target) in prim.targets.iter().enumerate() {
            let mut a = Map::new();
            for (name, data) in [
                ("POSITION", &target.positions),
                ("NORMAL", &target.normals),
                ("TANGENT", &target.tangents),
            ] {
                if let Some(d) = data {
                    len_check("morph target", d.len())?;
                    let f = flat3(d);
                    finite_or(|| what(&format!("target {t} {name}")), &f)?;
                    a.insert(
                        name.into(),
                        json!(bin.floats(&f, "VEC3", 3, Some(ARRAY_BUFFER), name == "POSITION")),
                    );
                }
            }
            targets.push(Value::Object(a));
        }
        o.insert("targets".into(), Value::Array(targets));
    }
    Ok(Value::Object(o))
}

fn sampler(s: &Sampler) -> Value {
    let mag = match s.mag {
        Filter::Nearest => 9728,
        Filter::Linear => 9729,
    };
    let min = match (s.min, s.mipmap) {
        (Filter::Nearest, None) => 9728,
        (Filter::Linear, None) => 9729,
        (Filter::Nearest, Some(Filter::Nearest)) => 9984,
        (Filter::Linear, Some(Filter::Nearest)) => 9985,
        (Filter::Nearest, Some(Filter::Linear)) => 9986,
        (Filter::Linear, Some(Filter::Linear)) => 9987,
    };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => 10497,
        Wrap::ClampToEdge => 33071,
        Wrap::MirroredRepeat => 33648,
    };
    json!({ "magFilter": mag, "minFilter": min, "wrapS": wrap(s.wrap_s), "wrapT": wrap(s.wrap_t) })
}

fn texture_ref(
    t: &TextureRef,
    textures: usize,
    extra: Option<(&str, f32)>,
    exts: &mut Vec<&'static str>,
) -> Result<Value, ExportError> {
    let mut o = Map::new();
    o.insert(
        "index".into(),
        json!(index("texture", t.texture, textures)?),
    );
    let base_coord = if t.transform.tex_coord.is_some() {
        0
    } else {
        t.tex_coord
    };
    if base_coord != 0 {
        o.insert("texCoord".into(), json!(base_coord));
    }
    if let Some((key, v)) = extra {
        o.insert(key.into(), json!(v));
    }
    if t.transform != TextureTransform::default() {
        let tt = &t.transform;
        finite_or(
            || "texture transform".to_owned(),
            &[
                tt.offset.x,
                tt.offset.y,
                tt.rotation,
                tt.scale.x,
                tt.scale.y,
            ],
        )?;
        let mut x = Map::new();
        x.insert("offset".into(), json!(tt.offset.to_array()));
        x.insert("rotation".into(), json!(tt.rotation));
        x.insert("scale".into(), json!(tt.scale.to_array()));
        if let Some(c) = tt.tex_coord {
            x.insert("texCoord".into(), json!(c));
        }
        o.insert(
            "extensions".into(),
            json!({ "KHR_texture_transform": Value::Object(x) }),
        );
        exts.push("KHR_texture_transform");
    }
    Ok(Value::Object(o))
}

fn material(
    i: usize,
    m: &Material,
    textures: usize,
    exts: &mut Vec<&'static str>,
) -> Result<Value, ExportError> {
    let e = m.emissive.to_array();
    let b = m.base_color.to_array();
    finite_or(
        || format!("material {i} factors"),
        &[
            b[0],
            b[1],
            b[2],
            b[3],
            m.metallic,
            m.roughness,
            e[0],
            e[1],
            e[2],
        ],
    )?;
    let mut pbr = Map::new();
    pbr.insert("baseColorFactor".into(), json!(b));
    pbr.insert("metallicFactor".into(), json!(m.metallic));
    pbr.insert("roughnessFactor".into(), json!(m.roughness));
    if let Some(t) = &m.base_color_texture {
        pbr.insert(
            "baseColorTexture".into(),
            texture_ref(t, textures, None, exts)?,
        );
    }
    if let Some(t) = &m.metallic_roughness_texture {
        pbr.insert(
            "metallicRoughnessTexture".into(),
            texture_ref(t, textures, None, exts)?,
        );
    }
    let mut o = Map::new();
    if !m.name.is_empty() {
        o.insert("name".into(), json!(m.name));
    }
    o.insert("pbrMetallicRoughness".into(), Value::Object(pbr));
    if let Some(t) = &m.normal_texture {
        o.insert(
            "normalTexture".into(),
            texture_ref(t, textures, Some(("scale", t.scale)), exts)?,
        );
    }
    if let Some(t) = &m.occlusion_texture {
        o.insert(
            "occlusionTexture".into(),
            texture_ref(t, textures, Some(("strength", t.scale)), exts)?,
        );
    }
    if let Some(t) = &m.emissive_texture {
        o.insert(
            "emissiveTexture".into(),
            texture_ref(t, textures, None, exts)?,
        );
    }
    let mut ext = Map::new();
    // glTF caps emissiveFactor at 1: the excess goes into KHR_materials_emissive_strength.
    let strength = e.iter().copied().fold(0.0f32, f32::max);
    if strength > 1.0 {
        o.insert(
            "emissiveFactor".into(),
            json!((m.emissive / strength).to_array()),
        );
        ext.insert(
            "KHR_materials_emissive_strength".into(),
            json!({ "emissiveStrength": strength }),
        );
        exts.push("KHR_materials_emissive_strength");
    } else if strength > 0.0 {
        o.insert("emissiveFactor".into(), json!(e));
    }
    match m.alpha_mode {
        AlphaMode::Opaque => {}
        AlphaMode::Blend => {
            o.insert("alphaMode".into(), json!("BLEND"));
        }
        AlphaMode::Mask(c) => {
            finite_or(|| format!("material {i} alpha cutoff"), &[c])?;
            o.insert("alphaMode".into(), json!("MASK"));
            o.insert("alphaCutoff".into(), json!(c));
        }
    }
    if m.double_sided {
        o.insert("doubleSided".into(), json!(true));
    }
    if m.unlit {
        ext.insert("KHR_materials_unlit".into(), json!({}));
        exts.push("KHR_materials_unlit");
    }
    material_layers(i, m, textures, &mut ext, exts)?;
    if !ext.is_empty() {
        o.insert("extensions".into(), Value::Object(ext));
    }
    Ok(Value::Object(o))
}

/// The layer extensions (`KHR_materials_ior` … `_anisotropy`) that differ from their
/// defaults, into `ext`.
fn material_layers(
    i: usize,
    m: &Material,
    textures: usize,
    ext: &mut Map<String, Value>,
    exts: &mut Vec<&'static str>,
) -> Result<(), ExportError> {
    let d = Material::default();
    let v = &m.volume;
    let ir = &m.iridescence;
    let mut values = vec![
        m.ior,
        m.specular.factor,
        m.clearcoat.factor,
        m.clearcoat.roughness,
        m.sheen.roughness,
        m.transmission.factor,
        v.thickness,
        ir.factor,
        ir.ior,
        ir.thickness_min,
        ir.thickness_max,
        m.anisotropy.strength,
        m.anisotropy.rotation,
    ];
    values.extend(m.specular.color.to_array());
    values.extend(m.sheen.color.to_array());
    values.extend(v.attenuation_color.to_array());
    finite_or(|| format!("material {i} layer factors"), &values)?;
    let mut put = |name: &'static str, props: Vec<(&str, Value)>, exts: &mut Vec<&'static str>| {
        let obj: Map<String, Value> = props.into_iter().map(|(k, v)| (k.to_owned(), v)).collect();
        ext.insert(name.to_owned(), Value::Object(obj));
        exts.push(name);
    };
    let tex = |t: &Option<TextureRef>,
               scale: Option<(&'static str, f32)>,
               exts: &mut Vec<&'static str>| {
        t.as_ref()
            .map(|t| texture_ref(t, textures, scale, exts))
            .transpose()
    };
    // (name, value) pairs, textures only where present.
    let with = |mut props: Vec<(&'static str, Value)>, texs: Vec<(&'static str, Option<Value>)>| {
        props.extend(texs.into_iter().filter_map(|(k, v)| v.map(|v| (k, v))));
        props
    };
    if m.ior != d.ior {
        put("KHR_materials_ior", vec![("ior", json!(m.ior))], exts);
    }
    if m.specular != d.specular {
        let s = &m.specular;
        let texs = vec![
            ("specularTexture", tex(&s.texture, None, exts)?),
            ("specularColorTexture", tex(&s.color_texture, None, exts)?),
        ];
        let props = with(
            vec![
                ("specularFactor", json!(s.factor)),
                ("specularColorFactor", json!(s.color.to_array())),
            ],
            texs,
        );
        put("KHR_materials_specular", props, exts);
    }
    if m.clearcoat != d.clearcoat {
        let c = &m.clearcoat;
        let texs = vec![
            ("clearcoatTexture", tex(&c.texture, None, exts)?),
            (
                "clearcoatRoughnessTexture",
                tex(&c.roughness_texture, None, exts)?,
            ),
            (
                "clearcoatNormalTexture",
                tex(
                    &c.normal_texture,
                    c.normal_texture.map(|t| ("scale", t.scale)),
                    exts,
                )?,
            ),
        ];
        let props = with(
            vec![
                ("clearcoatFactor", json!(c.factor)),
                ("clearcoatRoughnessFactor", json!(c.roughness)),
            ],
            texs,
        );
        put("KHR_materials_clearcoat", props, exts);
    }
    if m.sheen != d.sheen {
        let s = &m.sheen;
        let texs = vec![
            ("sheenColorTexture", tex(&s.color_texture, None, exts)?),
            (
                "sheenRoughnessTexture",
                tex(&s.roughness_texture, None, exts)?,
            ),
        ];
        let props = with(
            vec![
                ("sheenColorFactor", json!(s.color.to_array())),
                ("sheenRoughnessFactor", json!(s.roughness)),
            ],
            texs,
        );
        put("KHR_materials_sheen", props, exts);
    }
    if m.transmission != d.transmission {
        let t = &m.transmission;
        let texs = vec![("transmissionTexture", tex(&t.texture, None, exts)?)];
        let props = with(vec![("transmissionFactor", json!(t.factor))], texs);
        put("KHR_materials_transmission", props, exts);
    }
    if m.volume != d.volume {
        let texs = vec![("thicknessTexture", tex(&v.thickness_texture, None, exts)?)];
        let mut props = vec![
            ("thicknessFactor", json!(v.thickness)),
            ("attenuationColor", json!(v.attenuation_color.to_array())),
        ];
        // Infinity (no attenuation) is the default and has no JSON number.
        if v.attenuation_distance.is_finite() {
            props.push(("attenuationDistance", json!(v.attenuation_distance)));
        }
        put("KHR_materials_volume", with(props, texs), exts);
    }
    if m.iridescence != d.iridescence {
        let texs = vec![
            ("iridescenceTexture", tex(&ir.texture, None, exts)?),
            (
                "iridescenceThicknessTexture",
                tex(&ir.thickness_texture, None, exts)?,
            ),
        ];
        let props = with(
            vec![
                ("iridescenceFactor", json!(ir.factor)),
                ("iridescenceIor", json!(ir.ior)),
                ("iridescenceThicknessMinimum", json!(ir.thickness_min)),
                ("iridescenceThicknessMaximum", json!(ir.thickness_max)),
            ],
            texs,
        );
        put("KHR_materials_iridescence", props, exts);
    }
    if m.anisotropy != d.anisotropy {
        let a = &m.anisotropy;
        let texs = vec![("anisotropyTexture", tex(&a.texture, None, exts)?)];
        let props = with(
            vec![
                ("anisotropyStrength", json!(a.strength)),
                ("anisotropyRotation", json!(a.rotation)),
            ],
            texs,
        );
        put("KHR_materials_anisotropy", props, exts);
    }
    Ok(())
}

fn animation(bin: &mut Bin, c: usize, clip: &Clip, joints: usize) -> Result<Value, ExportError> {
    let problem = |p: String| ExportError::Track {
        clip: c,
        name: clip.name.clone(),
        problem: p,
    };
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut add = |bin: &mut Bin,
                   kind: &str,
                   path: &str,
                   joint: usize,
                   interp: Interpolation,
                   times: &[f32],
                   values: &[f32],
                   comps: usize,
                   width: usize|
     -> Result<(), ExportError> {
        let per_key = if interp == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        if joint >= joints {
            return Err(problem(format!(
                "{path} track targets joint {joint} of {joints}"
            )));
        }
        if times.is_empty() || values.len() != times.len() * per_key * width * comps {
            return Err(problem(format!(
                "{path} track on joint {joint}: {} keys need {} values but it has {}",
                times.len(),
                times.len() * per_key * width * comps,
                values.len()
            )));
        }
        if times
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
            || !times.iter().all(|t| t.is_finite())
        {
            return Err(problem(format!(
                "{path} track on joint {joint}: times are not finite and increasing"
            )));
        }
        if !values.iter().all(|v| v.is_finite()) {
            return Err(problem(format!(
                "{path} track on joint {joint}: a value is not finite"
            )));
        }
        let input = bin.floats(times, "SCALAR", 1, None, true);
        let output = bin.floats(values, kind, comps, None, false);
        samplers
            .push(json!({ "input": input, "output": output, "interpolation": interp.as_str() }));
        channels.push(
            json!({ "sampler": samplers.len() - 1, "target": { "node": joint, "path": path } }),
        );
        Ok(())
    };
    for t in &clip.translations {
        add(
            bin,
            "VEC3",
            "translation",
            t.joint.get(),
            t.interpolation,
            &t.times,
            &flat3(&t.values),
            3,
            1,
        )?;
    }
    for t in &clip.rotations {
        let v: Vec<f32> = t.values.iter().flat_map(|q| q.to_array()).collect();
        add(
            bin,
            "VEC4",
            "rotation",
            t.joint.get(),
            t.interpolation,
            &t.times,
            &v,
            4,
            1,
        )?;
    }
    for t in &clip.scales {
        add(
            bin,
            "VEC3",
            "scale",
            t.joint.get(),
            t.interpolation,
            &t.times,
            &flat3(&t.values),
            3,
            1,
        )?;
    }
    for t in &clip.weights {
        if t.width == 0 {
            return Err(problem(format!(
                "weights track on joint {} has width 0",
                t.joint.get()
            )));
        }
        add(
            bin,
            "SCALAR",
            "weights",
            t.joint.get(),
            t.interpolation,
            &t.times,
            &t.values,
            1,
            t.width,
        )?;
    }
    let mut o = Map::new();
    if !clip.name.is_empty() {
        o.insert("name".into(), json!(clip.name));
    }
    o.insert("channels".into(), Value::Array(channels));
    o.insert("samplers".into(), Value::Array(samplers));
    Ok(Value::Object(o))
}
