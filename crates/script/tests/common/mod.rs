//! A small test character built in code.
#![allow(dead_code)]

use glam::{Quat, Vec3};
use puppetry_anim::{Clip, Interpolation, Track};
use puppetry_rig::{JointIndex, JointKind, RawJoint, RawSkeleton, Skeleton, Transform};
use puppetry_script::{Limits, Script, ScriptError, ScriptedCharacter};

/// Root (origin) → A (+1 y) → B (+1 y) → C (+1 x).
pub fn skeleton() -> Skeleton {
    let joint = |name: &str, parent: Option<usize>, t: Vec3| RawJoint {
        name: name.into(),
        parent,
        rest: Transform::from_translation(t),
    };
    let raw = RawSkeleton {
        joints: vec![
            joint("Root", None, Vec3::ZERO),
            joint("A", Some(0), Vec3::Y),
            joint("B", Some(1), Vec3::Y),
            joint("C", Some(2), Vec3::X),
        ],
    };
    Skeleton::build(&raw).expect("valid skeleton").0
}

/// "Lift": Root translation (0,0,0) → (0,2,0) over 2 s, linear.
/// "Turn": A rotation identity → 90° about +Z over 1 s, linear.
pub fn clips() -> Vec<Clip> {
    let lift = Clip {
        name: "Lift".into(),
        duration: 2.0,
        translations: vec![Track {
            joint: JointIndex(0),
            interpolation: Interpolation::Linear,
            times: vec![0.0, 2.0],
            values: vec![Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0)],
        }],
        ..Clip::default()
    };
    let turn = Clip {
        name: "Turn".into(),
        duration: 1.0,
        rotations: vec![Track {
            joint: JointIndex(1),
            interpolation: Interpolation::Linear,
            times: vec![0.0, 1.0],
            values: vec![
                Quat::IDENTITY,
                Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            ],
        }],
        ..Clip::default()
    };
    vec![lift, turn]
}

/// Compiles `source` and binds it to the test character.
pub fn character(source: &str) -> Result<ScriptedCharacter, ScriptError> {
    character_with(source, &[])
}

/// As [`character`], with joint kinds.
pub fn character_with(source: &str, kinds: &[JointKind]) -> Result<ScriptedCharacter, ScriptError> {
    let script = Script::from_source("test.rhai", source, &Limits::default())?;
    ScriptedCharacter::new(&skeleton(), &clips(), kinds, script)
}

/// Asserts two vectors agree within `tol`, printing both.
#[track_caller]
pub fn assert_vec3_near(a: Vec3, b: Vec3, tol: f32) {
    assert!(
        (a - b).length() <= tol,
        "{a} vs {b}: off by {}",
        (a - b).length()
    );
}
