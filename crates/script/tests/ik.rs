//! IK through the script API on a small skeleton: reaching, weights, solvers, limits.

mod common;

use common::{assert_vec3_near, character};
use glam::Vec3;
use puppetry_rig::JointIndex;

#[test]
fn every_solver_reaches_a_moving_target() {
    for solver in ["two-bone", "ccd", "fabrik", "jt", "pinv", "dls", "sdls"] {
        let src = format!(
            r#"
            fn setup() {{ chain("arm", "A", "C"); solver("arm", "{solver}"); ik_iterations("arm", 500); ik_tolerance("arm", 1e-5); }}
            fn frame(t) {{ target("arm", vec3(0.8 + 0.3 * cos(t), 2.0 + 0.3 * sin(t), 0.2)); }}
            "#
        );
        let mut c = character(&src).unwrap();
        for k in 0..8 {
            let t = k as f32 * 0.8;
            let f = c.evaluate(t).unwrap();
            let chain = f.chain("arm").unwrap();
            let want = Vec3::new(0.8 + 0.3 * t.cos(), 2.0 + 0.3 * t.sin(), 0.2);
            let err = chain.effector_error.unwrap();
            // The Jacobian transpose converges slowly; the others reach within 1e-4.
            let tol = if solver == "jt" { 1e-3 } else { 1e-4 };
            assert!(err < tol, "{solver} t {t}: error {err}");
            assert_vec3_near(f.joint_position(JointIndex(3)), want, tol);
            assert!(chain.report.as_ref().unwrap().position_error < tol);
        }
    }
}

#[test]
fn ik_weight_blends_fk_and_ik() {
    let src = r#"
        fn setup() { chain("arm", "A", "C"); }
        fn frame(t) { target("arm", vec3(-1.0, 1.5, 0.0)); ik_weight("arm", t); }
    "#;
    let mut c = character(src).unwrap();
    let rest_c = Vec3::new(1.0, 2.0, 0.0);
    let f0 = c.evaluate(0.0).unwrap();
    assert!(f0.chain("arm").unwrap().report.is_none());
    assert_eq!(f0.joint_position(JointIndex(3)), rest_c);
    let f1 = c.evaluate(1.0).unwrap();
    assert!(f1.chain("arm").unwrap().effector_error.unwrap() < 1e-4);
    let half = c.evaluate(0.5).unwrap();
    let p = half.joint_position(JointIndex(3));
    // In between the effector lies off both ends.
    assert!(
        p.distance(rest_c) > 0.1 && p.distance(Vec3::new(-1.0, 1.5, 0.0)) > 0.1,
        "{p}"
    );
    // Weight above 1 clamps to 1.
    let f2 = c.evaluate(2.0).unwrap();
    assert_eq!(f2.chain("arm").unwrap().weight, 1.0);
}

