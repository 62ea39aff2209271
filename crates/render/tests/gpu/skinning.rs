//! GPU skinning (shaders/skinning.wgsl) against the CPU reference
//! (`puppetry_rig::skinning::{apply_morph, skin, skin_dual_quaternion}`) on every skinned or
//! morphed shared model, in a bent pose with every morph weight at 0.5; positions to 1e-4
//! of the model's size. Linear blend skinning and dual quaternions alike.

use glam::{Mat4, Vec3, Vec4};
use puppetry_gltf::{Asset, Topology};
use puppetry_render::{Gpu, Pose, Renderer, RendererOptions};
use puppetry_rig::skinning::{
    JointDq, SkinningMethod, apply_morph, joint_dual_quaternions, joint_matrices, skin,
    skin_dual_quaternion,
};

/// CPU reference of what the GPU writes for one instance's primitive.
fn cpu_reference(
    asset: &Asset,
    inst: usize,
    prim: usize,
    world: &[Mat4],
    weights: &[f32],
    method: SkinningMethod,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec4>) {
    let mi = &asset.instances[inst];
    let p = &asset.meshes[mi.mesh].primitives[prim];
    let n = p.positions.len();
    let morph = |base: &[Vec3],
                 pick: &dyn Fn(&puppetry_gltf::MorphTarget) -> Option<&Vec<Vec3>>| {
        let zeros = vec![Vec3::ZERO; n];
        let deltas: Vec<&[Vec3]> = p
            .targets
            .iter()
            .map(|t| pick(t).map_or(&zeros[..], |d| &d[..]))
            .collect();
        let mut out = vec![Vec3::ZERO; n];
        apply_morph(base, &deltas, weights, &mut out);
        out
    };
    let pos = morph(&p.positions, &|t| t.positions.as_ref());
    let nrm = morph(p.normals.as_deref().unwrap_or(&vec![Vec3::ZERO; n]), &|t| {
        t.normals.as_ref()
    });
    let tan_base: Vec<Vec3> = p.tangents.as_ref().map_or(vec![Vec3::X; n], |t| {
        t.iter().map(|v| v.truncate()).collect()
    });
    let tan3 = morph(&tan_base, &|t| t.tangents.as_ref());
    let tan: Vec<Vec4> = tan3
        .iter()
        .enumerate()
        .map(|(v, t)| t.extend(p.tangents.as_ref().map_or(1.0, |tt| tt[v].w)))
        .collect();
    let (mut op, mut on, mut ot) = (
        vec![Vec3::ZERO; n],
        vec![Vec3::ZERO; n],
        vec![Vec4::ZERO; n],
    );
    match (mi.skin, &p.influences) {
        (Some(s), Some(inf)) if inf.per_vertex > 0 => {
            let skin_ = &asset.skins[s];
            let mut mats = vec![Mat4::IDENTITY; skin_.joints.len()];
            joint_matrices(world, &skin_.joints, &skin_.inverse_bind, &mut mats);
            if method == SkinningMethod::DualQuaternion {
                let mut dqs = vec![JointDq::IDENTITY; mats.len()];
                joint_dual_quaternions(&mats, &mut dqs);
                skin_dual_quaternion(
                    &dqs,
                    inf,
                    &pos,
                    Some(&nrm),
                    Some(&tan),
                    &mut op,
                    Some(&mut on),
                    Some(&mut ot),
                );
            } else {
                skin(
                    &mats,
                    inf,
                    &pos,
                    Some(&nrm),
                    Some(&tan),
                    &mut op,
                    Some(&mut on),
                    Some(&mut ot),
                );
            }
        }
        _ => {
            let m = world[mi.joint.get()];
            let inf = puppetry_rig::skinning::Influences {
                per_vertex: 1,
                joints: vec![0; n],
                weights: vec![1.0; n],
            };
            skin(
                &[m],
                &inf,
                &pos,
                Some(&nrm),
                Some(&tan),
                &mut op,
                Some(&mut on),
                Some(&mut ot),
            );
        }
    }
    (op, on, ot)
}

pub fn gpu_skinning_matches_cpu_reference_on_every_shared_model(gpu: &Gpu) {
    every_shared_model(gpu, SkinningMethod::Linear);
}

/// The dual-quaternion path of the same pass against `skin_dual_quaternion`; and, so that
/// a GPU still blending linearly cannot pass, the two CPU methods differ by far more than
/// the tolerance on some model.
pub fn gpu_dual_quaternion_skinning_matches_cpu_reference_on_every_shared_model(gpu: &Gpu) {
    let apart = every_shared_model(gpu, SkinningMethod::DualQuaternion);
    assert!(
        apart > 100.0,
        "linear and dual-quaternion skinning differ by at most {apart} tolerances"
    );
}

