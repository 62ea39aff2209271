//! The script API on a small skeleton: layers, queries, cross-fades, look-at, errors.

mod common;

use common::{assert_vec3_near, character};
use glam::{Quat, Vec3};
use puppetry_rig::{JointIndex, JointKind};
use puppetry_script::{Limit, ScriptError};

#[test]
fn joint_position_sees_the_fk_pose_at_the_frame_time() {
    let mut c = character(
        r#"
        fn setup() {
            play("Lift", 1.0);
            chain("arm", "A", "C");
            ik_weight("arm", 0.0);
        }
        fn frame(t) {
            target("arm", joint_position("C"));
        }
        "#,
    )
    .unwrap();
    for t in [0.0f32, 0.5, 1.0, 1.75] {
        let f = c.evaluate(t).unwrap();
        let target = f.chain("arm").unwrap().target.unwrap();
        assert_vec3_near(target, Vec3::new(1.0, 2.0 + t, 0.0), 1e-6);
        assert_vec3_near(
            f.joint_position(JointIndex(0)),
            Vec3::new(0.0, t, 0.0),
            1e-6,
        );
    }
}

#[test]
fn clip_changes_in_frame_apply_to_later_queries_of_the_same_frame() {
    let mut c = character(
        r#"
        fn setup() { play("Lift", 1.0); chain("arm", "A", "C"); ik_weight("arm", 0); }
        fn frame(t) {
            let before = joint_position("Root");
            set_clip_time("Lift", 2.0);
            let after = joint_position("Root");
            target("arm", vec3(before.y, after.y, clip_duration("Lift")));
        }
        "#,
    )
    .unwrap();
    let f = c.evaluate(0.5).unwrap();
    // Before the change the clip followed t (0.5 → y 0.5); after, it is fixed at 2 s.
    assert_vec3_near(
        f.chain("arm").unwrap().target.unwrap(),
        Vec3::new(0.5, 2.0, 2.0),
        1e-6,
    );
    assert_vec3_near(
        f.joint_position(JointIndex(0)),
        Vec3::new(0.0, 2.0, 0.0),
        1e-6,
    );
    // The fixed time sticks for later frames.
    let f = c.evaluate(0.1).unwrap();
    assert_vec3_near(
        f.joint_position(JointIndex(0)),
        Vec3::new(0.0, 2.0, 0.0),
        1e-6,
    );
}

#[test]
fn crossfade_blends_weights_linearly_over_its_duration() {
    let mut c = character(
        r#"
        fn setup() {
            play("Lift", 1.0);
            crossfade("Lift", "Turn", 1.0, 0.0);
        }
        "#,
    )
    .unwrap();
    // t = 0.5: both layers at weight 0.5. Lift puts the root at y 0.5, Turn leaves it at
    // rest (0) → 0.25. Turn (started at 0) turns A by 45°, Lift leaves A at rest → 22.5°.
    let f = c.evaluate(0.5).unwrap();
    assert!(
        (f.pose.local[0].translation.y - 0.25).abs() < 1e-6,
        "{}",
        f.pose.local[0].translation
    );
    let angle = f.pose.local[1]
        .rotation
        .angle_between(Quat::IDENTITY)
        .to_degrees();
    assert!((angle - 22.5).abs() < 1e-3, "{angle}");
    // Finished: only Turn, which loops (clip time 2.25 mod 1 = 0.25 → 22.5°).
    let f = c.evaluate(2.25).unwrap();
    assert!(f.pose.local[0].translation.y.abs() < 1e-6);
    let angle = f.pose.local[1]
        .rotation
        .angle_between(Quat::IDENTITY)
        .to_degrees();
    assert!((angle - 22.5).abs() < 1e-3, "{angle}");
    // Before the fade: Lift alone.
    let f = c.evaluate(0.0).unwrap();
    assert!(f.pose.local[0].translation.y.abs() < 1e-6);
    assert!(f.pose.local[1].rotation.angle_between(Quat::IDENTITY) < 1e-6);
}

