//! `KHR_animation_pointer` targets: a channel's JSON pointer parsed and checked against
//! the document (the index exists, the property is one puppetry represents, the texture
//! a transform pointer names is there). What the accessor must hold is checked by the
//! caller (`animations`), from [`PropertyTarget::width`].
//!
//! ```text
//!  "/nodes/3/rotation"                                ─▶ Node { node: 3, path: "rotation" }
//!  "/materials/0/pbrMetallicRoughness/baseColorFactor" ─▶ Property(Material 0, BaseColor)
//!  "/cameras/0/perspective/yfov"                       ─▶ Skipped("cameras are not imported")
//!  "/materials/9/…" with 2 materials                   ─▶ error (index out of range)
//! ```

use super::{R, check_index, invalid};
use crate::asset::{Light, LightKind, Material};
use crate::json;
use crate::property::{
    LayerField, LightField, MAX_POINTER_LEN, MaterialField, PropertyTarget, TextureSlot,
};

/// What a pointer names.
#[derive(Debug, PartialEq)]
pub(super) enum Target {
    /// A node track.
    Node { node: usize, path: &'static str },
    /// A property import represents.
    Property(PropertyTarget),
    /// Something import does not represent, and why.
    Skipped(String),
}

/// The pointer's reference tokens, unescaped (`~1` is `/`, `~0` is `~`).
fn tokens(pointer: &str) -> Option<Vec<String>> {
    let rest = pointer.strip_prefix('/')?;
    Some(
        rest.split('/')
            .map(|t| t.replace("~1", "/").replace("~0", "~"))
            .collect(),
    )
}

/// An array index token: digits only, no leading zero (RFC 6901).
fn index(token: &str) -> Option<usize> {
    let digits = !token.is_empty() && token.bytes().all(|b| b.is_ascii_digit());
    if !digits || (token.len() > 1 && token.starts_with('0')) {
        return None;
    }
    token.parse().ok()
}

/// Parses `pointer` (found at `at`, a JSON pointer into the file) against `doc` and the
/// imported `materials` and `lights`.
pub(super) fn parse(
    doc: &json::Root,
    materials: &[Material],
    lights: &[Light],
    pointer: &str,
    at: &str,
) -> R<Target> {
    if pointer.len() > MAX_POINTER_LEN {
        return Err(invalid(
            at,
            format!(
                "pointer is {} bytes long; at most {MAX_POINTER_LEN} are read",
                pointer.len()
            ),
        ));
    }
    let Some(tokens) = tokens(pointer) else {
        return Err(invalid(
            at,
            format!("pointer {pointer:?} does not start with '/' (it must be a JSON pointer)"),
        ));
    };
    let t: Vec<&str> = tokens.iter().map(String::as_str).collect();
    let skipped = |why: String| Ok(Target::Skipped(why));
    match t.as_slice() {
        ["nodes", n, rest @ ..] => {
            let Some(n) = index(n) else {
                return Err(invalid(
                    at,
                    format!("pointer {pointer:?}: {n:?} is not a node index"),
                ));
            };
            let node = check_index(at, "node", n, doc.nodes.len())?;
            let path = match rest {
                ["translation"] => "translation",
                ["rotation"] => "rotation",
                ["scale"] => "scale",
                ["weights"] => "weights",
                _ => {
                    return skipped(format!(
                        "node {node} property /{} is not translation, rotation, scale or weights",
                        rest.join("/")
                    ));
                }
            };
            Ok(Target::Node { node, path })
        }
        ["materials", m, rest @ ..] => {
            let Some(m) = index(m) else {
                return Err(invalid(
                    at,
                    format!("pointer {pointer:?}: {m:?} is not a material index"),
                ));
            };
            let material = check_index(at, "material", m, doc.materials.len())?;
            let Some(imported) = materials.get(material) else {
                return Err(invalid(at, "material vanished"));
            };
            material_field(material, imported, rest)
        }
        ["extensions", "KHR_lights_punctual", "lights", n, rest @ ..] => {
            let Some(n) = index(n) else {
                return Err(invalid(
                    at,
                    format!("pointer {pointer:?}: {n:?} is not a light index"),
                ));
            };
            let light = check_index(at, "light", n, lights.len())?;
            light_field(light, &lights[light], rest)
        }
        ["cameras", ..] => skipped("cameras are not imported".into()),
        ["meshes", ..] => skipped(
            "mesh properties (morph weights by mesh) are not animated; animate /nodes/N/weights"
                .into(),
        ),
        _ => skipped(format!("{pointer:?} is not a property puppetry animates")),
    }
}

/// The field of light `light` that the tokens after `/extensions/KHR_lights_punctual/lights/N`
/// name.
fn light_field(light: usize, l: &Light, rest: &[&str]) -> R<Target> {
    let field = match rest {
        ["color"] => LightField::Color,
        ["intensity"] => LightField::Intensity,
        ["range"] => LightField::Range,
        ["spot", "innerConeAngle"] => LightField::InnerConeAngle,
        ["spot", "outerConeAngle"] => LightField::OuterConeAngle,
        _ => {
            return Ok(Target::Skipped(format!(
                "light property /{} is not one puppetry animates (color, intensity, range, spot cone angles)",
                rest.join("/")
            )));
        }
    };
    let fits = match field {
        LightField::Range => !matches!(l.kind, LightKind::Directional),
        LightField::InnerConeAngle | LightField::OuterConeAngle => {
            matches!(l.kind, LightKind::Spot { .. })
        }
        LightField::Color | LightField::Intensity => true,
    };
    if !fits {
        return Ok(Target::Skipped(format!(
            "light {light} is a {} light: it has no {}",
            l.kind.name(),
            field.name()
        )));
    }
    Ok(Target::Property(PropertyTarget::Light { light, field }))
}

/// The field of material `material` that the tokens after `/materials/N` name.
fn material_field(material: usize, m: &Material, rest: &[&str]) -> R<Target> {
    use MaterialField as F;
    let property = |field| {
        Ok(Target::Property(PropertyTarget::Material {
            material,
            field,
        }))
    };
    let field = match rest {
        ["pbrMetallicRoughness", "baseColorFactor"] => F::BaseColor,
        ["pbrMetallicRoughness", "metallicFactor"] => F::Metallic,
        ["pbrMetallicRoughness", "roughnessFactor"] => F::Roughness,
        ["emissiveFactor"] => F::EmissiveFactor,
        [
            "extensions",
            "KHR_materials_emissive_strength",
            "emissiveStrength",
        ] => F::EmissiveStrength,
        ["alphaCutoff"] => F::AlphaCutoff,
        ["normalTexture", "scale"] => F::NormalScale,
        ["occlusionTexture", "strength"] => F::OcclusionStrength,
        ["extensions", extension, property] => {
            match LayerField::from_pointer(extension, property) {
                Some(f) => F::Layer(f),
                None => return texture_field(material, m, rest),
            }
        }
        _ => return texture_field(material, m, rest),
    };
    let needs = match field {
        F::NormalScale => Some(TextureSlot::Normal),
        F::OcclusionStrength => Some(TextureSlot::Occlusion),
        _ => None,
    };
    if let Some(slot) = needs.filter(|s| s.of(m).is_none()) {
        return Ok(Target::Skipped(format!(
            "material {material} has no {}",
            slot.json_path()
        )));
    }
    property(field)
}

/// `…Texture/extensions/KHR_texture_transform/offset|rotation|scale` of one of the five
/// texture slots.
fn texture_field(material: usize, m: &Material, rest: &[&str]) -> R<Target> {
    let path = rest.join("/");
    for slot in TextureSlot::ALL {
        let Some(after) = path
            .strip_prefix(slot.json_path())
            .and_then(|p| p.strip_prefix("/extensions/KHR_texture_transform/"))
        else {
            continue;
        };
        let field = match after {
            "offset" => MaterialField::TextureOffset(slot),
            "rotation" => MaterialField::TextureRotation(slot),
            "scale" => MaterialField::TextureScale(slot),
            _ => break,
        };
        if slot.of(m).is_none() {
            return Ok(Target::Skipped(format!(
                "material {material} has no {}",
                slot.json_path()
            )));
        }
        return Ok(Target::Property(PropertyTarget::Material {
            material,
            field,
        }));
    }
    Ok(Target::Skipped(format!(
        "material property /{path} is not one puppetry animates (base colour, metallic, roughness, emissive factor and strength, alpha cutoff, normal scale, occlusion strength, texture transforms)"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::asset::{TextureRef, TextureTransform};

    fn doc(json: &str) -> json::Root {
        json::parse(json.as_bytes()).unwrap_or_else(|e| panic!("{e:?}"))
    }

    #[test]
    fn pointers_parse_to_their_targets() {
        let d = doc(r#"{"asset":{"version":"2.0"},"nodes":[{},{}],"materials":[{},{}]}"#);
        let textured = Material {
            base_color_texture: Some(TextureRef {
                texture: 0,
                tex_coord: 0,
                transform: TextureTransform::default(),
                scale: 1.0,
            }),
            ..Material::default()
        };
        let mats = [Material::default(), textured];
        let p = |s: &str| parse(&d, &mats, &[], s, "/at");
        assert_eq!(
            p("/nodes/1/rotation").ok(),
            Some(Target::Node {
                node: 1,
                path: "rotation"
            })
        );
        let mat = |material, field| {
            Some(Target::Property(PropertyTarget::Material {
                material,
                field,
            }))
        };
        assert_eq!(
            p("/materials/0/pbrMetallicRoughness/baseColorFactor").ok(),
            mat(0, MaterialField::BaseColor)
        );
        assert_eq!(
            p("/materials/0/extensions/KHR_materials_emissive_strength/emissiveStrength").ok(),
            mat(0, MaterialField::EmissiveStrength)
        );
        assert_eq!(
            p("/materials/1/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform/offset").ok(),
            mat(1, MaterialField::TextureOffset(TextureSlot::BaseColor))
        );
        // Material 0 has no base colour texture, nor a normal texture.
        for s in [
            "/materials/0/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform/offset",
            "/materials/0/normalTexture/scale",
            "/cameras/0/perspective/yfov",
            "/materials/0/extensions/KHR_materials_dispersion/dispersion",
            "/nodes/0/extensions/KHR_node_visibility/visible",
        ] {
            assert!(matches!(p(s), Ok(Target::Skipped(_))), "{s}");
        }
        // Bad indices and malformed pointers are errors.
        for s in [
            "/extensions/KHR_lights_punctual/lights/0/intensity",
            "/nodes/2/rotation",
            "/materials/2/alphaCutoff",
            "/materials/01/alphaCutoff",
            "/nodes/x/rotation",
            "nodes/0/rotation",
        ] {
            assert!(p(s).is_err(), "{s}");
        }
        let long = format!("/materials/0/{}", "a".repeat(MAX_POINTER_LEN));
        assert!(p(&long).is_err());
        assert_eq!(tokens("/a~1b/c~0d"), Some(vec!["a/b".into(), "c~d".into()]));
    }
}
