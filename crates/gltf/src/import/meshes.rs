//! Meshes and their primitives: vertex attributes, skin influences, indices, morph targets.

use super::accessors::{
    Allowed, DELTA_COMPS, INDEX_COMPS, JOINT_COMPS, Meta, NORMAL_COMPS, POSITION_COMPS,
    UNORM_COMPS, vec2s, vec3s, vec4s,
};
use super::{Ctx, R, bounds, check_index, fail, finite, invalid};
use crate::asset::{Mesh, MeshInstance, MorphTarget, Primitive, Skin, Topology};
use crate::error::ImportErrorKind as K;
use crate::json;
use crate::warning::WarningCode as W;
use glam::Vec3;
use puppetry_rig::skinning::Influences;

impl<'a> Ctx<'a> {
    pub(super) fn mesh(&mut self, i: usize) -> R<Mesh> {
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

    pub(super) fn primitive(&mut self, mi: usize, k: usize, p: &json::Primitive) -> R<Primitive> {
        self.draco_primitive(mi, k, p)?;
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
                let negative: Vec<(usize, f32)> = wv
                    .iter()
                    .copied()
                    .enumerate()
                    .filter(|&(_, w)| w < 0.0)
                    .collect();
                if let Some(&(slot, w)) = negative.first() {
                    self.warnings.push(
                        W::NegativeWeight,
                        aptr(&wn),
                        format!(
                            "vertex {} has weight {w} in slot {} ({} negative weights in {wn}); weights must be ≥ 0, used as given",
                            slot / 4,
                            slot % 4,
                            negative.len()
                        ),
                    );
                }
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
        if topology == Topology::Triangles {
            let (count, what, at) = match &indices {
                Some(v) => (v.len(), "indices", format!("{ptr}/indices")),
                None => (n, "vertices", aptr("POSITION")),
            };
            if count % 3 != 0 {
                self.warnings.push(
                    W::TriangleCountNotMultipleOf3,
                    at,
                    format!(
                        "TRIANGLES primitive has {count} {what}, not a multiple of 3; the last {} are not drawn",
                        count % 3
                    ),
                );
            }
        }
        for (t, target) in p.targets.iter().enumerate() {
            for (name, code) in [
                ("NORMAL", W::MorphNormalWithoutBase),
                ("TANGENT", W::MorphTangentWithoutBase),
            ] {
                if target.contains_key(name) && attr(name).is_none() {
                    self.warnings.push(
                        code,
                        format!("{ptr}/targets/{t}/{name}"),
                        format!(
                            "morph target {t} has {name} deltas but the primitive has no {name} (a target may only displace attributes the primitive has); kept"
                        ),
                    );
                }
            }
        }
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
}

/// Every primitive drawn with a skin has influences, and every weighted joint exists in
/// the skin (unless `keep_raw`: a linter reports those joints itself).
pub(super) fn check_skinned_influences(
    instances: &[MeshInstance],
    meshes: &[Mesh],
    skins: &[Skin],
    keep_raw: bool,
) -> R<()> {
    for inst in instances {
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
            if keep_raw {
                continue;
            }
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

    Ok(())
}