/// Checks every shared model skinned with `method`; returns the largest distance
/// between the two CPU methods on any model, in that model's tolerances.
fn every_shared_model(gpu: &Gpu, method: SkinningMethod) -> f32 {
    let mut renderer = Renderer::new(gpu, &RendererOptions::default()).unwrap();
    let mut checked = Vec::new();
    let mut apart = 0.0f32;
    for file in crate::common::model_files() {
        let asset =
            puppetry_gltf::import(&file, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
        let deforms = asset.instances.iter().any(|i| i.skin.is_some())
            || asset
                .meshes
                .iter()
                .any(|m| m.primitives.iter().any(|p| !p.targets.is_empty()));
        if !deforms {
            continue;
        }
        let world = crate::common::bent_pose(&asset, 1.0);
        let weights: Vec<Vec<f32>> = asset
            .instances
            .iter()
            .map(|i| {
                let mesh = &asset.meshes[i.mesh];
                let k = mesh
                    .primitives
                    .iter()
                    .map(|p| p.targets.len())
                    .max()
                    .unwrap_or(0)
                    .max(mesh.weights.len());
                (0..k)
                    .map(|t| 0.25 + 0.5 * ((t % 3) as f32 / 2.0))
                    .collect()
            })
            .collect();
        let mut model = renderer
            .upload(&asset)
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        model.set_skinning(method);
        let gpu_out = renderer
            .skin_to_cpu(
                &mut model,
                &Pose {
                    joint_world: &world,
                    morph_weights: &weights,
                },
            )
            .unwrap();
        // Same order as GpuModel: instances, then their triangle primitives.
        let mut k = 0;
        let mut size = 0.0f32;
        let mut model_apart = 0.0f32;
        let mut worst = (0.0f32, 0.0f32, String::new());
        for (ii, inst) in asset.instances.iter().enumerate() {
            for (pi, p) in asset.meshes[inst.mesh].primitives.iter().enumerate() {
                let drawn = !matches!(
                    p.topology,
                    Topology::Points | Topology::Lines | Topology::LineLoop | Topology::LineStrip
                ) && !p.positions.is_empty()
                    && p.indices.as_ref().is_none_or(|i| i.len() >= 3);
                if !drawn {
                    continue;
                }
                let (cp, cn, ct) = cpu_reference(&asset, ii, pi, &world, &weights[ii], method);
                let other = match method {
                    SkinningMethod::Linear => SkinningMethod::DualQuaternion,
                    SkinningMethod::DualQuaternion => SkinningMethod::Linear,
                };
                let (op, _, _) = cpu_reference(&asset, ii, pi, &world, &weights[ii], other);
                for v in 0..cp.len() {
                    model_apart = model_apart.max((op[v] - cp[v]).length());
                }
                let g = &gpu_out[k];
                k += 1;
                assert_eq!(g.len(), cp.len());
                for v in 0..cp.len() {
                    size = size.max(cp[v].abs().max_element());
                    let gp = Vec3::from_slice(&g[v].position[..3]);
                    let dp = (gp - cp[v]).length();
                    if dp > worst.0 {
                        worst.0 = dp;
                        worst.2 =
                            format!("instance {ii} prim {pi} vertex {v}: gpu {gp} cpu {}", cp[v]);
                    }
                    let gn = Vec3::from_slice(&g[v].normal[..3]);
                    if cn[v].length() > 0.5 {
                        worst.1 = worst.1.max((gn - cn[v]).length());
                    }
                    let gt = Vec4::from_slice(&g[v].tangent);
                    if p.tangents.is_some() && ct[v].truncate().length() > 0.5 {
                        worst.1 = worst.1.max((gt - ct[v]).length());
                    }
                }
            }
        }
        assert_eq!(k, gpu_out.len(), "{}", file.display());
        let tol = 1e-4 * size.max(1e-3);
        apart = apart.max(model_apart / tol);
        eprintln!(
            "{} ({method}): size {size}, position error {}, normal/tangent error {}",
            file.display(),
            worst.0,
            worst.1
        );
        assert!(
            worst.0 <= tol,
            "{}: position error {} > {tol}: {}",
            file.display(),
            worst.0,
            worst.2
        );
        assert!(
            worst.1 <= 2e-3,
            "{}: normal/tangent error {}",
            file.display(),
            worst.1
        );
        checked.push(file.file_stem().unwrap().to_string_lossy().to_string());
    }
    for must in [
        "CesiumMan",
        "RiggedSimple",
        "RiggedFigure",
        "BrainStem",
        "Fox",
        "SimpleSkin",
        "AnimatedMorphCube",
        "MorphStressTest",
        "RecursiveSkeletons",
    ] {
        assert!(
            checked.iter().any(|c| c == must),
            "{must} not checked; checked {checked:?}"
        );
    }
    apart
}
