//! The fixed-width kernels against the reference [`skin`], in the family the dispatcher
//! picks and (where a test says so) in every family the CPU has; the integration test
//! `tests/skinning_families.rs` sweeps every family over more cases.

use super::*;
use glam::Quat;

fn rng(state: &mut u64) -> f32 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 40) as f32) / ((1u64 << 24) as f32)
}

/// Random affine matrices: rotations, translations, non-uniform scales, some mirrored.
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

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// Unit normals and tangents (bitangent sign `w`) for `n` vertices.
fn frames(s: &mut u64, n: usize, w: f32) -> (Vec<Vec3>, Vec<Vec4>) {
    let normals: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng(s) - 0.5, rng(s) - 0.5, rng(s) - 0.5).normalize())
        .collect();
    let tangents = normals
        .iter()
        .map(|n| n.any_orthonormal_vector().extend(w))
        .collect();
    (normals, tangents)
}

/// Matrices, joints, weights and positions: what every skinning call reads.
type Inputs<'a, const K: usize> = (&'a [Mat4], &'a [[u16; K]], &'a [[f32; K]], &'a [Vec3]);

/// `skin_fixed` with normals and tangents, its inputs and outputs grouped.
fn skin_pnt<const K: usize>(
    (mats, joints, weights, positions): Inputs<'_, K>,
    (normals, tangents): (&[Vec3], &[Vec4]),
    (p, n, t): (&mut [Vec3], &mut [Vec3], &mut [Vec4]),
) {
    skin_fixed::<K>(
        mats,
        joints,
        weights,
        positions,
        Some(normals),
        Some(tangents),
        p,
        Some(n),
        Some(t),
    );
}

/// Skinned positions, normals and tangents against the reference's: positions to
/// 2e-5, normals to 1e-3 where the reference normal is well conditioned (blends of
/// mirrored and plain matrices can be near-singular), tangents to 1e-4 with sign `w`.
fn assert_frames(
    label: &str,
    got: (&[Vec3], &[Vec3], &[Vec4]),
    want: (&[Vec3], &[Vec3], &[Vec4]),
    w: f32,
) {
    for v in 0..want.0.len() {
        assert!(close(got.0[v], want.0[v], 2e-5), "{label} position {v}");
        if want.1[v].length() > 0.5 {
            assert!(
                close(got.1[v], want.1[v], 1e-3),
                "{label} normal {v}: {} vs {}",
                got.1[v],
                want.1[v]
            );
        }
        assert!(
            close(got.2[v].truncate(), want.2[v].truncate(), 1e-4),
            "{label} tangent {v}"
        );
        assert_eq!(got.2[v].w, w, "{label} tangent sign {v}");
    }
}

/// The reference [`skin`] of `K`-influence vertices: positions, normals, tangents.
fn reference<const K: usize>(
    mats: &[Mat4],
    joints: &[[u16; K]],
    weights: &[[f32; K]],
    positions: &[Vec3],
    normals: &[Vec3],
    tangents: &[Vec4],
) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec4>) {
    let n = positions.len();
    let influences = Influences {
        per_vertex: K,
        joints: joints.iter().flatten().copied().collect(),
        weights: weights.iter().flatten().copied().collect(),
    };
    let (mut rp, mut rn, mut rt) = (
        vec![Vec3::ZERO; n],
        vec![Vec3::ZERO; n],
        vec![Vec4::ZERO; n],
    );
    skin(
        mats,
        &influences,
        positions,
        Some(normals),
        Some(tangents),
        &mut rp,
        Some(&mut rn),
        Some(&mut rt),
    );
    (rp, rn, rt)
}

/// `n` random vertices with `K` influences over 16 matrices.
fn vertices<const K: usize>(s: &mut u64, n: usize) -> (Vec<[u16; K]>, Vec<[f32; K]>, Vec<Vec3>) {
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
    (joints, weights, positions)
}

/// Positions-only skinning against the reference for every vertex count from 0 to
/// 13 and a longer run, so that blocks of four and every tail length are covered.
fn positions_match_for<const K: usize>() {
    let mut s = 17u64 + K as u64;
    let mats = matrices(&mut s);
    for n in (0..14).chain([203]) {
        let (joints, weights, positions) = vertices::<K>(&mut s, n);
        let (normals, tangents) = frames(&mut s, n, 1.0);
        let (rp, _, _) = reference(&mats, &joints, &weights, &positions, &normals, &tangents);
        // A trailing vertex the kernel must not touch.
        let mut p = vec![Vec3::splat(7.0); n + 1];
        skin_positions_fixed::<K>(&mats, &joints, &weights, &positions, &mut p[..n]);
        for v in 0..n {
            assert!(
                close(p[v], rp[v], 2e-5),
                "K={K} n={n} vertex {v}: {} vs {}",
                p[v],
                rp[v]
            );
        }
        assert_eq!(p[n], Vec3::splat(7.0), "K={K} n={n}: wrote past the output");
    }
}

