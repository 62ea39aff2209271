//! `puppetry info`: what is in a model.

use anyhow::Result;
use clap::Args;
use puppetry_session::gltf::{Light, LightKind};
use puppetry_session::{Model, ModelSpec, rig::JointKind};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// The model (.glb, .gltf or .bvh motion capture).
    pub model: PathBuf,
    #[command(flatten)]
    pub model_spec: ModelSpec,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: InfoArgs) -> Result<ExitCode> {
    let model = Model::load(&args.model, &args.model_spec).map_err(super::bad_input)?;
    let report = describe(&model);
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_text(&model);
    }
    Ok(ExitCode::SUCCESS)
}

fn kind_json(kind: &JointKind) -> Value {
    let deg = |r: f32| (r.to_degrees() * 1e4).round() / 1e4;
    match *kind {
        JointKind::Hinge { axis, min, max } => {
            json!({"kind": "hinge", "dof": 1, "axis": axis.to_array(), "limits_deg": [deg(min), deg(max)]})
        }
        JointKind::Universal { axes, limits } => json!({"kind": "universal", "dof": 2,
            "axes": [axes[0].to_array(), axes[1].to_array()],
            "limits_deg": [[deg(limits[0][0]), deg(limits[0][1])], [deg(limits[1][0]), deg(limits[1][1])]]}),
        JointKind::Ball {
            swing,
            twist_min,
            twist_max,
        } => json!({"kind": "ball", "dof": 3,
            "swing_deg": deg(swing), "twist_deg": [deg(twist_min), deg(twist_max)]}),
        JointKind::Prismatic { axis, min, max } => {
            json!({"kind": "prismatic", "dof": 1, "axis": axis.to_array(), "range": [min, max]})
        }
        JointKind::Fixed => json!({"kind": "fixed", "dof": 0}),
        JointKind::Free => json!({"kind": "free", "dof": 3}),
    }
}

/// Per joint: its depth, the skins it belongs to and its first mesh instance, in one pass
/// each (parents come before children), so `info` stays linear in the node count.
struct JointIndexes {
    depth: Vec<usize>,
    skins: Vec<Vec<usize>>,
    instances: Vec<Vec<usize>>,
}

fn joint_indexes(model: &Model) -> JointIndexes {
    let a = &model.asset;
    let skel = &a.skeleton;
    let mut depth = vec![0usize; skel.len()];
    for (j, p) in skel.parents().iter().enumerate() {
        if let Some(p) = p {
            depth[j] = depth.get(p.get()).map_or(0, |d| d + 1);
        }
    }
    let mut skins: Vec<Vec<usize>> = vec![Vec::new(); skel.len()];
    for (i, s) in a.skins.iter().enumerate() {
        for j in &s.joints {
            if let Some(list) = skins.get_mut(j.get())
                && list.last() != Some(&i)
            {
                list.push(i);
            }
        }
    }
    let mut instances: Vec<Vec<usize>> = vec![Vec::new(); skel.len()];
    for (i, inst) in a.instances.iter().enumerate() {
        if let Some(list) = instances.get_mut(inst.joint.get()) {
            list.push(i);
        }
    }
    JointIndexes {
        depth,
        skins,
        instances,
    }
}

