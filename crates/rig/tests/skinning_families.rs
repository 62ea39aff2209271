//! Every kernel family this CPU has, forced one by one, against the reference `skin`:
//! positions, normals and tangents for K = 1, 2, 3, 4, 8 influences and every vertex count
//! that mixes whole blocks (of 8 and of 16) with tails. The dual-quaternion kernels the
//! same way against the scalar family's (antipodal joints, zero weights, weights that do
//! not sum to 1, joints outside the skin), and with one influence against linear `skin`. Prints which families it
//! checked, and fails where the CPU has AVX2 or AVX-512 and that family was not checked,
//! so that no family is ever passed by checking nothing. `PUPPETRY_SIMD` is tested in a
//! child process (the variable is read once per process).

use puppetry_rig::glam::{Mat4, Quat, Vec3, Vec4};
use puppetry_rig::skinning::{
    Influences, JointDq, KernelFamily, joint_dual_quaternions, skin, skin_dual_quaternion,
    skin_dual_quaternion_fixed, skin_fixed, skin_positions_fixed,
};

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

/// The dual-quaternion palette: the splits of `mats`, then the same splits negated (joint
/// `j + mats.len()` is joint `j`'s motion from the other hemisphere).
fn dq_palette(mats: &[Mat4]) -> Vec<JointDq> {
    let mut dqs = vec![JointDq::IDENTITY; mats.len()];
    joint_dual_quaternions(mats, &mut dqs);
    let negated: Vec<JointDq> = dqs
        .iter()
        .map(|d| JointDq {
            real: -d.real,
            dual: -d.dual,
            scale: d.scale,
        })
        .collect();
    dqs.extend(negated);
    dqs
}

/// Positions, normals and tangents of `skin_dual_quaternion_fixed` on the family in force,
/// each output one longer than the mesh (a sentinel the kernel must not touch).
fn run_dq<const K: usize>(
    dqs: &[JointDq],
    joints: &[[u16; K]],
    m: &Mesh<K>,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec4>) {
    let n = m.positions.len();
    let (mut p, mut nn, mut t) = (
        vec![Vec3::splat(7.0); n + 1],
        vec![Vec3::splat(7.0); n + 1],
        vec![Vec4::splat(7.0); n + 1],
    );
    skin_dual_quaternion_fixed::<K>(
        dqs,
        joints,
        &m.weights,
        &m.positions,
        Some(&m.normals),
        Some(&m.tangents),
        &mut p[..n],
        Some(&mut nn[..n]),
        Some(&mut t[..n]),
    );
    (p, nn, t)
}

/// Largest differences seen (positions relative to max(1, |reference|); normals and
/// tangents absolute, on unit vectors), printed with `--nocapture`.
#[derive(Default, Debug)]
struct Worst {
    position: f32,
    normal: f32,
    tangent: f32,
}

/// `got` against `want` vertex by vertex: positions to `tol` relative to max(1, |want|),
/// normals and tangents to `tol` (the tangent's sign exactly); nothing written past the
/// last vertex.
fn compare(
    label: &str,
    got: &(Vec<Vec3>, Vec<Vec3>, Vec<Vec4>),
    want: &(Vec<Vec3>, Vec<Vec3>, Vec<Vec4>),
    tol: f32,
    worst: &mut Worst,
) {
    let n = want.0.len() - 1;
    for v in 0..n {
        let d = diff3(got.0[v], want.0[v]) / want.0[v].abs().max_element().max(1.0);
        worst.position = worst.position.max(d);
        assert!(
            d <= tol,
            "{label} position {v}: {} vs {} ({d})",
            got.0[v],
            want.0[v]
        );
        let d = diff3(got.1[v], want.1[v]);
        worst.normal = worst.normal.max(d);
        assert!(
            d <= tol,
            "{label} normal {v}: {} vs {} ({d})",
            got.1[v],
            want.1[v]
        );
        let d = diff3(got.2[v].truncate(), want.2[v].truncate());
        worst.tangent = worst.tangent.max(d);
        assert!(
            d <= tol,
            "{label} tangent {v}: {} vs {} ({d})",
            got.2[v],
            want.2[v]
        );
        assert_eq!(got.2[v].w, want.2[v].w, "{label} tangent sign {v}");
    }
    assert_eq!(
        (got.0[n], got.1[n], got.2[n]),
        (Vec3::splat(7.0), Vec3::splat(7.0), Vec4::splat(7.0)),
        "{label}: wrote past the end"
    );
}