#[test]
fn positions_match_the_reference_for_every_tail() {
    positions_match_for::<1>();
    positions_match_for::<2>();
    positions_match_for::<3>();
    positions_match_for::<4>();
    positions_match_for::<8>();
    positions_match_for::<9>();
}

/// Positions, normals and tangents against the reference for every vertex count up to
/// 40 (blocks of 16, of 8 and single vertices in every mix) and K = 1, 2, 4.
fn frames_match_for<const K: usize>() {
    let mut s = 29u64 + K as u64;
    let mats = matrices(&mut s);
    for n in 0..41 {
        let (joints, weights, positions) = vertices::<K>(&mut s, n);
        let (normals, tangents) = frames(&mut s, n, -1.0);
        let (rp, rn, rt) = reference(&mats, &joints, &weights, &positions, &normals, &tangents);
        let (mut p, mut nn, mut t) = (
            vec![Vec3::ZERO; n],
            vec![Vec3::ZERO; n],
            vec![Vec4::ZERO; n],
        );
        skin_pnt::<K>(
            (&mats, &joints, &weights, &positions),
            (&normals, &tangents),
            (&mut p, &mut nn, &mut t),
        );
        assert_frames(
            &format!("K={K} n={n}"),
            (&p, &nn, &t),
            (&rp, &rn, &rt),
            -1.0,
        );
    }
}

#[test]
fn vanishing_normals_and_tangents_come_out_zero() {
    let mut s = 41u64;
    let mats = matrices(&mut s);
    // 19 vertices: a block of 16 and a tail, every normal and tangent zero or NaN.
    let (joints, weights, positions) = vertices::<4>(&mut s, 19);
    let normals: Vec<Vec3> = (0..19)
        .map(|v| if v % 2 == 0 { Vec3::ZERO } else { Vec3::NAN })
        .collect();
    let tangents = vec![Vec4::new(0.0, 0.0, 0.0, 1.0); 19];
    let (mut p, mut n, mut t) = (
        vec![Vec3::ONE; 19],
        vec![Vec3::ONE; 19],
        vec![Vec4::ONE; 19],
    );
    skin_pnt::<4>(
        (&mats, &joints, &weights, &positions),
        (&normals, &tangents),
        (&mut p, &mut n, &mut t),
    );
    assert!(n.iter().all(|&x| x == Vec3::ZERO), "{n:?}");
    assert!(
        t.iter().all(|&x| x == Vec4::new(0.0, 0.0, 0.0, 1.0)),
        "{t:?}"
    );
}

#[test]
fn frames_match_the_reference_for_every_tail() {
    frames_match_for::<1>();
    frames_match_for::<2>();
    frames_match_for::<4>();
}

#[test]
fn a_joint_index_out_of_range_panics_in_a_block_and_in_the_tail() {
    let mut s = 5u64;
    let mats = matrices(&mut s);
    for bad in [2, 9] {
        let (mut joints, weights, positions) = vertices::<4>(&mut s, 10);
        joints[bad][3] = 16;
        let mut p = vec![Vec3::ZERO; 10];
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            skin_positions_fixed::<4>(&mats, &joints, &weights, &positions, &mut p);
        }));
        assert!(
            r.is_err(),
            "index 16 of 16 matrices at vertex {bad} was accepted"
        );
    }
    // The frames kernels: in a block of 16, a block of 8 and the single tail.
    for bad in [5, 20, 38] {
        let (mut joints, weights, positions) = vertices::<4>(&mut s, 40);
        let (normals, tangents) = frames(&mut s, 40, 1.0);
        joints[bad][1] = 16;
        let (mut p, mut n, mut t) = (
            vec![Vec3::ZERO; 40],
            vec![Vec3::ZERO; 40],
            vec![Vec4::ZERO; 40],
        );
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            skin_pnt::<4>(
                (&mats, &joints, &weights, &positions),
                (&normals, &tangents),
                (&mut p, &mut n, &mut t),
            );
        }));
        assert!(
            r.is_err(),
            "frames: index 16 of 16 matrices at vertex {bad} was accepted"
        );
    }
}

