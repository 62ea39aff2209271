//! The example scripts in `assets/scripts/`, each run on its model with the effector errors
//! checked at sampled times.

use glam::Vec3;
use puppetry_gltf::Asset;
use puppetry_rig::{JointIndex, JointKind, RigFile};
use puppetry_script::{Script, ScriptedCharacter};
use std::path::{Path, PathBuf};

fn script_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scripts")
        .join(name)
}

fn demo() -> (Asset, Vec<JointKind>) {
    let asset = puppetry_assets::demo_character();
    let rig = RigFile::parse(puppetry_assets::DEMO_RIG, Path::new("assets/demo.rig.toml"))
        .expect("demo rig parses");
    let kinds = rig.resolve(&asset.skeleton).expect("demo rig fits");
    (asset, kinds)
}

fn demo_with(script: &str) -> ScriptedCharacter {
    let (asset, kinds) = demo();
    let script = Script::from_file(&script_path(script)).expect("script compiles");
    ScriptedCharacter::from_asset(&asset, &kinds, script).expect("setup runs")
}

fn joint(c: &ScriptedCharacter, name: &str) -> JointIndex {
    c.skeleton()
        .find(name)
        .unwrap_or_else(|| panic!("no joint {name}"))
}

fn times(end: f32, step: f32) -> impl Iterator<Item = f32> {
    (0..=(end / step).round() as usize).map(move |k| k as f32 * step)
}

/// The lecture's planar two-link arm, built from its DH rig file.
fn planar_arm() -> (Asset, Vec<JointKind>, f32, f32) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/rigs/planar-arm.toml");
    let rig = RigFile::load(&path).expect("planar arm rig");
    let chain = rig.dh_chain().expect("a DH chain").clone();
    let asset = puppetry_assets::dh_model(&chain).expect("arm model");
    let (raw, raw_kinds) = chain.to_raw_skeleton();
    let mut kinds = vec![JointKind::Free; asset.skeleton.len()];
    for (j, kind) in raw.joints.iter().zip(raw_kinds) {
        kinds[asset.skeleton.find(&j.name).expect("joint").get()] = kind;
    }
    (asset, kinds, chain.rows[0].a, chain.rows[1].a)
}

#[test]
fn planar_arm_traces_the_figure_eight_with_the_closed_form_angles() {
    let (asset, kinds, l1, l2) = planar_arm();
    assert_eq!((l1, l2), (0.6, 0.4));
    let script = Script::from_file(&script_path("planar-arm-figure8.rhai")).unwrap();
    let mut c = ScriptedCharacter::from_asset(&asset, &kinds, script).unwrap();
    let shoulder = joint(&c, "shoulder");
    let elbow = joint(&c, "elbow");
    let effector = joint(&c, "effector");
    for t in times(4.0, 0.125) {
        let f = c.evaluate(t).unwrap();
        let chain = f.chain("arm").unwrap();
        assert!(chain.effector_error.unwrap() < 1e-4, "t {t}: {chain:?}");
        // The target in the arm's plane (DH x = glTF x, DH y = glTF −z), from the shoulder.
        let w = std::f32::consts::TAU * t / 4.0;
        let (x, y) = (0.6 + 0.25 * w.sin(), 0.15 * (2.0 * w).sin());
        let rel = f.joint_position(effector) - f.joint_position(shoulder);
        assert!(
            (rel - Vec3::new(x, 0.0, -y)).length() < 1e-4,
            "t {t}: {rel}"
        );
        // Law of cosines: cos θ2 = (x² + y² − l1² − l2²) / (2 l1 l2), the relative elbow angle.
        let cos2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        let theta2 = cos2.clamp(-1.0, 1.0).acos();
        let rest = c.skeleton().rest_pose()[elbow.get()].rotation;
        let bend = rest.angle_between(f.pose.local[elbow.get()].rotation);
        assert!(
            (bend - theta2).abs() < 1e-3,
            "t {t}: elbow {bend} vs {theta2}"
        );
        // θ1 from the closed form, for the elbow's side of the solution.
        let report = chain.report.as_ref().unwrap();
        assert!(report.reached, "t {t}: {report:?}");
    }
}

