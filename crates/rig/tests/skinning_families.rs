//! Every kernel family this CPU has, forced one by one, against the reference `skin`:
//! positions, normals and tangents for K = 1, 2, 3, 4, 8 influences and every vertex count
//! that mixes whole blocks (of 8 and of 16) with tails. Prints which families it
//! checked, and fails where the CPU has AVX2 or AVX-512 and that family was not checked,
//! so that no family is ever passed by checking nothing. `PUPPETRY_SIMD` is tested in a
//! child process (the variable is read once per process).

use puppetry_rig::glam::{Mat4, Quat, Vec3, Vec4};
use puppetry_rig::skinning::{Influences, KernelFamily, skin, skin_fixed, skin_positions_fixed};

fn rng(state: &mut u64) -> f32 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 40) as f32) / ((1u64 << 24) as f32)
}

/// 16 random affine matrices (rotations, translations, non-uniform scales, every fifth
/// mirrored).
fn matrices(s: &mut u64) -> Vec<Mat4> {
    (0..16)
        .map(|i| {
            let axis = Vec3::new(rng(s) - 0.5, rng(s) - 0.5, rng(s) - 0.5).normalize();
            let mut scale = Vec3::new(0.5 + rng(s), 0.5 + rng(s), 0.5 + rng(s));
            if i % 5 == 0 {
                scale.x = -scale.x;
            }
            Mat4::from_scale_rotation_translation(
                scale,
                Quat::from_axis_angle(axis, rng(s) * 6.0),
                Vec3::new(rng(s), rng(s), rng(s)) * 4.0 - 2.0,
            )
        })
        .collect()
}

/// `n` vertices with `K` influences over 16 matrices (weights summing to 1), unit normals
/// and tangents with bitangent sign −1.
struct Mesh<const K: usize> {
    joints: Vec<[u16; K]>,
    weights: Vec<[f32; K]>,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    tangents: Vec<Vec4>,
}

fn mesh<const K: usize>(s: &mut u64, n: usize) -> Mesh<K> {
    let joints = (0..n)
        .map(|_| [0; K].map(|_| (rng(s) * 15.99) as u16))
        .collect();
    let weights = (0..n)
        .map(|_| {
            let w = [0.0; K].map(|_| 0.05 + rng(s));
            let sum: f32 = w.iter().sum();
            w.map(|x| x / sum)
        })
        .collect();
    let positions = (0..n)
        .map(|_| Vec3::new(rng(s), rng(s), rng(s)) * 2.0 - 1.0)
        .collect();
    let normals: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng(s) - 0.5, rng(s) - 0.5, rng(s) - 0.5).normalize())
        .collect();
    let tangents = normals
        .iter()
        .map(|n| n.any_orthonormal_vector().extend(-1.0))
        .collect();
    Mesh {
        joints,
        weights,
        positions,
        normals,
        tangents,
    }
}

/// Positions, normals and tangents of `skin_fixed` (or, with `positions_only`, positions
/// of `skin_positions_fixed`), each output one longer than the mesh (a sentinel the
/// kernel must not touch).
fn run<const K: usize>(
    mats: &[Mat4],
    m: &Mesh<K>,
    positions_only: bool,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec4>) {
    let n = m.positions.len();
    let (mut p, mut nn, mut t) = (
        vec![Vec3::splat(7.0); n + 1],
        vec![Vec3::splat(7.0); n + 1],
        vec![Vec4::splat(7.0); n + 1],
    );
    if positions_only {
        skin_positions_fixed::<K>(mats, &m.joints, &m.weights, &m.positions, &mut p[..n]);
    } else {
        skin_fixed::<K>(
            mats,
            &m.joints,
            &m.weights,
            &m.positions,
            Some(&m.normals),
            Some(&m.tangents),
            &mut p[..n],
            Some(&mut nn[..n]),
            Some(&mut t[..n]),
        );
    }
    (p, nn, t)
}

/// The reference: `skin` over the same influences.
fn reference<const K: usize>(mats: &[Mat4], m: &Mesh<K>) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec4>) {
    let n = m.positions.len();
    let influences = Influences {
        per_vertex: K,
        joints: m.joints.iter().flatten().copied().collect(),
        weights: m.weights.iter().flatten().copied().collect(),
    };
    let (mut p, mut nn, mut t) = (
        vec![Vec3::ZERO; n],
        vec![Vec3::ZERO; n],
        vec![Vec4::ZERO; n],
    );
    skin(
        mats,
        &influences,
        &m.positions,
        Some(&m.normals),
        Some(&m.tangents),
        &mut p,
        Some(&mut nn),
        Some(&mut t),
    );
    (p, nn, t)
}

fn diff3(a: Vec3, b: Vec3) -> f32 {
    (a - b).abs().max_element()
}