#[test]
fn misaligned_palettes_give_the_same_positions() {
    let mut s = 9u64;
    let mats = matrices(&mut s);
    let (joints, weights, positions) = vertices::<4>(&mut s, 64);
    let mut aligned = vec![Vec3::ZERO; 64];
    skin_positions_fixed::<4>(&mats, &joints, &weights, &positions, &mut aligned);
    // The same palette at every 16-byte offset of a cache line: columns in a
    // `Vec4` buffer (16-byte aligned, like `Mat4`), viewed as matrices from column
    // `start`.
    for shift in 0..4 {
        let mut storage = vec![Vec4::ZERO; 4 * (mats.len() + 1)];
        let start = (0..4)
            .find(|&i| (storage[i..].as_ptr() as usize / 16) % 4 == shift)
            .expect("one of four consecutive columns starts at each offset");
        for (i, m) in mats.iter().enumerate() {
            storage[start + 4 * i..start + 4 * i + 4]
                .copy_from_slice(&[m.x_axis, m.y_axis, m.z_axis, m.w_axis]);
        }
        // SAFETY: `Mat4` is four `Vec4` columns with `Vec4`'s alignment; the view
        // covers `4 · mats.len()` columns inside `storage`.
        let view: &[Mat4] = unsafe {
            std::slice::from_raw_parts(storage[start..].as_ptr().cast::<Mat4>(), mats.len())
        };
        assert_eq!(view, &mats[..]);
        let mut p = vec![Vec3::ZERO; 64];
        skin_positions_fixed::<4>(view, &joints, &weights, &positions, &mut p);
        assert_eq!(p, aligned, "palette at 16-byte offset {shift}");
    }
}

#[test]
fn fixed_paths_match_the_reference_skin() {
    let mut s = 3u64;
    let mats = matrices(&mut s);
    let n = 500;
    let mut joints = Vec::new();
    let mut weights = Vec::new();
    for _ in 0..n {
        let j = [0; 4].map(|_| (rng(&mut s) * 15.99) as u16);
        let w = [rng(&mut s), rng(&mut s), rng(&mut s), rng(&mut s)];
        let sum: f32 = w.iter().sum();
        joints.push(j);
        weights.push(w.map(|x| x / sum));
    }
    let positions: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)))
        .collect();
    let (normals, tangents) = frames(&mut s, n, -1.0);
    let (rp, rn, rt) = reference(&mats, &joints, &weights, &positions, &normals, &tangents);

    let mut p = vec![Vec3::ZERO; n];
    skin_positions_fixed::<4>(&mats, &joints, &weights, &positions, &mut p);
    let (mut fp, mut fn_, mut ft) = (
        vec![Vec3::ZERO; n],
        vec![Vec3::ZERO; n],
        vec![Vec4::ZERO; n],
    );
    skin_pnt::<4>(
        (&mats, &joints, &weights, &positions),
        (&normals, &tangents),
        (&mut fp, &mut fn_, &mut ft),
    );
    for v in 0..n {
        assert!(
            close(p[v], rp[v], 2e-5),
            "position {v}: {} vs {}",
            p[v],
            rp[v]
        );
    }
    assert_frames("K=4", (&fp, &fn_, &ft), (&rp, &rn, &rt), -1.0);
    // Each family on its own (the dispatcher picks only one of them).
    for family in KernelFamily::supported() {
        let (mut q, mut p2, mut n2, mut t2) = (
            vec![Vec3::ZERO; n],
            vec![Vec3::ZERO; n],
            vec![Vec3::ZERO; n],
            vec![Vec4::ZERO; n],
        );
        family
            .force_on_this_thread(|| {
                skin_positions_fixed::<4>(&mats, &joints, &weights, &positions, &mut q);
                skin_pnt::<4>(
                    (&mats, &joints, &weights, &positions),
                    (&normals, &tangents),
                    (&mut p2, &mut n2, &mut t2),
                );
            })
            .expect("a supported family");
        for v in 0..n {
            assert!(close(q[v], rp[v], 2e-5), "{family} position {v}");
        }
        assert_frames(family.name(), (&p2, &n2, &t2), (&rp, &rn, &rt), -1.0);
    }
    let mut q = vec![Vec3::ZERO; n];
    for v in 0..n {
        let mut acc = Vec4::ZERO;
        for k in 0..4 {
            acc += (mats[joints[v][k] as usize] * positions[v].extend(1.0)) * weights[v][k];
        }
        q[v] = acc.truncate();
    }
    for v in 0..n {
        assert!(close(q[v], p[v], 2e-5), "portable position {v}");
    }
    // One influence: exactly that matrix.
    let j1: Vec<[u16; 1]> = joints.iter().map(|j| [j[0]]).collect();
    let w1 = vec![[1.0f32]; n];
    skin_positions_fixed::<1>(&mats, &j1, &w1, &positions, &mut p);
    for v in 0..n {
        let want = mats[j1[v][0] as usize].transform_point3(positions[v]);
        assert!(close(p[v], want, 1e-5));
    }
    // Positions only through skin_fixed.
    skin_fixed::<1>(&mats, &j1, &w1, &positions, None, None, &mut fp, None, None);
    for v in 0..n {
        assert!(close(fp[v], p[v], 1e-5));
    }
}

