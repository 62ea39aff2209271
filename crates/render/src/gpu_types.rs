//! Rust twins of the structs in `shaders/common.wgsl`, laid out byte for byte as WGSL
//! lays them out (vec4-aligned; `Pod` so they upload with `bytemuck`).

use bytemuck::{Pod, Zeroable};

/// `Vertex`: one skinned vertex, world space. 48 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuVertex {
    /// xyz position (metres), w = 1.
    pub position: [f32; 4],
    /// xyz unit normal, w unused.
    pub normal: [f32; 4],
    /// xyz unit tangent, w = bitangent sign.
    pub tangent: [f32; 4],
}

/// `Influence`: skin-joint index and weight.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuInfluence {
    /// Skin-joint index.
    pub joint: u32,
    /// Weight.
    pub weight: f32,
}

/// `SkinParams`. 96 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuSkinParams {
    /// World matrix of a rigid instance, column-major.
    pub model: [[f32; 4]; 4],
    /// Vertex count.
    pub vertex_count: u32,
    /// Influence slots per vertex (0 = rigid).
    pub influences_per_vertex: u32,
    /// Morph target count.
    pub target_count: u32,
    /// Skin joint count.
    pub joint_count: u32,
    /// 0 = linear blend skinning, 1 = dual quaternions ([`SKINNING_DUAL_QUATERNION`]).
    pub skinning: u32,
    /// Padding to the struct's 16-byte alignment.
    pub _pad: [u32; 3],
}

/// `SkinParams::skinning` for dual-quaternion skinning.
pub const SKINNING_DUAL_QUATERNION: u32 = 1;

/// `JointDq`: one joint's transform split for dual-quaternion skinning
/// (`puppetry_rig::skinning::JointDq`). 80 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuJointDq {
    /// Rotation, a unit quaternion (x, y, z, w).
    pub real: [f32; 4],
    /// Dual part `½ (t, 0) · real` (x, y, z, w).
    pub dual: [f32; 4],
    /// Scale/shear, applied first: three columns, w unused.
    pub scale: [[f32; 4]; 3],
}

impl From<&puppetry_rig::skinning::JointDq> for GpuJointDq {
    fn from(d: &puppetry_rig::skinning::JointDq) -> Self {
        let c = |v: glam::Vec3| v.extend(0.0).to_array();
        Self {
            real: d.real.to_array(),
            dual: d.dual.to_array(),
            scale: [c(d.scale.x_axis), c(d.scale.y_axis), c(d.scale.z_axis)],
        }
    }
}

/// `Frame`: per-frame constants of the draw passes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuFrame {
    /// Clip from world.
    pub view_proj: [[f32; 4]; 4],
    /// Light clip from world.
    pub light_view_proj: [[f32; 4]; 4],
    /// Eye (world), w = 1 perspective / 0 orthographic.
    pub eye: [f32; 4],
    /// View direction (world).
    pub view_dir: [f32; 4],
    /// Towards the key light; w intensity.
    pub key_dir: [f32; 4],
    /// Key light colour.
    pub key_color: [f32; 4],
    /// Towards the fill light; w intensity.
    pub fill_dir: [f32; 4],
    /// Fill light colour.
    pub fill_color: [f32; 4],
    /// Sky ambient colour.
    pub sky_color: [f32; 4],
    /// Ground ambient colour.
    pub ground_color: [f32; 4],
    /// Floor height, grid cell, floor radius, exposure.
    pub floor: [f32; 4],
    /// Footprint centre XZ and half-extents XZ.
    pub footprint: [f32; 4],
    /// Size and 1/size in pixels.
    pub viewport: [f32; 4],
    /// Flags (see common.wgsl).
    pub flags: [u32; 4],
    /// Tone curve and shading view codes (see common.wgsl).
    pub modes: [u32; 4],
    /// Image-based lighting: intensity (0: none), cos and sin of the rotation, specular
    /// mip count (see common.wgsl).
    pub env: [f32; 4],
    /// World from clip, column-major: the inverse of `view_proj` (the sky pass).
    pub inv_view_proj: [[f32; 4]; 4],
}

/// `Light`: one punctual light in world space (see `crate::lights`). 64 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuLight {
    /// xyz: position (world, metres; point and spot); w: kind (0 directional, 1 point,
    /// 2 spot).
    pub position: [f32; 4],
    /// xyz: unit direction the light shines along (world, the node's -Z); w: range in
    /// metres (0: infinite).
    pub direction: [f32; 4],
    /// rgb: colour × intensity (candela for point and spot, lux for directional); w unused.
    pub color: [f32; 4],
    /// x: spot cone scale, y: spot cone offset (the extension's sample code); zw unused.
    pub cone: [f32; 4],
}

/// `Lights`: the frame's punctual lights. 16 + 16 × 64 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuLights {
    /// x: number of lights in use; yzw unused.
    pub count: [u32; 4],
    /// The lights, `count` of them in use.
    pub lights: [GpuLight; crate::lights::MAX_LIGHTS],
}

/// `TextureSlot`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTextureSlot {
    /// UV matrix row 0, w = texcoord set.
    pub row0: [f32; 4],
    /// UV matrix row 1, w = 1 when bound.
    pub row1: [f32; 4],
}

/// `Material`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMaterial {
    /// Base colour factor (linear).
    pub base_color: [f32; 4],
    /// Emissive (linear).
    pub emissive: [f32; 4],
    /// Metallic, roughness, normal scale, occlusion strength.
    pub params: [f32; 4],
    /// Alpha mode, cutoff, double-sided, unlit (`KHR_materials_unlit`).
    pub alpha: [f32; 4],
    /// Dielectric F0 from the IOR, the IOR.
    pub ior: [f32; 4],
    /// Specular colour (rgb) and factor (w).
    pub specular: [f32; 4],
    /// Clearcoat factor, roughness, normal scale.
    pub clearcoat: [f32; 4],
    /// Sheen colour (rgb) and roughness (w).
    pub sheen: [f32; 4],
    /// Transmission factor, volume thickness, attenuation distance (0: none).
    pub transmission: [f32; 4],
    /// Attenuation colour (rgb).
    pub attenuation: [f32; 4],
    /// Iridescence factor, film IOR, thickness minimum and maximum (nm).
    pub iridescence: [f32; 4],
    /// Anisotropy strength, cos and sin of its rotation.
    pub anisotropy: [f32; 4],
    /// Texture slots, in [`MATERIAL_TEXTURES`] order.
    pub slots: [GpuTextureSlot; MATERIAL_TEXTURES],
}

/// Textures a material binds (group 1 bindings 1..=17 of the PBR pass): base colour,
/// metallic-roughness, normal, occlusion, emissive, then the layers' specular, specular
/// colour, clearcoat, clearcoat roughness, clearcoat normal, sheen colour, sheen roughness,
/// transmission, thickness, iridescence, iridescence thickness, anisotropy.
pub const MATERIAL_TEXTURES: usize = 17;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_match_wgsl_layout() {
        assert_eq!(size_of::<GpuVertex>(), 48);
        assert_eq!(size_of::<GpuInfluence>(), 8);
        assert_eq!(size_of::<GpuSkinParams>(), 96);
        assert_eq!(size_of::<GpuJointDq>(), 80);
        assert_eq!(size_of::<GpuFrame>(), 3 * 64 + 14 * 16);
        assert_eq!(size_of::<GpuMaterial>(), 12 * 16 + 17 * 32);
        assert_eq!(size_of::<GpuLight>(), 64);
        assert_eq!(size_of::<GpuLights>(), 16 + 16 * 64);
    }
}