#[test]
fn crossfade_called_every_frame_starts_once() {
    let mut c = character(
        r#"
        fn setup() { play("Lift", 1.0); }
        fn frame(t) { if t >= 1.0 { crossfade("Lift", "Turn", 2.0); } }
        "#,
    )
    .unwrap();
    let mut last = 0.0;
    for k in 0..=30 {
        let t = k as f32 * 0.1;
        let f = c.evaluate(t).unwrap();
        last = f.pose.local[0].translation.y;
        if t < 1.0 {
            assert!((last - t).abs() < 1e-5, "t {t}: {last}");
        }
    }
    // At t = 3 the fade that began at 1.0 is done: Lift has weight 0 and the root is at rest.
    assert!(last.abs() < 1e-6, "{last}");
    let f = c.evaluate(1.5).unwrap();
    // A quarter in: Lift (y = 1.5) at weight 0.75, Turn (root at rest) at 0.25.
    assert!(
        (f.pose.local[0].translation.y - 1.125).abs() < 1e-5,
        "{}",
        f.pose.local[0].translation.y
    );
}

#[test]
fn set_weight_and_masks_layer_clips() {
    let mut c = character(
        r#"
        fn setup() {
            play("Lift", 1.0);
            play("Turn", 1.0, #{ mask: "A", looping: false });
            set_weight("Turn", 3.0);
        }
        "#,
    )
    .unwrap();
    // Root is outside Turn's mask: Lift alone. A: Turn at weight 3 against Lift (rest
    // rotation) at 1 → weight 0.75 of 90° by normalized sum.
    let f = c.evaluate(1.0).unwrap();
    assert!((f.pose.local[0].translation.y - 1.0).abs() < 1e-6);
    let q90 = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let expected = (Quat::IDENTITY * 0.25 + q90 * 0.75).normalize();
    assert!(f.pose.local[1].rotation.angle_between(expected) < 1e-5);
}

#[test]
fn additive_layers_add_their_delta_from_time_zero() {
    let mut c = character(
        r#"
        fn setup() { play("Lift", 1.0); play_additive("Turn", 0.5); }
        "#,
    )
    .unwrap();
    let f = c.evaluate(0.5).unwrap();
    // Turn at 0.5 s is 45° from its t=0 pose; at weight 0.5 → nlerp(identity, 45°, 0.5).
    let q45 = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
    let expected = (Quat::IDENTITY * 0.5 + q45 * 0.5).normalize();
    assert!(f.pose.local[1].rotation.angle_between(expected) < 1e-5);
    assert!((f.pose.local[0].translation.y - 0.5).abs() < 1e-6);
}

#[test]
fn look_at_points_the_chosen_axis_at_the_target() {
    let mut c = character(
        r#"
        fn frame(t) {
            look_at("B", vec3(3.0 * cos(t), 2.0, 3.0 * sin(t)));
            look_at("C", vec3(0, 5, 0), #{ axis: vec3(1, 0, 0) });
        }
        "#,
    )
    .unwrap();
    for t in [0.0f32, 0.7, 2.0] {
        let f = c.evaluate(t).unwrap();
        assert_eq!(f.look_ats.len(), 2);
        for l in &f.look_ats {
            assert!(l.error_degrees < 1e-3, "t {t}: {l:?}");
        }
        let b = f.pose.world[2];
        let z = b.transform_vector3(Vec3::Z).normalize();
        let to = (Vec3::new(3.0 * t.cos(), 2.0, 3.0 * t.sin()) - b.w_axis.truncate()).normalize();
        assert_vec3_near(z, to, 1e-5);
    }
}

#[test]
fn look_at_weight_and_limits_apply() {
    let hinge = JointKind::Hinge {
        axis: Vec3::Y,
        min: 0.0,
        max: 30f32.to_radians(),
    };
    let mut c = common::character_with(
        r#"fn frame(t) { look_at("B", vec3(5, 2, 0)); }"#,
        &[JointKind::Free, JointKind::Free, hinge],
    )
    .unwrap();
    let f = c.evaluate(0.0).unwrap();
    // B wants +Z turned 90° about +Y to +X; the hinge stops it at 30°.
    let angle = f.pose.local[2]
        .rotation
        .angle_between(Quat::IDENTITY)
        .to_degrees();
    assert!((angle - 30.0).abs() < 1e-3, "{angle}");
    assert!((f.look_ats[0].error_degrees - 60.0).abs() < 1e-3);

    let mut c =
        character(r#"fn frame(t) { look_at("B", vec3(5, 2, 0), #{ weight: 0.5 }); }"#).unwrap();
    let f = c.evaluate(0.0).unwrap();
    let angle = f.pose.local[2]
        .rotation
        .angle_between(Quat::IDENTITY)
        .to_degrees();
    assert!((angle - 45.0).abs() < 1e-3, "{angle}");
}

#[test]
fn script_limits_override_the_rig() {
    let c = character(
        r#"fn setup() { limit("B", #{ kind: "hinge", axis: vec3(0, 0, 1), min: -150.0, max: 0.0 }); }"#,
    )
    .unwrap();
    // Limits are collected into the constraints at the next frame.
    let mut c = c;
    c.evaluate(0.0).unwrap();
    assert_eq!(
        c.constraints()[2],
        JointKind::Hinge {
            axis: Vec3::Z,
            min: (-150f32).to_radians(),
            max: 0.0
        }
    );
    assert_eq!(c.constraints()[1], JointKind::Free);
}

fn err(source: &str) -> ScriptError {
    let mut c = match character(source) {
        Ok(c) => c,
        Err(e) => return e,
    };
    c.evaluate(0.25).expect_err("the script should fail")
}

#[test]
fn syntax_errors_name_file_line_and_column() {
    let e = err("fn setup() {\n    let x = ;\n}\n");
    let ScriptError::Syntax { location, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!((location.line, location.column), (Some(2), Some(13)), "{e}");
    assert!(
        e.to_string().starts_with("test.rhai:2:13: syntax error"),
        "{e}"
    );
}

#[test]
fn unknown_names_are_runtime_errors_with_positions() {
    let e = err("fn frame(t) {\n  let p = joint_position(\"Cc\");\n}\n");
    let msg = e.to_string();
    assert!(
        msg.starts_with("test.rhai:2:11: joint_position: no joint \"Cc\""),
        "{msg}"
    );
    assert!(msg.contains("did you mean \"C\"?"), "{msg}");
    assert!(msg.contains("(in frame)"), "{msg}");

    let e = err("fn setup() {\n  play(\"Walk\", 1.0);\n}");
    assert!(
        e.to_string()
            .contains("no clip \"Walk\"; the model has 0 \"Lift\", 1 \"Turn\""),
        "{e}"
    );
    let e = err("fn setup() { play(7, 1.0); }");
    assert!(e.to_string().contains("no clip 7"), "{e}");
    let e = err("fn frame(t) { target(\"leg\", vec3(0, 0, 0)); }");
    assert!(
        e.to_string()
            .contains("no chain \"leg\"; no chains are declared"),
        "{e}"
    );
    let e = err("fn setup() { chain(\"x\", \"C\", \"A\"); }");
    assert!(
        e.to_string().contains("\"C\" is not an ancestor of \"A\""),
        "{e}"
    );
    let e = err("fn setup() { chain(\"x\", \"A\", \"C\"); solver(\"x\", \"magic\"); }");
    assert!(e.to_string().contains("unknown IK solver \"magic\""), "{e}");
}

#[test]
fn wrong_types_are_reported() {
    let e = err(
        "fn setup() { chain(\"arm\", \"A\", \"C\"); }\nfn frame(t) {\n  target(\"arm\", 5);\n}",
    );
    let msg = e.to_string();
    assert!(msg.starts_with("test.rhai:3:3:"), "{msg}");
    assert!(msg.contains("must be a vec3, not i64"), "{msg}");
    let e = err("fn frame(t) { let v = vec3(1, 2, 3) + 1; }");
    assert!(e.to_string().contains("Function not found"), "{e}");
    let e = err("fn frame(t) { play(\"Lift\", \"heavy\"); }");
    assert!(
        e.to_string()
            .contains("weight must be a number, not string"),
        "{e}"
    );
    let e = err("fn frame(t) { undefined_function(1); }");
    assert!(
        e.to_string()
            .contains("Function not found: undefined_function"),
        "{e}"
    );
}

#[test]
fn errors_in_helpers_show_the_call_stack() {
    let e = err("fn helper(x) {\n  joint_position(x)\n}\nfn frame(t) {\n  helper(\"Nope\");\n}\n");
    let msg = e.to_string();
    assert!(msg.starts_with("test.rhai:2:3:"), "{msg}");
    assert!(msg.contains("(in frame → helper)"), "{msg}");
}

#[test]
fn runaway_loops_stop_at_the_operation_limit() {
    let e = err("fn frame(t) {\n  let x = 0;\n  while true { x += 1; }\n}\n");
    let ScriptError::LimitExceeded {
        limit, location, ..
    } = &e
    else {
        panic!("{e}")
    };
    assert_eq!(*limit, Limit::Operations);
    assert_eq!(location.line, Some(3), "{e}");
}

#[test]
fn memory_bombs_stop_at_the_size_limits() {
    let e = err("fn frame(t) { let s = \"xx\"; loop { s += s; } }");
    let ScriptError::LimitExceeded { limit, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!(*limit, Limit::DataSize);
    let e = err("fn frame(t) { let a = [1]; loop { a += a; } }");
    let ScriptError::LimitExceeded { limit, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!(*limit, Limit::DataSize);
    // Element assignments are checked too (Rhai itself checks only the element).
    let e = err("fn frame(t) { let m = #{}; for i in 0..100000 { m[`k${i}`] = i; } }");
    let ScriptError::LimitExceeded { limit, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!(*limit, Limit::DataSize);
}

#[test]
fn endless_recursion_stops_at_the_call_depth_limit() {
    let e = err("fn f(x) { f(x + 1) }\nfn setup() { f(0); }");
    let ScriptError::LimitExceeded { limit, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!(*limit, Limit::CallLevels);
}

#[test]
fn import_and_eval_are_not_available() {
    let e = err("import \"other\" as o;\nfn setup() {}");
    assert!(matches!(e, ScriptError::Syntax { .. }), "{e}");
    let e = err("fn setup() { eval(\"1 + 1\"); }");
    assert!(
        matches!(e, ScriptError::Syntax { .. } | ScriptError::Runtime { .. }),
        "{e}"
    );
}

#[test]
fn the_operation_limit_is_per_call() {
    // ~20 000 operations a frame, far below the limit each time but above it in total.
    let mut c = character("fn frame(t) { let s = 0; for i in 0..5000 { s += i; } }").unwrap();
    for k in 0..100 {
        c.evaluate(k as f32 / 30.0).unwrap();
    }
}

#[test]
fn wrong_arity_of_frame_is_reported() {
    let e = err("fn frame() { }");
    assert!(
        e.to_string().contains("fn frame() must take one parameter"),
        "{e}"
    );
}

#[test]
fn non_finite_values_are_rejected() {
    let e = err(
        "fn setup() { chain(\"arm\", \"A\", \"C\"); }\nfn frame(t) { target(\"arm\", vec3(0, 1.0 / 0.0, 0)); }",
    );
    assert!(e.to_string().contains("must be finite"), "{e}");
    let mut c = character("fn frame(t) { }").unwrap();
    assert!(c.evaluate(f32::NAN).is_err());
}

#[test]
fn evaluation_is_deterministic_and_independent_of_history() {
    let src = r#"
        fn setup() { play("Lift", 1.0); play("Turn", 0.5); }
        fn frame(t) { look_at("C", vec3(sin(t), 3.0, cos(t))); set_weight("Turn", 0.5 + 0.5 * sin(t)); }
    "#;
    let mut a = character(src).unwrap();
    let mut b = character(src).unwrap();
    for k in 0..20 {
        a.evaluate(k as f32 * 0.1).unwrap();
    }
    let fa = a.evaluate(1.3).unwrap();
    let fb = b.evaluate(1.3).unwrap();
    assert_eq!(fa.pose.local, fb.pose.local);
    assert_eq!(fa.pose.world, fb.pose.world);
}

#[test]
fn global_constants_are_visible_in_functions() {
    let mut c = character(
        r#"
        const LIFT = vec3(0, 0.5, 0);
        const W = 0.0;
        fn offset() { global::LIFT * 2 }
        fn setup() { chain("arm", "A", "C"); ik_weight("arm", global::W); }
        fn frame(t) { target("arm", offset() + vec3(t, 0, 0)); }
        "#,
    )
    .unwrap();
    let f = c.evaluate(0.5).unwrap();
    assert_eq!(
        f.chain("arm").unwrap().target,
        Some(Vec3::new(0.5, 1.0, 0.0))
    );
}

#[test]
fn the_api_refuses_top_level_calls() {
    let e = character("play(\"Lift\", 1.0);\nfn frame(t) {}").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("test.rhai:1:1: play() can only be called from inside a function"),
        "{msg}"
    );
}

#[test]
fn the_host_can_add_a_base_clip() {
    let mut c = character("fn frame(t) { }").unwrap();
    c.play(0, 1.0).unwrap();
    let f = c.evaluate(0.5).unwrap();
    assert!((f.pose.local[0].translation.y - 0.5).abs() < 1e-6);
    assert!(c.play(5, 1.0).is_err());
    assert!(c.play(0, -1.0).is_err());
}