#[test]
fn two_influences_with_normals_and_tangents_match_the_reference() {
    // 509 vertices: blocks of 8 and a tail; outputs longer than the inputs keep
    // what lies past the last vertex.
    let mut s = 17u64;
    let mats = matrices(&mut s);
    let n = 509;
    let joints: Vec<[u16; 2]> = (0..n)
        .map(|_| [0; 2].map(|_| (rng(&mut s) * 15.99) as u16))
        .collect();
    let weights: Vec<[f32; 2]> = (0..n)
        .map(|_| {
            let a = 0.05 + 0.9 * rng(&mut s);
            [a, 1.0 - a]
        })
        .collect();
    let positions: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng(&mut s), rng(&mut s), rng(&mut s)) * 2.0 - 1.0)
        .collect();
    let (normals, tangents) = frames(&mut s, n, 1.0);
    let (rp, rn, rt) = reference(&mats, &joints, &weights, &positions, &normals, &tangents);
    let sentinel = Vec3::splat(9.0);
    let (mut p, mut nn, mut t) = (
        vec![sentinel; n + 1],
        vec![sentinel; n + 1],
        vec![Vec4::splat(9.0); n + 1],
    );
    skin_pnt::<2>(
        (&mats, &joints, &weights, &positions),
        (&normals, &tangents),
        (&mut p, &mut nn, &mut t),
    );
    for v in 0..n {
        assert!(
            close(p[v], rp[v], 2e-5),
            "position {v}: {} vs {}",
            p[v],
            rp[v]
        );
        if rn[v].length() > 0.5 {
            assert!(
                close(nn[v], rn[v], 1e-3),
                "normal {v}: {} vs {}",
                nn[v],
                rn[v]
            );
        }
        assert!(
            close(t[v].truncate(), rt[v].truncate(), 1e-4),
            "tangent {v}"
        );
        assert_eq!(t[v].w, 1.0);
    }
    assert_eq!((p[n], nn[n], t[n]), (sentinel, sentinel, Vec4::splat(9.0)));
}

#[test]
fn mirrored_matrix_keeps_normals_outward() {
    let m = Mat4::from_scale(Vec3::new(-1.0, 2.0, 1.0));
    let n = [Vec3::X];
    let mut out_p = [Vec3::ZERO];
    let mut out_n = [Vec3::ZERO];
    skin_fixed::<1>(
        &[m],
        &[[0]],
        &[[1.0]],
        &[Vec3::X],
        Some(&n),
        None,
        &mut out_p,
        Some(&mut out_n),
        None,
    );
    assert_eq!(out_p[0], Vec3::new(-1.0, 0.0, 0.0));
    // Inverse-transpose of diag(−1, 2, 1) maps x to −x.
    assert!(
        close(out_n[0], Vec3::new(-1.0, 0.0, 0.0), 1e-6),
        "{}",
        out_n[0]
    );
    let n = [Vec3::new(0.0, 1.0, 1.0).normalize()];
    skin_fixed::<1>(
        &[m],
        &[[0]],
        &[[1.0]],
        &[Vec3::X],
        Some(&n),
        None,
        &mut out_p,
        Some(&mut out_n),
        None,
    );
    // M⁻ᵀ (0, 1, 1) = (0, 0.5, 1), normalised.
    assert!(
        close(out_n[0], Vec3::new(0.0, 0.5, 1.0).normalize(), 1e-6),
        "{}",
        out_n[0]
    );
}

#[test]
fn no_matrices_and_no_vertices_is_a_no_op_and_no_matrices_with_vertices_panics() {
    for family in KernelFamily::supported() {
        family
            .force_on_this_thread(|| {
                skin_positions_fixed::<4>(&[], &[], &[], &[], &mut []);
                skin_fixed::<4>(&[], &[], &[], &[], None, None, &mut [], None, None);
                for n in [3, 8, 19] {
                    let r = std::panic::catch_unwind(|| {
                        let mut out = vec![Vec3::ZERO; n];
                        skin_fixed::<4>(
                            &[],
                            &vec![[0; 4]; n],
                            &vec![[0.25; 4]; n],
                            &vec![Vec3::ONE; n],
                            None,
                            None,
                            &mut out,
                            None,
                            None,
                        );
                    });
                    assert!(
                        r.is_err(),
                        "{family}: {n} vertices skinned with no matrices"
                    );
                }
            })
            .expect("a supported family");
    }
}
