//! Upload validation: every reference, attribute length, index and image size of an
//! [`Asset`] is checked before anything is allocated, so a bad file fails with the first
//! bad mesh, primitive, reference or image named and leaves the device untouched.
//!
//! (Only [`UploadError::TooLarge`] waits for the upload itself: it depends on which
//! primitives are drawn.)

use puppetry_gltf::{Asset, Primitive};
use thiserror::Error;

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

/// Checks `asset` in the order the upload reads it: instances, skins, primitives,
/// textures, materials, images.
///
/// # Errors
/// The first problem found.
pub(super) fn validate(asset: &Asset) -> Result<(), UploadError> {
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
    Ok(())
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