fn describe(model: &Model) -> Value {
    let a = &model.asset;
    let skel = &a.skeleton;
    let ix = joint_indexes(model);
    let nodes: Vec<Value> = (0..skel.len())
        .map(|j| {
            let joint = puppetry_session::rig::JointIndex(j as u32);
            let skins = &ix.skins[j];
            let mut v = json!({
                "node": a.node_of_joint[j],
                "name": skel.name(joint),
                "parent": skel.parent(joint).map(|p| a.node_of_joint[p.get()]),
                "depth": ix.depth[j],
                "skins": skins,
            });
            if !skins.is_empty() || model.rig.is_some() {
                v["joint"] = kind_json(&model.constraints[j]);
            }
            if let Some(inst) = ix.instances[j].first().map(|&i| &a.instances[i]) {
                v["mesh"] = json!(inst.mesh);
                v["skin"] = json!(inst.skin);
            }
            v
        })
        .collect();
    let skins: Vec<Value> = a
        .skins
        .iter()
        .enumerate()
        .map(|(i, s)| {
            json!({"index": i, "name": s.name, "joints": s.joints.len(),
            "skeleton": s.skeleton_root.map(|r| a.node_of_joint[r.get()])})
        })
        .collect();
    let meshes: Vec<Value> = a
        .meshes
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let prims: Vec<Value> = m
                .primitives
                .iter()
                .map(|p| {
                    json!({"vertices": p.positions.len(),
                    "indices": p.indices.as_ref().map(Vec::len),
                    "influences_per_vertex": p.influences.as_ref().map(|inf| inf.max_used()),
                    "influence_slots": p.influences.as_ref().map(|inf| inf.per_vertex),
                    "morph_targets": p.targets.len(),
                    "material": p.material})
                })
                .collect();
            json!({"index": i, "name": m.name, "primitives": prims, "target_names": m.target_names})
        })
        .collect();
    let clips: Vec<Value> = a
        .clips
        .iter()
        .enumerate()
        .map(|(i, c)| {
            json!({"index": i, "name": c.name, "duration": c.duration,
            "channels": c.channel_count(),
            "interpolations": c.interpolations().iter().map(|m| m.as_str()).collect::<Vec<_>>()})
        })
        .collect();
    let materials: Vec<Value> = a
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let alpha = match m.alpha_mode {
                puppetry_session::gltf::AlphaMode::Opaque => json!("OPAQUE"),
                puppetry_session::gltf::AlphaMode::Mask(c) => json!({"MASK": c}),
                puppetry_session::gltf::AlphaMode::Blend => json!("BLEND"),
            };
            let textures: Vec<&str> = [
                ("baseColor", m.base_color_texture.is_some()),
                ("metallicRoughness", m.metallic_roughness_texture.is_some()),
                ("normal", m.normal_texture.is_some()),
                ("occlusion", m.occlusion_texture.is_some()),
                ("emissive", m.emissive_texture.is_some()),
            ]
            .into_iter()
            .filter(|t| t.1)
            .map(|t| t.0)
            .collect();
            json!({"index": i, "name": m.name, "base_color": m.base_color.to_array(),
            "metallic": m.metallic, "roughness": m.roughness, "alpha_mode": alpha,
            "double_sided": m.double_sided, "textures": textures,
            "extensions": m.extensions_in_use()})
        })
        .collect();
    let lights: Vec<Value> = a
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let mut v = json!({"index": i, "name": l.name, "type": l.kind.name(),
                "color": l.color.to_array(), "intensity": l.intensity,
                "unit": light_unit(l), "range": l.range, "nodes": light_nodes(a, i)});
            if let LightKind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } = l.kind
            {
                v["inner_cone_angle"] = json!(inner_cone_angle);
                v["outer_cone_angle"] = json!(outer_cone_angle);
            }
            v
        })
        .collect();
    let scenes: Vec<Value> = a
        .scenes
        .iter()
        .enumerate()
        .map(|(i, s)| json!({"index": i, "name": s.name, "roots": s.roots}))
        .collect();
    json!({
        "file": a.source.display().to_string(),
        "scene": a.scene,
        "scenes": scenes,
        "nodes": nodes,
        "skins": skins,
        "meshes": meshes,
        "clips": clips,
        "materials": materials,
        "images": images_json(a),
        "lights": lights,
        "variants": a.variants,
        "extensions_used": a.extensions_used,
        "extensions_required": a.extensions_required,
        "compression": compression_json(a),
        "animation_pointers": pointers_json(a),
    })
}

/// Each image: its size as decoded (RGBA8) and as the file stores it (format, bytes,
/// size, mip levels).
fn images_json(a: &puppetry_session::gltf::Asset) -> Value {
    a.images
        .iter()
        .enumerate()
        .map(|(i, im)| {
            json!({"index": i, "name": im.name, "width": im.width, "height": im.height,
            "decoded_bytes": im.rgba8.len(), "stored_format": im.stored.format,
            "stored_bytes": im.stored.bytes, "stored_width": im.stored.width,
            "stored_height": im.stored.height, "stored_levels": im.stored.levels})
        })
        .collect()
}