#[test]
fn script_limits_bound_the_solution() {
    // B may only bend about +Z between -150° and 0°: the arm must reach (0.5, 2.5, 0) with an
    // elbow-right bend, and never leave the range.
    let src = r#"
        fn setup() {
            chain("arm", "A", "C");
            solver("arm", "fabrik");
            ik_iterations("arm", 200);
            limit("B", #{ kind: "hinge", axis: vec3(0, 0, 1), min: -150.0, max: 0.0 });
        }
        fn frame(t) { target("arm", vec3(0.3 + 0.1 * t, 2.4, 0.0)); }
    "#;
    let mut c = character(src).unwrap();
    for t in [0.0f32, 1.0, 2.0] {
        let f = c.evaluate(t).unwrap();
        let q = f.pose.local[2].rotation;
        let (axis, angle) = q.to_axis_angle();
        let signed = if axis.z < 0.0 { -angle } else { angle };
        let signed = if signed > std::f32::consts::PI {
            signed - std::f32::consts::TAU
        } else {
            signed
        };
        assert!(
            signed <= 1e-4 && signed >= (-150f32).to_radians() - 1e-4,
            "t {t}: B at {}°",
            signed.to_degrees()
        );
        assert!(
            axis.cross(Vec3::Z).length() < 1e-3 || angle < 1e-4,
            "{axis}"
        );
    }
}

#[test]
fn two_bone_refuses_longer_chains_at_the_call() {
    let e = character(r#"fn setup() { chain("leg", "Root", "C"); solver("leg", "two-bone"); }"#)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("test.rhai:1:"), "{e}");
    assert!(e.contains("two-bone needs a chain of 3 joints"), "{e}");
}

#[test]
fn orientation_targets_turn_the_effector() {
    let src = r#"
        fn setup() { chain("arm", "Root", "C"); solver("arm", "dls"); ik_iterations("arm", 300); }
        fn frame(t) {
            target("arm", vec3(0.5, 2.0, 0.5));
            target_rotation("arm", quat_axis_angle(vec3(0, 1, 0), 30));
        }
    "#;
    let mut c = character(src).unwrap();
    let f = c.evaluate(0.0).unwrap();
    let report = f.chain("arm").unwrap().report.clone().unwrap();
    assert!(report.position_error < 1e-3, "{report:?}");
    assert!(report.orientation_error.unwrap() < 1e-2, "{report:?}");
}

#[test]
fn ik_iterations_and_tolerance_reach_the_solver() {
    // An unreachable target (the chain is 2.4 m long): the solver runs its whole budget.
    let src = r#"
        fn setup() { chain("arm", "A", "C"); solver("arm", "ccd"); ik_iterations("arm", 7); }
        fn frame(t) { target("arm", vec3(5.0, 5.0, 0.0)); }
    "#;
    let mut c = character(src).unwrap();
    let report = c
        .evaluate(0.0)
        .unwrap()
        .chain("arm")
        .unwrap()
        .report
        .clone()
        .unwrap();
    assert!(!report.reached);
    assert!(report.iterations <= 7, "{report:?}");

    // A loose tolerance is reached where the default (1e-4 m) is not: one iteration of
    // CCD leaves the effector centimetres away.
    let src = |tolerance: &str| {
        format!(
            r#"
            fn setup() {{ chain("arm", "A", "C"); solver("arm", "ccd"); ik_iterations("arm", 1); {tolerance} }}
            fn frame(t) {{ target("arm", vec3(0.5, 1.5, 0.5)); }}
            "#
        )
    };
    let strict = character(&src("")).unwrap().evaluate(0.0).unwrap();
    let strict = strict.chain("arm").unwrap().report.clone().unwrap();
    let loose = character(&src(r#"ik_tolerance("arm", 10.0);"#))
        .unwrap()
        .evaluate(0.0)
        .unwrap();
    let loose = loose.chain("arm").unwrap().report.clone().unwrap();
    assert!(
        strict.position_error > 1e-4 && !strict.reached,
        "{strict:?}"
    );
    assert!(loose.reached, "{loose:?}");
}

#[test]
fn ik_iterations_and_tolerance_are_validated() {
    for (call, needle) in [
        (
            "ik_iterations(\"arm\", 0)",
            "whole number in 1..=10000, got 0",
        ),
        ("ik_iterations(\"arm\", 10001)", "got 10001"),
        ("ik_iterations(\"arm\", 2.5)", "got 2.5"),
        ("ik_iterations(\"arm\", -3)", "got -3"),
        ("ik_iterations(\"arm\", \"ten\")", "must be a number"),
        ("ik_tolerance(\"arm\", 0)", "must be > 0 metres, got 0"),
        ("ik_tolerance(\"arm\", -1e-3)", "must be > 0 metres"),
        ("ik_tolerance(\"arm\", 1.0 / 0.0)", "must be finite"),
        ("ik_iterations(\"leg\", 10)", "no chain \"leg\""),
    ] {
        let e = character(&format!(
            "fn setup() {{ chain(\"arm\", \"A\", \"C\"); {call}; }}"
        ))
        .unwrap_err();
        assert!(e.to_string().contains(needle), "{call}: {e}");
    }
    for call in [
        "ik_iterations(\"arm\", 1)",
        "ik_iterations(\"arm\", 10000)",
        "ik_tolerance(\"arm\", 1e-6)",
    ] {
        character(&format!(
            "fn setup() {{ chain(\"arm\", \"A\", \"C\"); {call}; }}"
        ))
        .unwrap();
    }
}

#[test]
fn host_ik_defaults_apply_to_chains_without_their_own() {
    let src = |own: &str| {
        format!(
            r#"
            fn setup() {{ chain("arm", "A", "C"); solver("arm", "ccd"); {own} }}
            fn frame(t) {{ target("arm", vec3(0.5, 1.5, 0.5)); }}
            "#
        )
    };
    let report = |c: &mut puppetry_script::ScriptedCharacter| {
        c.evaluate(0.0)
            .unwrap()
            .chain("arm")
            .unwrap()
            .report
            .clone()
            .unwrap()
    };
    // The host's budget of one iteration and tight tolerance: one iteration, not reached.
    let mut c = character(&src("")).unwrap();
    c.set_ik_defaults(1e-6, 1).unwrap();
    let r = report(&mut c);
    assert!(!r.reached && r.iterations == 1, "{r:?}");
    // The host's loose tolerance: reached.
    c.set_ik_defaults(10.0, 100).unwrap();
    assert!(report(&mut c).reached);
    // The script's own budget wins over the host's.
    let mut c = character(&src(r#"ik_iterations("arm", 5);"#)).unwrap();
    c.set_ik_defaults(1e-6, 1).unwrap();
    let r = report(&mut c);
    assert!(r.iterations > 1 && r.iterations <= 5, "{r:?}");
    for (tol, iters) in [
        (0.0, 10),
        (f32::NAN, 10),
        (-1.0, 10),
        (1e-4, 0),
        (1e-4, 10_001),
    ] {
        assert!(c.set_ik_defaults(tol, iters).is_err(), "{tol} {iters}");
    }
}