/// Rigid joints with uniform scale (so that every blend of their scale parts is well
/// conditioned, and normals can be held as tightly as positions).
fn rigid_matrices(s: &mut u64) -> Vec<Mat4> {
    (0..16)
        .map(|_| {
            let axis = Vec3::new(rng(s) - 0.5, rng(s) - 0.5, rng(s) - 0.5).normalize();
            Mat4::from_scale_rotation_translation(
                Vec3::splat(0.5 + rng(s)),
                Quat::from_axis_angle(axis, rng(s) * 6.0),
                Vec3::new(rng(s), rng(s), rng(s)) * 4.0 - 2.0,
            )
        })
        .collect()
}

/// One family's dual-quaternion kernel against the scalar family's, `K` influences, every
/// vertex count in 0..50 and 203, on the 32-joint palette of [`dq_palette`]: every fifth
/// vertex with its first weight zero (the pivot is a later influence), every seventh with
/// its last weight zero (weights no longer summing to 1), every thirteenth with all
/// weights zero (kept), and, for n = 203, vertex 100 with a joint outside the skin (kept)
/// and vertex 150 with one outside the skin at weight zero (used). Then the same meshes
/// with every joint `j + 16` replaced by `j`: antipodal joints give the same result.
fn check_family_dq<const K: usize>(family: KernelFamily, rigid: bool) -> Worst {
    let tol = 1e-5;
    let mut s = 301 + K as u64 + u64::from(rigid);
    let mats = if rigid {
        rigid_matrices(&mut s)
    } else {
        matrices(&mut s)
    };
    let dqs = dq_palette(&mats);
    let mut worst = Worst::default();
    for n in (0..50).chain([203]) {
        let mut m = mesh::<K>(&mut s, n);
        for (v, (j, w)) in m.joints.iter_mut().zip(&mut m.weights).enumerate() {
            // Joints 0..32: the 16 splits and their negations.
            for (k, j) in j.iter_mut().enumerate() {
                *j += 16 * ((v + k) % 2) as u16;
            }
            if v % 5 == 1 {
                w[0] = 0.0;
            }
            if v % 7 == 3 {
                w[K - 1] = 0.0;
            }
            if v % 13 == 6 {
                *w = [0.0; K];
            }
            if n == 203 && v == 100 {
                j[K - 1] = 32;
                w[K - 1] = 0.5;
            }
            if n == 203 && v == 150 {
                j[K - 1] = 40;
                w[K - 1] = 0.0;
            }
        }
        let label = format!("{family} K={K} n={n} rigid={rigid}");
        let reference = KernelFamily::Scalar
            .force_on_this_thread(|| run_dq(&dqs, &m.joints, &m))
            .expect("scalar runs anywhere");
        let got = family
            .force_on_this_thread(|| run_dq(&dqs, &m.joints, &m))
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        compare(&label, &got, &reference, tol, &mut worst);
        for v in 0..n {
            let kept = m.weights[v].iter().all(|&w| w == 0.0) || (n == 203 && v == 100);
            if kept {
                assert_eq!(
                    (got.0[v], got.1[v], got.2[v]),
                    (m.positions[v], m.normals[v], m.tangents[v]),
                    "{label} vertex {v} keeps its input"
                );
            }
        }
        // Antipodality: the negated joints are the same motions.
        let plain: Vec<[u16; K]> = m
            .joints
            .iter()
            .map(|j| j.map(|j| if j < 32 { j % 16 } else { j }))
            .collect();
        let unflipped = family
            .force_on_this_thread(|| run_dq(&dqs, &plain, &m))
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        compare(
            &format!("{label} antipodal"),
            &got,
            &unflipped,
            tol,
            &mut worst,
        );
    }
    worst
}