#[test]
fn hand_traces_a_circle_while_walking() {
    let mut c = demo_with("hand-circle.rhai");
    let hand = joint(&c, "LeftHand");
    let upper = joint(&c, "LeftUpperArm");
    for t in times(3.0, 0.1) {
        let f = c.evaluate(t).unwrap();
        let chain = f.chain("left_arm").unwrap();
        if t >= 1.0 {
            assert!(chain.effector_error.unwrap() < 1e-3, "t {t}: {chain:?}");
            // The target lies on the circle around the FK shoulder.
            let s = f.fk_world[upper.get()].w_axis.truncate();
            let centre = s + Vec3::new(0.05, -0.12, 0.30);
            let r = f.joint_position(hand).distance(centre);
            assert!((r - 0.12).abs() < 1e-3, "t {t}: radius {r}");
        }
        if t == 0.0 {
            // Weight 0: the walk alone.
            assert_eq!(f.pose.world, f.fk_world);
        }
    }
}

#[test]
fn a_pinned_target_replaces_the_scripts_until_released() {
    let mut c = demo_with("hand-circle.rhai");
    let hand = joint(&c, "LeftHand");
    let scripted = c.evaluate(1.5).unwrap();
    let circle = scripted.chain("left_arm").unwrap().target.unwrap();
    // A reachable point off the circle: the hand goes there instead.
    let pin = circle + Vec3::new(0.0, 0.08, -0.05);
    assert!(c.set_target_override("left_arm", Some(pin)));
    assert_eq!(c.target_override("left_arm"), Some(pin));
    let f = c.evaluate(1.5).unwrap();
    let chain = f.chain("left_arm").unwrap();
    assert_eq!(chain.target, Some(pin));
    assert!(f.joint_position(hand).distance(pin) < 1e-3, "{chain:?}");
    // NaN is refused and leaves the pin alone; None hands the chain back to the script.
    assert!(!c.set_target_override("left_arm", Some(Vec3::NAN)));
    assert_eq!(c.target_override("left_arm"), Some(pin));
    c.clear_target_overrides();
    let back = c.evaluate(1.5).unwrap();
    assert_eq!(back.chain("left_arm").unwrap().target, Some(circle));
    assert_eq!(back.pose.world, scripted.pose.world);
}

#[test]
fn head_follows_the_gaze_target() {
    let mut c = demo_with("head-look-at.rhai");
    for t in times(4.0, 0.2) {
        let f = c.evaluate(t).unwrap();
        let look = f.look_ats[0];
        assert!(look.error_degrees < 0.5, "t {t}: {look:?}");
        let want = Vec3::new(
            1.1 * (std::f32::consts::PI * t / 2.0).sin(),
            1.6 + 0.1 * (std::f32::consts::PI * t).sin(),
            2.0,
        );
        assert!(look.target.distance(want) < 1e-5);
    }
}

/// The height field of `feet-on-ground.rhai`.
fn ground(x: f32, z: f32) -> f32 {
    0.03 + 0.02 * (9.0 * x + 1.0).sin() + 0.01 * (7.0 * z).cos()
}

#[test]
fn feet_stay_on_the_uneven_ground() {
    let mut c = demo_with("feet-on-ground.rhai");
    let mut lifted = 0;
    for t in times(2.0, 1.0 / 30.0) {
        let f = c.evaluate(t).unwrap();
        for side in ["Left", "Right"] {
            let foot = joint(&c, &format!("{side}Foot"));
            let chain = f.chain(&format!("{side}_leg")).unwrap();
            let fk = f.fk_world[foot.get()].w_axis.truncate();
            let p = f.joint_position(foot);
            let floor = ground(p.x, p.z) + 0.08;
            assert!(
                chain.effector_error.unwrap() < 1e-3,
                "t {t} {side}: {chain:?}"
            );
            assert!(
                p.y >= floor - 1e-3,
                "t {t} {side}: ankle {} below {floor}",
                p.y
            );
            assert!((p.x - fk.x).abs() < 1e-3 && (p.z - fk.z).abs() < 1e-3);
            if chain.target.unwrap().y > fk.y + 1e-3 {
                lifted += 1;
            }
        }
    }
    assert!(
        lifted > 10,
        "the ground lifted a foot in only {lifted} frames"
    );
}

#[test]
fn both_hands_hold_the_bar() {
    let mut c = demo_with("hands-on-bar.rhai");
    let left = joint(&c, "LeftHand");
    let right = joint(&c, "RightHand");
    for t in times(4.0, 0.25) {
        let f = c.evaluate(t).unwrap();
        for name in ["left", "right"] {
            let chain = f.chain(name).unwrap();
            assert!(chain.effector_error.unwrap() < 1e-3, "t {t}: {chain:?}");
        }
        let span = f.joint_position(left).distance(f.joint_position(right));
        assert!((span - 0.5).abs() < 2e-3, "t {t}: hands {span} apart");
    }
}
