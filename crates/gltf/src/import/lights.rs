//! `KHR_lights_punctual` (light definitions, and the nodes that place them) and
//! `KHR_materials_variants` (variant names, and each primitive's material per variant).
//!
//! ```text
//!  /extensions/KHR_lights_punctual/lights/i ─▶ Light (values checked: finite, >= 0,
//!                                              0 <= inner < outer <= π/2, range > 0)
//!  /nodes/n/extensions/KHR_lights_punctual/light ─▶ LightInstance (scene nodes, skeleton
//!                                              order, at most MAX_SCENE_LIGHTS)
//!  /extensions/KHR_materials_variants/variants ─▶ names
//!  /meshes/m/primitives/p/extensions/KHR_materials_variants/mappings ─▶ PrimitiveVariants
//! ```

use super::{R, check_index, fail, finite, invalid};
use crate::asset::{Light, LightInstance, LightKind, PrimitiveVariants};
use crate::error::ImportErrorKind as K;
use crate::json;
use crate::warning::{WarningCode as W, Warnings};
use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

/// Most `KHR_lights_punctual` light definitions a file may have; more is an import error.
pub const MAX_LIGHTS: usize = 1024;

/// Most light-carrying nodes kept from the imported scene (the renderer evaluates this
/// many per frame); the importer keeps the first ones in skeleton order and warns
/// ([`crate::WarningCode::LightsOverLimit`]).
pub const MAX_SCENE_LIGHTS: usize = 16;

/// Most `KHR_materials_variants` variants a file may have; more is an import error.
pub const MAX_VARIANTS: usize = 1024;

const LIGHTS: &str = "/extensions/KHR_lights_punctual/lights";

/// The file's light definitions, checked.
pub(super) fn lights(doc: &json::Root, warnings: &mut Warnings) -> R<Vec<Light>> {
    let Some(list) = doc
        .extensions
        .as_ref()
        .and_then(|e| e.lights_punctual.as_ref())
    else {
        return Ok(Vec::new());
    };
    if list.lights.len() > MAX_LIGHTS {
        return Err(fail(
            LIGHTS,
            K::Bounds(format!(
                "{} lights, more than the limit of {MAX_LIGHTS}",
                list.lights.len()
            )),
        ));
    }
    list.lights
        .iter()
        .enumerate()
        .map(|(i, l)| light(i, l, warnings))
        .collect()
}

fn light(i: usize, l: &json::Light, warnings: &mut Warnings) -> R<Light> {
    let ptr = |field: &str| format!("{LIGHTS}/{i}/{field}");
    let color = l.color.unwrap_or([1.0; 3]);
    finite(&ptr("color"), &format!("light {i} color"), &color)?;
    if let Some(c) = color.iter().find(|c| **c < 0.0) {
        return Err(invalid(
            ptr("color"),
            format!("light {i}: color component {c} is negative"),
        ));
    }
    if color.iter().any(|c| *c > 1.0) {
        warnings.push(
            W::LightValueOutOfRange,
            ptr("color"),
            format!("light {i}: color {color:?} is outside 0..=1; used as given"),
        );
    }
    let intensity = l.intensity.unwrap_or(1.0);
    finite(
        &ptr("intensity"),
        &format!("light {i} intensity"),
        &[intensity],
    )?;
    if intensity < 0.0 {
        return Err(invalid(
            ptr("intensity"),
            format!("light {i}: intensity {intensity} is negative"),
        ));
    }
    let kind = match l.kind.as_str() {
        "directional" => LightKind::Directional,
        "point" => LightKind::Point,
        "spot" => {
            let spot = l.spot.as_ref();
            let inner = spot.and_then(|s| s.inner_cone_angle).unwrap_or(0.0);
            let outer = spot.and_then(|s| s.outer_cone_angle).unwrap_or(FRAC_PI_4);
            finite(
                &ptr("spot"),
                &format!("light {i} cone angles"),
                &[inner, outer],
            )?;
            if !(0.0 <= inner && inner < outer && outer <= FRAC_PI_2) {
                return Err(invalid(
                    ptr("spot"),
                    format!(
                        "light {i}: cone angles innerConeAngle {inner} and outerConeAngle {outer} \
                         must satisfy 0 <= inner < outer <= pi/2 (radians)"
                    ),
                ));
            }
            LightKind::Spot {
                inner_cone_angle: inner,
                outer_cone_angle: outer,
            }
        }
        other => {
            return Err(invalid(
                ptr("type"),
                format!("light {i}: type {other:?} is not directional, point or spot"),
            ));
        }
    };
    let range = match (l.range, kind) {
        (None, _) => None,
        (Some(r), LightKind::Directional) => {
            warnings.push(
                W::LightValueOutOfRange,
                ptr("range"),
                format!("light {i}: a directional light has no range ({r}); ignored"),
            );
            None
        }
        (Some(r), _) => {
            finite(&ptr("range"), &format!("light {i} range"), &[r])?;
            if r <= 0.0 {
                return Err(invalid(
                    ptr("range"),
                    format!("light {i}: range {r} must be greater than 0 (metres)"),
                ));
            }
            Some(r)
        }
    };
    Ok(Light {
        name: l.name.clone(),
        kind,
        color: Vec3::from_array(color),
        intensity,
        range,
    })
}