/// Every KHR_animation_pointer channel and what import made of it.
fn pointers_json(a: &puppetry_session::gltf::Asset) -> Value {
    use puppetry_session::gltf::PointerUse;
    let pa = &a.property_animation;
    let list: Vec<Value> = pa
        .channels
        .iter()
        .map(|c| {
            let mut v =
                json!({"animation": c.animation, "channel": c.channel, "pointer": c.pointer});
            match &c.used {
                PointerUse::Node { node, path } => {
                    v["node"] = json!(node);
                    v["path"] = json!(path);
                }
                PointerUse::Property(p) => {
                    let (material, field, interpolation) = pointer_property(a, c.animation, *p);
                    v["material"] = json!(material);
                    v["field"] = json!(field);
                    v["interpolation"] = json!(interpolation);
                }
                PointerUse::Skipped(why) => v["skipped"] = json!(why),
            }
            v
        })
        .collect();
    json!(list)
}

/// The material, field name and interpolation of animated property `p` in clip `clip`.
fn pointer_property(
    a: &puppetry_session::gltf::Asset,
    clip: usize,
    p: usize,
) -> (Option<usize>, String, &'static str) {
    use puppetry_session::gltf::PropertyTarget;
    let pa = &a.property_animation;
    let interpolation = pa
        .tracks
        .get(clip)
        .and_then(|tracks| tracks.iter().find(|t| t.property == p))
        .map_or("", |t| t.interpolation.as_str());
    match pa.properties.get(p).map(|p| p.target) {
        Some(PropertyTarget::Material { material, field }) => {
            (Some(material), field.name(), interpolation)
        }
        Some(PropertyTarget::Light { light, field }) => (
            None,
            format!("light {light} {}", field.name()),
            interpolation,
        ),
        None => (None, String::new(), interpolation),
    }
}

/// `cd` for point and spot lights, `lx` for directional ones.
fn light_unit(l: &Light) -> &'static str {
    match l.kind {
        LightKind::Directional => "lx",
        LightKind::Point | LightKind::Spot { .. } => "cd",
    }
}

/// The glTF nodes of the scene that place light `light`.
fn light_nodes(a: &puppetry_session::gltf::Asset, light: usize) -> Vec<usize> {
    a.light_instances
        .iter()
        .filter(|l| l.light == light)
        .filter_map(|l| a.node_of_joint.get(l.joint.get()).copied())
        .collect()
}

/// The compressed buffer views (EXT_/KHR_meshopt_compression) with stored and decoded
/// sizes, and their totals.
fn compression_json(a: &puppetry_session::gltf::Asset) -> Value {
    let views: Vec<Value> = a
        .compressed_views
        .iter()
        .map(|c| {
            json!({"view": c.view, "extension": c.layout.extension.name(),
            "mode": c.layout.mode.name(), "filter": c.layout.filter.name(),
            "count": c.layout.count, "byte_stride": c.layout.byte_stride,
            "stored_bytes": c.stored_bytes, "decoded_bytes": c.decoded_bytes,
            "meshes": c.meshes, "used_by": c.used_by})
        })
        .collect();
    let (stored, decoded) = compressed_totals(a.compressed_views.iter());
    let draco: Vec<Value> = a
        .draco_primitives
        .iter()
        .map(|d| {
            json!({"mesh": d.mesh, "primitive": d.primitive, "view": d.view,
            "extension": "KHR_draco_mesh_compression", "points": d.points, "faces": d.faces,
            "attributes": d.attributes, "stored_bytes": d.stored_bytes,
            "decoded_bytes": d.decoded_bytes})
        })
        .collect();
    json!({"views": views, "stored_bytes": stored, "decoded_bytes": decoded, "draco": draco})
}

fn compressed_totals<'a>(
    views: impl Iterator<Item = &'a puppetry_session::gltf::meshopt::CompressedView>,
) -> (u64, u64) {
    views.fold((0, 0), |(s, d), c| {
        (s + c.stored_bytes, d + c.decoded_bytes)
    })
}

/// Deepest level the node tree is indented to; deeper nodes print their depth instead, so a
/// deep chain prints in linear size (a 200,000-deep chain would otherwise print ~40 GB).
pub const MAX_INDENT_DEPTH: usize = 32;

