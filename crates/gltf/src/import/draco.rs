//! `KHR_draco_mesh_compression`: a primitive's attributes and indices decoded from a Draco
//! stream by `draco-core` (pure Rust, no unsafe code), into the bytes of the accessors that
//! describe them, which the accessor reader then checks and converts like any other.
//!
//! ```text
//!  primitive.extensions.KHR_draco_mesh_compression { bufferView, attributes: {NAME: id} }
//!    ──view_of──▶ stream ──MeshDecoder (DecodeLimits: the accessors' counts, the budget)──▶
//!    points × attributes, faces ──per accessor, in its componentType──▶ Ctx::decoded
//!    ──accessors::decode (an accessor without a bufferView)──▶ the primitive as usual
//! ```
//!
//! Hostile-file rules: the accessors say how many points and faces to expect, and the
//! decoder is held to exactly those (`DecodeLimits`) and to the import budget before it
//! allocates; every attribute the extension names must exist in the stream with the
//! accessor's component count; decoder errors become import errors naming the primitive
//! and the buffer view.

use super::buffers::view_of;
use super::{Ctx, R, fail, invalid};
use crate::accessor::Comp;
use crate::error::ImportErrorKind as K;
use crate::json;
use draco_core::{DataType, DecodeLimits, DecoderBuffer, MeshDecoder, PointIndex};

/// What one Draco-compressed primitive held, as `puppetry info` lists it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DracoPrimitive {
    /// glTF mesh index.
    pub mesh: usize,
    /// Primitive index in the mesh.
    pub primitive: usize,
    /// The buffer view of the stream.
    pub view: usize,
    /// Bytes of the stream.
    pub stored_bytes: u64,
    /// Bytes of the decoded accessors (attributes and indices, in their component types).
    pub decoded_bytes: u64,
    /// Decoded points (vertices).
    pub points: usize,
    /// Decoded triangles.
    pub faces: usize,
    /// The attributes, by glTF name, in name order.
    pub attributes: Vec<String>,
}

/// The number of components of an accessor `type`.
fn components(kind: &str) -> Option<usize> {
    Some(match kind {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        _ => return None,
    })
}

/// `values` (one f32 per component, point order) as little-endian `comp` bytes; Draco's
/// floats go into normalized integers as the accessor's `normalized` says, its integers
/// as they are.
fn encode(values: &[f32], from_float: bool, comp: Comp, normalized: bool) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * comp.size());
    let int = |v: f32, lo: f32, hi: f32| -> f64 {
        let v = if from_float && normalized { v * hi } else { v };
        f64::from(v.round().clamp(lo, hi))
    };
    for &v in values {
        match comp {
            Comp::F32 => out.extend(v.to_le_bytes()),
            Comp::I8 => out.extend((int(v, -127.0, 127.0) as i8).to_le_bytes()),
            Comp::U8 => out.extend((int(v, 0.0, 255.0) as u8).to_le_bytes()),
            Comp::I16 => out.extend((int(v, -32767.0, 32767.0) as i16).to_le_bytes()),
            Comp::U16 => out.extend((int(v, 0.0, 65535.0) as u16).to_le_bytes()),
            Comp::U32 => {
                out.extend(
                    (f64::from(v).round().clamp(0.0, f64::from(u32::MAX)) as u32).to_le_bytes(),
                );
            }
        }
    }
    out
}