/// One influence per vertex: dual quaternions move a vertex exactly as its joint matrix
/// does, so they agree with linear `skin` (to the polar split's rounding).
fn check_single_influence_is_linear(family: KernelFamily) {
    let mut s = 77;
    let mats = matrices(&mut s);
    let dqs = dq_palette(&mats);
    let m = mesh::<1>(&mut s, 203);
    let linear = reference(&mats, &m);
    let got = family
        .force_on_this_thread(|| run_dq(&dqs, &m.joints, &m))
        .unwrap_or_else(|e| panic!("{family}: {e}"));
    let linear = (
        [&linear.0[..], &[Vec3::splat(7.0)]].concat(),
        [&linear.1[..], &[Vec3::splat(7.0)]].concat(),
        [&linear.2[..], &[Vec4::splat(7.0)]].concat(),
    );
    compare(
        &format!("{family} one influence vs linear"),
        &got,
        &linear,
        1e-5,
        &mut Worst::default(),
    );
}

#[test]
fn every_family_the_cpu_has_matches_the_scalar_dual_quaternion_kernel() {
    let mut checked = Vec::new();
    for family in KernelFamily::supported() {
        // 1e-5 (positions relative to max(1, |p|), unit normals and tangents absolute):
        // the vector kernel makes the scalar one's sums in the same order, with fused
        // multiply-adds and a Newton-refined reciprocal square root for normals and
        // tangents, a few ulps apart; the worst seen on AVX2 is about 7e-7 (printed).
        // Rigid joints with uniform scale, then non-uniform scale with mirroring.
        let worst = [
            check_family_dq::<1>(family, true),
            check_family_dq::<2>(family, true),
            check_family_dq::<3>(family, true),
            check_family_dq::<4>(family, true),
            check_family_dq::<8>(family, true),
            check_family_dq::<4>(family, false),
            check_family_dq::<8>(family, false),
        ];
        println!("dual-quaternion {family}: worst differences {worst:?}");
        // The vector kernel really ran: it rounds differently from the scalar one (fused
        // multiply-adds), so somewhere in these meshes its results are not the same bits.
        if family >= KernelFamily::Avx2 {
            assert!(
                worst.iter().any(|w| w.position > 0.0 && w.normal > 0.0),
                "{family}: bit-identical to the scalar kernel, so the vector kernel did not run"
            );
        }
        check_single_influence_is_linear(family);
        checked.push(family);
    }
    assert_eq!(
        checked,
        families_the_cpu_has(),
        "families checked vs the CPU's"
    );
}

/// `skin_dual_quaternion` with 4 slots per vertex (the layout glTF data has) takes the
/// same kernels as the fixed-width call, on every family.
#[test]
fn the_general_dual_quaternion_call_is_the_fixed_one_on_every_family() {
    let mut s = 5;
    let mats = matrices(&mut s);
    let dqs = dq_palette(&mats);
    let m = mesh::<4>(&mut s, 203);
    let influences = Influences {
        per_vertex: 4,
        joints: m.joints.iter().flatten().copied().collect(),
        weights: m.weights.iter().flatten().copied().collect(),
    };
    for family in KernelFamily::supported() {
        let (fixed, general) = family
            .force_on_this_thread(|| {
                let fixed = run_dq(&dqs, &m.joints, &m);
                let n = m.positions.len();
                let (mut p, mut nn, mut t) = (
                    vec![Vec3::splat(7.0); n + 1],
                    vec![Vec3::splat(7.0); n + 1],
                    vec![Vec4::splat(7.0); n + 1],
                );
                skin_dual_quaternion(
                    &dqs,
                    &influences,
                    &m.positions,
                    Some(&m.normals),
                    Some(&m.tangents),
                    &mut p[..n],
                    Some(&mut nn[..n]),
                    Some(&mut t[..n]),
                );
                (fixed, (p, nn, t))
            })
            .unwrap_or_else(|e| panic!("{family}: {e}"));
        assert_eq!(fixed, general, "{family}");
    }
}