fn indent(depth: usize) -> String {
    if depth < MAX_INDENT_DEPTH {
        "  ".repeat(depth + 1)
    } else {
        format!("{}(depth {depth}) ", "  ".repeat(MAX_INDENT_DEPTH + 1))
    }
}

fn print_text(model: &Model) {
    let a = &model.asset;
    let skel = &a.skeleton;
    outln!("{}", a.source.display());
    for (i, s) in a.scenes.iter().enumerate() {
        let mark = if i == a.scene { " (shown)" } else { "" };
        outln!(
            "scene {i} {:?}: {} root node(s){mark}",
            s.name,
            s.roots.len()
        );
    }
    outln!("\nnodes ({}):", skel.len());
    let ix = joint_indexes(model);
    for j in 0..skel.len() {
        let joint = puppetry_session::rig::JointIndex(j as u32);
        let mut line = indent(ix.depth[j]);
        line += &format!(
            "{} [node {}]",
            display_name(skel.name(joint)),
            a.node_of_joint[j]
        );
        let skins = &ix.skins[j];
        if !skins.is_empty() {
            let list: Vec<String> = skins.iter().map(usize::to_string).collect();
            line += &format!(" joint of skin {}", list.join(","));
        }
        if !skins.is_empty() || model.rig.is_some() {
            let kind = &model.constraints[j];
            line += &format!(" {} ({} DOF)", kind.name(), kind.dof());
        }
        for inst in ix.instances[j].iter().map(|&i| &a.instances[i]) {
            line += &format!(" mesh {}", inst.mesh);
            if let Some(s) = inst.skin {
                line += &format!(" skinned by skin {s}");
            }
        }
        outln!("{line}");
    }
    outln!("\nskins ({}):", a.skins.len());
    for (i, s) in a.skins.iter().enumerate() {
        outln!("  {i} {:?}: {} joints", s.name, s.joints.len());
    }
    outln!("\nmeshes ({}):", a.meshes.len());
    for (i, m) in a.meshes.iter().enumerate() {
        outln!("  {i} {:?}: {} primitive(s)", m.name, m.primitives.len());
        for (k, p) in m.primitives.iter().enumerate() {
            let infl = p
                .influences
                .as_ref()
                .map(|inf| format!(", up to {} influences/vertex", inf.max_used()))
                .unwrap_or_default();
            let morph = if p.targets.is_empty() {
                String::new()
            } else {
                format!(", {} morph targets", p.targets.len())
            };
            outln!("    {k}: {} vertices{infl}{morph}", p.positions.len());
        }
        let views: Vec<_> = a
            .compressed_views
            .iter()
            .filter(|c| c.meshes.contains(&i))
            .collect();
        if let Some(first) = views.first() {
            let (stored, decoded) = compressed_totals(views.iter().copied());
            outln!(
                "    compressed ({}): {} buffer views, {stored} bytes stored, {decoded} decoded",
                first.layout.extension.name(),
                views.len()
            );
        }
        for d in a.draco_primitives.iter().filter(|d| d.mesh == i) {
            outln!(
                "    primitive {} compressed (KHR_draco_mesh_compression): bufferView {}, {} bytes stored, {} decoded",
                d.primitive,
                d.view,
                d.stored_bytes,
                d.decoded_bytes
            );
        }
    }
    outln!("\nclips ({}):", a.clips.len());
    for (i, c) in a.clips.iter().enumerate() {
        let modes: Vec<&str> = c.interpolations().iter().map(|m| m.as_str()).collect();
        outln!(
            "  {i} {:?}: {:.3} s, {} channels, {}",
            c.name,
            c.duration,
            c.channel_count(),
            modes.join("/")
        );
    }
    outln!("\nmaterials ({}):", a.materials.len());
    for (i, m) in a.materials.iter().enumerate() {
        let ext = m.extensions_in_use();
        if ext.is_empty() {
            outln!("  {i} {:?}", m.name);
        } else {
            outln!("  {i} {:?}: {}", m.name, ext.join(", "));
        }
    }
    if !a.images.is_empty() {
        outln!("\nimages ({}):", a.images.len());
        for (i, im) in a.images.iter().enumerate() {
            let s = &im.stored;
            let levels = if s.levels > 1 {
                format!(", {} mip levels", s.levels)
            } else {
                String::new()
            };
            outln!(
                "  {i} {:?}: {} {}×{}{levels}, {} bytes stored -> {}×{} RGBA8, {} bytes",
                im.name,
                s.format,
                s.width,
                s.height,
                s.bytes,
                im.width,
                im.height,
                im.rgba8.len()
            );
        }
    }
    if !a.lights.is_empty() {
        outln!("\nlights ({}):", a.lights.len());
        for (i, l) in a.lights.iter().enumerate() {
            let c = l.color;
            let range = l
                .range
                .map_or_else(|| "no range".to_owned(), |r| format!("range {r} m"));
            let mut line = format!(
                "  {i} {:?}: {} {} {}, colour {},{},{}, {range}, nodes {:?}",
                l.name,
                l.kind.name(),
                l.intensity,
                light_unit(l),
                c.x,
                c.y,
                c.z,
                light_nodes(a, i),
            );
            if let LightKind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } = l.kind
            {
                line += &format!(", cone {inner_cone_angle}..{outer_cone_angle} rad");
            }
            outln!("{line}");
        }
    }
    if !a.variants.is_empty() {
        outln!("\nmaterial variants ({}):", a.variants.len());
        for (i, v) in a.variants.iter().enumerate() {
            outln!("  {i} {v:?}");
        }
    }
    if !a.compressed_views.is_empty() {
        let (stored, decoded) = compressed_totals(a.compressed_views.iter());
        outln!(
            "\ncompressed buffer views ({}): {stored} bytes stored, {decoded} decoded ({:.2}x)",
            a.compressed_views.len(),
            decoded as f64 / stored.max(1) as f64
        );
        for c in &a.compressed_views {
            let l = &c.layout;
            outln!(
                "  view {}: {} {} {}, {} x {} B, {} -> {} bytes: {}",
                c.view,
                l.extension.name(),
                l.mode.name(),
                l.filter.name(),
                l.count,
                l.byte_stride,
                c.stored_bytes,
                c.decoded_bytes,
                if c.used_by.is_empty() {
                    "(unused)".to_owned()
                } else {
                    c.used_by.join(", ")
                }
            );
        }
    }
    if !a.draco_primitives.is_empty() {
        let stored: u64 = a.draco_primitives.iter().map(|d| d.stored_bytes).sum();
        let decoded: u64 = a.draco_primitives.iter().map(|d| d.decoded_bytes).sum();
        outln!(
            "\nDraco primitives ({}, KHR_draco_mesh_compression): {stored} bytes stored, {decoded} decoded ({:.2}x)",
            a.draco_primitives.len(),
            decoded as f64 / stored.max(1) as f64
        );
        for d in &a.draco_primitives {
            outln!(
                "  mesh {} primitive {}: bufferView {}, {} points, {} triangles, {} -> {} bytes: {}",
                d.mesh,
                d.primitive,
                d.view,
                d.points,
                d.faces,
                d.stored_bytes,
                d.decoded_bytes,
                d.attributes.join(", ")
            );
        }
    }
    let pointers = &a.property_animation.channels;
    if !pointers.is_empty() {
        outln!("\nanimation pointers ({}):", pointers.len());
        for c in pointers {
            let what = match &c.used {
                puppetry_session::gltf::PointerUse::Node { node, path } => {
                    format!("node {node} {path}")
                }
                puppetry_session::gltf::PointerUse::Property(p) => {
                    let (m, field, interpolation) = pointer_property(a, c.animation, *p);
                    format!("material {} {field} ({interpolation})", m.unwrap_or(0))
                }
                puppetry_session::gltf::PointerUse::Skipped(why) => format!("skipped: {why}"),
            };
            outln!(
                "  clip {} channel {}: {} -> {what}",
                c.animation,
                c.channel,
                c.pointer
            );
        }
    }
    if !a.extensions_used.is_empty() {
        outln!("\nextensions used: {}", a.extensions_used.join(", "));
    }
}

fn display_name(name: &str) -> &str {
    if name.is_empty() { "(unnamed)" } else { name }
}
