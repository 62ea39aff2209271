//! `retarget(source, clip [, options])`: the request a script makes reaches the host's
//! `ClipRetargeter` with paths against the script's folder, the clip it returns plays like
//! the model's own, and misuse (in `frame`, unknown options, no retargeter, too many
//! calls, the host's refusal) is an error naming `retarget`.

mod common;

use common::{assert_vec3_near, clips, skeleton};
use glam::Vec3;
use puppetry_anim::{Clip, Interpolation, Track};
use puppetry_rig::JointIndex;
use puppetry_script::{
    ClipRetargeter, Limits, MAX_RETARGETED_CLIPS, RetargetClip, RetargetRequest, Script,
    ScriptError, ScriptedCharacter,
};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Records the requests; answers with a clip raising Root by 3 m over 1 s (or an error for
/// a source called "bad.glb").
#[derive(Debug, Default)]
struct Fake(Mutex<Vec<RetargetRequest>>);

impl ClipRetargeter for Fake {
    fn retarget(&self, request: &RetargetRequest) -> Result<Clip, String> {
        self.0.lock().unwrap().push(request.clone());
        if request.source.ends_with("bad.glb") {
            return Err(format!("{}: no Hips", request.source.display()));
        }
        Ok(Clip {
            name: "Up (retargeted)".into(),
            duration: 1.0,
            translations: vec![Track {
                joint: JointIndex(0),
                interpolation: Interpolation::Linear,
                times: vec![0.0, 1.0],
                values: vec![Vec3::ZERO, Vec3::new(0.0, 3.0, 0.0)],
            }],
            ..Clip::default()
        })
    }
}

fn bind(source: &str, fake: &Arc<Fake>) -> Result<ScriptedCharacter, ScriptError> {
    let script = Script::from_source("scripts/test.rhai", source, &Limits::default())?;
    ScriptedCharacter::with_retargeter(&skeleton(), &clips(), &[], script, fake.clone())
}

fn message(e: ScriptError) -> String {
    e.to_string()
}

#[test]
fn the_returned_clip_plays_and_the_request_carries_the_options() {
    let fake = Arc::new(Fake::default());
    let mut c = bind(
        r#"
        fn setup() {
            let up = retarget("../motion/walk.bvh", 2, #{ map: "maps/rig.toml",
                source_map: "src.toml", root_motion: "in-place", foot_ik: false, fps: 60.0 });
            play(up, 1.0);
            let names = clip_names();
            if names.len() != 3 || names[2] != up { throw "clip_names: " + names; }
            if clip_duration(up) != 1.0 { throw "duration"; }
        }
        "#,
        &fake,
    )
    .unwrap();
    let got = fake.0.lock().unwrap().clone();
    assert_eq!(
        got,
        [RetargetRequest {
            source: PathBuf::from("scripts/../motion/walk.bvh"),
            clip: RetargetClip::Index(2),
            map: Some(PathBuf::from("scripts/maps/rig.toml")),
            source_map: Some(PathBuf::from("scripts/src.toml")),
            root_motion: Some("in-place".into()),
            foot_ik: Some(false),
            fps: Some(60.0),
        }]
    );
    for (t, y) in [(0.0f32, 0.0f32), (0.5, 1.5), (0.75, 2.25)] {
        let f = c.evaluate(t).unwrap();
        assert_vec3_near(
            f.joint_position(JointIndex(0)),
            Vec3::new(0.0, y, 0.0),
            1e-6,
        );
    }
}

#[test]
fn a_clip_by_name_with_default_options() {
    let fake = Arc::new(Fake::default());
    bind(
        r#"fn setup() { play(retarget("walk.glb", "Walk"), 0.5); }"#,
        &fake,
    )
    .unwrap();
    let got = fake.0.lock().unwrap().clone();
    assert_eq!(got[0].source, PathBuf::from("scripts/walk.glb"));
    assert_eq!(got[0].clip, RetargetClip::Name("Walk".into()));
    assert_eq!((got[0].map.clone(), got[0].fps), (None, None));
}

#[test]
fn misuse_is_an_error_naming_retarget() {
    let fake = Arc::new(Fake::default());
    let cases = [
        (
            r#"fn frame(t) { retarget("walk.glb", 0); }"#,
            "runs in setup() only",
        ),
        (
            r#"fn setup() { retarget("walk.glb", 0, #{ speed: 2 }); }"#,
            "retarget: unknown option \"speed\"",
        ),
        (
            r#"fn setup() { retarget("walk.glb", -1); }"#,
            "retarget: bad clip index -1",
        ),
        (
            r#"fn setup() { retarget("walk.glb", 1.5); }"#,
            "retarget: a clip is a name or an index",
        ),
        (
            r#"fn setup() { retarget(3, 0); }"#,
            "retarget: the source file must be a string",
        ),
        (
            r#"fn setup() { retarget("bad.glb", 0); }"#,
            "retarget: scripts/bad.glb: no Hips",
        ),
        (
            r#"fn setup() { for i in 0..100 { retarget("walk.glb", 0); } }"#,
            "at most 8 clips per script",
        ),
    ];
    assert_eq!(MAX_RETARGETED_CLIPS, 8);
    for (source, needle) in cases {
        let e = match bind(source, &fake) {
            Ok(mut c) => message(c.evaluate(0.0).expect_err(source)),
            Err(e) => message(e),
        };
        assert!(e.contains(needle), "{source}: {needle:?} not in {e}");
    }
    // A host without a retargeter.
    let script = Script::from_source(
        "t.rhai",
        r#"fn setup() { retarget("walk.glb", 0); }"#,
        &Limits::default(),
    )
    .unwrap();
    let e = message(ScriptedCharacter::new(&skeleton(), &clips(), &[], script).unwrap_err());
    assert!(e.contains("does not retarget clips"), "{e}");
}
