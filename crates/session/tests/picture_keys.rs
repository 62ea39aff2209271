//! The suite keys `tone_mapping`, `exposure` and `shading` (issue 14): read into the same
//! `RenderSpec` fields as the command line's flags, mapped onto the renderer's frame
//! settings, and bad values reported at their line.

use std::path::{Path, PathBuf};

use puppetry_regress::SuiteError;
use puppetry_session::gpu::{Aabb, ShadingView, ToneMapping};
use puppetry_session::{CaseSpec, frame_settings};

type Suite = puppetry_regress::Suite<CaseSpec>;

fn load(name: &str, text: &str) -> Result<Suite, SuiteError> {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("picture-keys-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("m.glb"), b"").unwrap();
    let path: PathBuf = dir.join("suite.toml");
    std::fs::write(&path, text).unwrap();
    Suite::load(&path)
}

const CASE: &str = "[[case]]\nname = \"a\"\nmodel = \"m.glb\"\ntimes = [0]\n";

#[test]
fn keys_reach_the_frame_settings() {
    for (keys, curve, exposure, view) in [
        ("", ToneMapping::Narkowicz, 1.0, ShadingView::Lit),
        (
            "tone_mapping = \"aces\"\nexposure = 1.5\nshading = \"base-color\"",
            ToneMapping::Aces,
            1.5,
            ShadingView::BaseColor,
        ),
        (
            "tone_mapping = \"agx\"\nexposure = 2\nshading = \"normals\"",
            ToneMapping::Agx,
            2.0,
            ShadingView::Normals,
        ),
        (
            "tone_mapping = \"neutral\"\nexposure = \"0.5\"\nshading = \"occlusion\"",
            ToneMapping::Neutral,
            0.5,
            ShadingView::Occlusion,
        ),
        (
            "shading = \"influences\"",
            ToneMapping::Narkowicz,
            1.0,
            ShadingView::Influences,
        ),
        (
            "shading = \"weight-errors\"",
            ToneMapping::Narkowicz,
            1.0,
            ShadingView::WeightErrors,
        ),
        (
            "shading = \"weights=Hip\"",
            ToneMapping::Narkowicz,
            1.0,
            ShadingView::Weights,
        ),
    ] {
        let suite =
            load("good", &format!("{CASE}{keys}\n")).unwrap_or_else(|e| panic!("{keys}: {e}"));
        let render = &suite.cases[0].options.render;
        let bounds = Aabb::EMPTY;
        let camera = render.camera_for(bounds);
        let settings = frame_settings(render, camera, bounds, &[], &[]);
        assert_eq!(settings.tone_mapping, curve, "{keys}");
        assert_eq!(settings.exposure, exposure, "{keys}");
        assert_eq!(settings.shading, view, "{keys}");
        let joint = keys.contains("weights=Hip").then_some("Hip");
        assert_eq!(render.shading.joint.as_deref(), joint, "{keys}");
    }
}

#[test]
fn bad_values_are_errors_at_their_line() {
    for (key_value, needle) in [
        ("tone_mapping = \"filmic\"", "bad tone mapping"),
        ("tone_mapping = 1", "tone"),
        ("exposure = 0", "bad exposure"),
        ("exposure = -2.5", "bad exposure"),
        ("exposure = 5000", "<= 1024"),
        ("exposure = nan", "bad exposure"),
        ("exposure = \"lots\"", "not a number"),
        ("shading = \"normal\"", "bad shading"),
        ("shading = \"weights\"", "needs a joint"),
        ("shading = \"weights=\"", "needs a joint"),
        ("shading = \"influences=2\"", "takes no argument"),
        ("shading = \"uv0=1\"", "takes no argument"),
    ] {
        let text = format!("{CASE}\n\n{key_value}\n");
        match load("bad", &text) {
            Err(SuiteError::Parse { line, message, .. }) => {
                assert_eq!(line, 7, "{key_value}: {message}");
                assert!(message.contains(needle), "{key_value}: {message}");
            }
            other => panic!("{key_value}: expected a parse error, got {other:?}"),
        }
    }
}