impl Ctx<'_> {
    /// Decodes primitive `k` of mesh `mi`'s Draco stream, when it has one, into
    /// [`Ctx::decoded`] (cleared first), and records it for `info`.
    pub(super) fn draco_primitive(&mut self, mi: usize, k: usize, p: &json::Primitive) -> R<()> {
        self.decoded.clear();
        let Some(ext) = p.extensions.as_ref().and_then(|e| e.draco.as_ref()) else {
            return Ok(());
        };
        let doc = self.doc;
        let ptr = format!("/meshes/{mi}/primitives/{k}");
        let eptr = format!("{ptr}/extensions/KHR_draco_mesh_compression");
        let mode = p.mode.unwrap_or(4);
        if mode != 4 {
            return Err(invalid(
                format!("{ptr}/mode"),
                format!("a Draco-compressed primitive must be TRIANGLES (mode 4), not mode {mode}"),
            ));
        }
        let stream = view_of(
            doc,
            &self.buffers,
            ext.buffer_view,
            &format!("{eptr}/bufferView"),
        )?
        .0;
        // The accessors say what to expect: every point attribute has the POSITION count.
        let accessor = |name: &str, index: usize| -> R<(&json::Accessor, usize)> {
            let acc = doc.accessors.get(index).ok_or_else(|| {
                fail(
                    format!("{ptr}/attributes/{name}"),
                    K::Index {
                        what: "accessor",
                        index,
                        count: doc.accessors.len(),
                    },
                )
            })?;
            let count = usize::try_from(acc.count).unwrap_or(usize::MAX);
            Ok((acc, count))
        };
        let pos = *p
            .attributes
            .get("POSITION")
            .ok_or_else(|| invalid(format!("{ptr}/attributes"), "primitive has no POSITION"))?;
        let (_, points) = accessor("POSITION", pos)?;
        let faces = match p.indices {
            Some(i) => {
                let (_, n) = accessor("indices", i)?;
                n / 3
            }
            None => 0,
        };
        let mut limits = DecodeLimits::default();
        limits.max_points = points as u64;
        limits.max_faces = faces as u64;
        limits.max_decoded_bytes = self.budget.remaining();
        let mut buffer = DecoderBuffer::new(stream).with_limits(limits);
        let mut mesh = draco_core::Mesh::new();
        let draco_fail = |what: String| {
            fail(
                eptr.clone(),
                K::Invalid(format!(
                    "Draco stream in bufferView {}: {what}",
                    ext.buffer_view
                )),
            )
        };
        MeshDecoder::new()
            .decode(&mut buffer, &mut mesh)
            .map_err(|e| draco_fail(format!("does not decode: {e}")))?;
        if mesh.num_points() != points {
            return Err(draco_fail(format!(
                "decodes to {} points but the POSITION accessor has count {points}",
                mesh.num_points()
            )));
        }
        let mut decoded_bytes = 0u64;
        for (name, &uid) in &ext.attributes {
            let Some(&index) = p.attributes.get(name) else {
                return Err(invalid(
                    format!("{eptr}/attributes/{name}"),
                    format!(
                        "the extension compresses {name} but the primitive has no such attribute"
                    ),
                ));
            };
            let (acc, count) = accessor(name, index)?;
            let aptr = format!("/accessors/{index}");
            if count != points {
                return Err(invalid(
                    aptr,
                    format!("{name} has count {count} but the Draco stream has {points} points"),
                ));
            }
            let comps = components(&acc.kind).ok_or_else(|| {
                invalid(
                    &aptr,
                    format!("type {} cannot hold a Draco attribute", acc.kind),
                )
            })?;
            let comp = Comp::from_code(acc.component_type).ok_or_else(|| {
                invalid(
                    &aptr,
                    format!(
                        "componentType {} is not a glTF component type",
                        acc.component_type
                    ),
                )
            })?;
            let att = mesh.attribute_by_unique_id(uid).ok_or_else(|| {
                draco_fail(format!(
                    "has no attribute with unique id {uid} (for {name})"
                ))
            })?;
            if usize::from(att.num_components()) != comps {
                return Err(draco_fail(format!(
                    "attribute {uid} ({name}) has {} components but accessor {index} is {}",
                    att.num_components(),
                    acc.kind
                )));
            }
            let bytes = (points * comps * comp.size()) as u64;
            self.budget.take(bytes.saturating_mul(2), &aptr)?;
            // Every point must map to a value the attribute has.
            if let Some(bad) = (0..points)
                .find(|&q| att.mapped_index(PointIndex(q as u32)).0 as usize >= att.size())
            {
                return Err(draco_fail(format!(
                    "point {bad} has no value of attribute {uid} ({name})"
                )));
            }
            let from_float = matches!(att.data_type(), DataType::Float32 | DataType::Float64);
            let values = att.read_f32s(points, comps);
            self.decoded
                .insert(index, encode(&values, from_float, comp, acc.normalized));
            decoded_bytes += bytes;
        }
        if let Some(i) = p.indices {
            let (acc, count) = accessor("indices", i)?;
            let iptr = format!("/accessors/{i}");
            let corners = mesh.num_faces() * 3;
            if count != corners {
                return Err(invalid(
                    iptr,
                    format!(
                        "indices have count {count} but the Draco stream has {} triangles",
                        mesh.num_faces()
                    ),
                ));
            }
            let comp = Comp::from_code(acc.component_type).ok_or_else(|| {
                invalid(
                    &iptr,
                    format!(
                        "componentType {} is not a glTF component type",
                        acc.component_type
                    ),
                )
            })?;
            let bytes = (corners * comp.size()) as u64;
            self.budget.take(bytes.saturating_mul(2), &iptr)?;
            let flat: Vec<u32> = mesh
                .faces()
                .iter()
                .flat_map(|f| f.iter().map(|v| v.0))
                .collect();
            if let Some(bad) = flat.iter().find(|&&v| v as usize >= points) {
                return Err(draco_fail(format!(
                    "a triangle uses point {bad} of {points}"
                )));
            }
            let mut out = Vec::with_capacity(flat.len() * comp.size());
            for v in flat {
                match comp {
                    Comp::U8 => out.push(u8::try_from(v).map_err(|_| {
                        invalid(
                            &iptr,
                            format!("index {v} does not fit componentType UNSIGNED_BYTE"),
                        )
                    })?),
                    Comp::U16 => out.extend(
                        u16::try_from(v)
                            .map_err(|_| {
                                invalid(
                                    &iptr,
                                    format!("index {v} does not fit componentType UNSIGNED_SHORT"),
                                )
                            })?
                            .to_le_bytes(),
                    ),
                    Comp::U32 => out.extend(v.to_le_bytes()),
                    other => {
                        return Err(invalid(&iptr, format!("indices cannot be {other:?}")));
                    }
                }
            }
            self.decoded.insert(i, out);
            decoded_bytes += bytes;
        }
        self.draco.push(DracoPrimitive {
            mesh: mi,
            primitive: k,
            view: ext.buffer_view,
            stored_bytes: stream.len() as u64,
            decoded_bytes,
            points,
            faces: mesh.num_faces(),
            attributes: ext.attributes.keys().cloned().collect(),
        });
        Ok(())
    }
}