/// The scene's light nodes in skeleton order (`node_of_joint`), after checking every
/// node's light index against `light_count`.
pub(super) fn light_instances(
    doc: &json::Root,
    node_of_joint: &[usize],
    light_count: usize,
    warnings: &mut Warnings,
) -> R<Vec<LightInstance>> {
    let node_light = |n: usize| {
        doc.nodes
            .get(n)
            .and_then(|node| node.extensions.as_ref())
            .and_then(|e| e.lights_punctual.as_ref())
            .map(|l| l.light)
    };
    for n in 0..doc.nodes.len() {
        if let Some(l) = node_light(n) {
            check_index(
                format!("/nodes/{n}/extensions/KHR_lights_punctual/light"),
                "light",
                l,
                light_count,
            )?;
        }
    }
    let mut out = Vec::new();
    let mut placed = 0usize;
    for (j, &n) in node_of_joint.iter().enumerate() {
        let Some(light) = node_light(n) else {
            continue;
        };
        placed += 1;
        if out.len() < MAX_SCENE_LIGHTS {
            out.push(LightInstance {
                joint: puppetry_rig::JointIndex(j as u32),
                light,
            });
        }
    }
    if placed > MAX_SCENE_LIGHTS {
        warnings.push(
            W::LightsOverLimit,
            "/extensions/KHR_lights_punctual",
            format!(
                "the scene places {placed} lights; only the first {MAX_SCENE_LIGHTS} \
                 (in node order, parents first) are kept"
            ),
        );
    }
    Ok(out)
}

/// The variant names and every primitive's mappings, indices checked against the
/// variants and `material_count`.
pub(super) fn variants(
    doc: &json::Root,
    material_count: usize,
) -> R<(Vec<String>, Vec<PrimitiveVariants>)> {
    let names: Vec<String> = doc
        .extensions
        .as_ref()
        .and_then(|e| e.materials_variants.as_ref())
        .map(|v| v.variants.iter().map(|v| v.name.clone()).collect())
        .unwrap_or_default();
    if names.len() > MAX_VARIANTS {
        return Err(fail(
            "/extensions/KHR_materials_variants/variants",
            K::Bounds(format!(
                "{} variants, more than the limit of {MAX_VARIANTS}",
                names.len()
            )),
        ));
    }
    let mut mappings = Vec::new();
    // Which variants the current primitive mapped (reset entry by entry after each).
    let mut seen = vec![false; names.len()];
    for (mi, mesh) in doc.meshes.iter().enumerate() {
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let Some(v) = p
                .extensions
                .as_ref()
                .and_then(|e| e.materials_variants.as_ref())
            else {
                continue;
            };
            let base = format!("/meshes/{mi}/primitives/{pi}/extensions/KHR_materials_variants");
            let mut materials: Vec<(usize, usize)> = Vec::new();
            for (k, m) in v.mappings.iter().enumerate() {
                let ptr = format!("{base}/mappings/{k}");
                check_index(
                    format!("{ptr}/material"),
                    "material",
                    m.material,
                    material_count,
                )?;
                for (q, &variant) in m.variants.iter().enumerate() {
                    check_index(
                        format!("{ptr}/variants/{q}"),
                        "variant",
                        variant,
                        names.len(),
                    )?;
                    if std::mem::replace(&mut seen[variant], true) {
                        return Err(invalid(
                            format!("{ptr}/variants/{q}"),
                            format!(
                                "variant {variant} is mapped twice in this primitive's mappings"
                            ),
                        ));
                    }
                    materials.push((variant, m.material));
                }
            }
            for &(variant, _) in &materials {
                seen[variant] = false;
            }
            mappings.push(PrimitiveVariants {
                mesh: mi,
                primitive: pi,
                default_material: p.material,
                materials,
            });
        }
    }
    Ok((names, mappings))
}