/// One family, `K` influences, every vertex count in 0..50 and 203: positions to 2e-5,
/// normals to 1e-3 where the reference is well conditioned (a blend of mirrored and plain
/// matrices can be near-singular), tangents to 1e-4 with their sign kept; nothing written
/// past the last vertex.
fn check_family<const K: usize>(family: KernelFamily) {
    let mut s = 101 + K as u64;
    let mats = matrices(&mut s);
    for n in (0..50).chain([203]) {
        let m = mesh::<K>(&mut s, n);
        let (rp, rn, rt) = reference(&mats, &m);
        let label = format!("{family} K={K} n={n}");
        let ((p, _, _), (fp, fnn, ft)) = family
            .force_on_this_thread(|| (run(&mats, &m, true), run(&mats, &m, false)))
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        for v in 0..n {
            let d = diff3(p[v], rp[v]);
            assert!(
                d <= 2e-5,
                "{label} P position {v}: {} vs {} ({d})",
                p[v],
                rp[v]
            );
            let d = diff3(fp[v], rp[v]);
            assert!(
                d <= 2e-5,
                "{label} PNT position {v}: {} vs {} ({d})",
                fp[v],
                rp[v]
            );
            if rn[v].length() > 0.5 {
                let d = diff3(fnn[v], rn[v]);
                assert!(
                    d <= 1e-3,
                    "{label} normal {v}: {} vs {} ({d})",
                    fnn[v],
                    rn[v]
                );
            }
            let d = diff3(ft[v].truncate(), rt[v].truncate());
            assert!(
                d <= 1e-4,
                "{label} tangent {v}: {} vs {} ({d})",
                ft[v],
                rt[v]
            );
            assert_eq!(ft[v].w, -1.0, "{label} tangent sign {v}");
        }
        let sentinel = (Vec3::splat(7.0), Vec3::splat(7.0), Vec4::splat(7.0));
        assert_eq!(
            (p[n], fnn[n], ft[n]),
            sentinel,
            "{label}: wrote past the end"
        );
        assert_eq!(fp[n], sentinel.0, "{label}: wrote past the end");
    }
}

/// What the CPU reports, independently of `KernelFamily`: the families that must be
/// checked.
fn families_the_cpu_has() -> Vec<KernelFamily> {
    let mut expected = vec![KernelFamily::Scalar];
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
        if avx2 {
            expected.push(KernelFamily::Avx2);
        }
        if avx2
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512bw")
            && std::is_x86_feature_detected!("avx512dq")
        {
            expected.push(KernelFamily::Avx512);
        }
    }
    expected
}

#[test]
fn every_family_the_cpu_has_matches_the_reference() {
    let mut checked = Vec::new();
    for family in KernelFamily::supported() {
        check_family::<1>(family);
        check_family::<2>(family);
        check_family::<3>(family);
        check_family::<4>(family);
        check_family::<8>(family);
        checked.push(family);
    }
    let skipped: Vec<_> = KernelFamily::ALL
        .iter()
        .filter(|f| !checked.contains(f))
        .map(|f| format!("{f} (this CPU lacks {})", f.features()))
        .collect();
    println!(
        "skinning families checked: {}; not checked: {}",
        checked
            .iter()
            .map(|f| f.name())
            .collect::<Vec<_>>()
            .join(", "),
        if skipped.is_empty() {
            "none".to_owned()
        } else {
            skipped.join(", ")
        }
    );
    assert_eq!(
        checked,
        families_the_cpu_has(),
        "families checked vs the CPU's"
    );
}

/// Forced scalar is the plain formula, bit for bit: the override reaches the kernel.
#[test]
fn forced_scalar_is_the_plain_formula() {
    let mut s = 7u64;
    let mats = matrices(&mut s);
    let m = mesh::<4>(&mut s, 40);
    let (p, _, _) = KernelFamily::Scalar
        .force_on_this_thread(|| run(&mats, &m, true))
        .expect("scalar runs anywhere");
    for (v, (((got, pos), j), w)) in p
        .iter()
        .zip(&m.positions)
        .zip(&m.joints)
        .zip(&m.weights)
        .enumerate()
    {
        let mut acc = Vec4::ZERO;
        for k in 0..4 {
            acc += (mats[usize::from(j[k])] * pos.extend(1.0)) * w[k];
        }
        assert_eq!(*got, acc.truncate(), "vertex {v}");
    }
}

/// The child half of `the_variable_forces_a_family`: prints the active family when the
/// parent asks for it, and does nothing in a plain test run.
#[test]
fn report_active_family() {
    if std::env::var_os("PUPPETRY_SIMD_TEST_CHILD").is_some() {
        println!("active family: {}", KernelFamily::active());
    }
}

#[test]
fn the_variable_forces_a_family() {
    let best = KernelFamily::detected();
    let exe = std::env::current_exe().expect("the test binary's path");
    for (value, asked) in [
        ("scalar", Some(KernelFamily::Scalar)),
        ("avx2", Some(KernelFamily::Avx2)),
        ("AVX512", Some(KernelFamily::Avx512)),
        ("", None),
        ("avx3", None),
    ] {
        let out = std::process::Command::new(&exe)
            .args([
                "--exact",
                "report_active_family",
                "--nocapture",
                "--test-threads=1",
            ])
            .env("PUPPETRY_SIMD", value)
            .env("PUPPETRY_SIMD_TEST_CHILD", "1")
            .output()
            .expect("the test binary runs");
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let want = asked.map_or(best, |a| a.min(best));
        assert!(
            stdout.contains(&format!("active family: {want}\n")),
            "PUPPETRY_SIMD={value:?}: expected {want}; stdout {stdout}; stderr {stderr}"
        );
        // A note on stderr exactly when the family asked for is not the one running.
        let noted = stderr.contains("puppetry: PUPPETRY_SIMD");
        let expect_note = !value.is_empty() && asked != Some(want);
        assert_eq!(
            noted, expect_note,
            "PUPPETRY_SIMD={value:?}: stderr {stderr}"
        );
    }
}
