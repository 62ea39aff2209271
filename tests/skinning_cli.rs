//! `--skinning linear|dual-quaternion` through the built binary: `pose --json` (the CPU
//! reference) and `render` (the GPU pass, on lavapipe or any adapter; FAILS without one),
//! and bad values. The suite key and the viewer are covered by the `cesium-dual-quaternion`
//! case of `tests/frontends/cases.toml`.

use puppetry_session::gltf;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn puppetry(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run puppetry")
}

fn ok(out: &Output) -> &Output {
    assert!(
        out.status.success(),
        "puppetry failed ({:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn cesium() -> PathBuf {
    root().join("../shared/models/CesiumMan/CesiumMan.glb")
}

fn temp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("skinning-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Every skinned position of `pose --json` for one skinning method, by primitive.
fn posed(skinning: &str) -> Vec<Vec<[f64; 3]>> {
    let model = cesium();
    let out = puppetry(&[
        "pose",
        model.to_str().unwrap(),
        "--clip",
        "0",
        "--time",
        "1.0",
        "--skinning",
        skinning,
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_slice(&ok(&out).stdout).expect("json");
    json["primitives"]
        .as_array()
        .expect("primitives")
        .iter()
        .map(|p| {
            p["positions"]
                .as_array()
                .expect("positions")
                .iter()
                .map(|v| {
                    let c: Vec<f64> = v
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_f64().unwrap())
                        .collect();
                    [c[0], c[1], c[2]]
                })
                .collect()
        })
        .collect()
}

#[test]
fn pose_json_dual_quaternion_differs_from_linear_only_where_a_vertex_has_several_influences() {
    let linear = posed("linear");
    let dual = posed("dual-quaternion");
    let asset = gltf::import(&cesium(), &Default::default()).expect("import");
    let prims = &asset.meshes[asset.instances[0].mesh].primitives;
    assert_eq!(linear.len(), prims.len());
    let (mut single, mut multi, mut moved) = (0, 0, 0);
    let mut worst_single = 0.0f64;
    for (pi, p) in prims.iter().enumerate() {
        let inf = p.influences.as_ref().expect("CesiumMan is skinned");
        for v in 0..p.positions.len() {
            let slots = v * inf.per_vertex..(v + 1) * inf.per_vertex;
            let used = inf.weights[slots].iter().filter(|&&w| w != 0.0).count();
            let (a, b) = (linear[pi][v], dual[pi][v]);
            let d = (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
            if used == 1 {
                single += 1;
                worst_single = worst_single.max(d);
            } else {
                multi += 1;
                // CesiumMan is 1.3 m tall: a millimetre is far above rounding.
                moved += usize::from(d > 1e-3);
            }
        }
    }
    assert!(
        single > 100 && multi > 100,
        "{single} single, {multi} multi"
    );
    assert!(
        worst_single <= 1e-5,
        "single-influence vertices moved by up to {worst_single} m"
    );
    assert!(
        moved * 20 >= multi,
        "only {moved} of {multi} multi-influence vertices moved by more than 1 mm"
    );
}

#[test]
fn render_dual_quaternion_differs_from_linear_where_the_skin_blends() {
    let dir = temp("render");
    let model = cesium();
    let render = |skinning: &str| {
        let png = dir.join(format!("{skinning}.png"));
        ok(&puppetry(&[
            "render",
            model.to_str().unwrap(),
            "--clip",
            "0",
            "--time",
            "1.0",
            "--size",
            "96x96",
            "--skinning",
            skinning,
            "-o",
            png.to_str().unwrap(),
        ]));
        image::open(&png).expect("png").to_rgba8()
    };
    let (linear, dual) = (render("linear"), render("dual-quaternion"));
    let differ = linear
        .pixels()
        .zip(dual.pixels())
        .filter(|(a, b)| a != b)
        .count();
    // The silhouette and shading move where joints blend (knees, hips, shoulders), while
    // most of the picture (background, floor, rigid parts) stays.
    assert!(differ >= 10, "only {differ} pixels differ");
    assert!(
        differ * 5 < linear.pixels().len(),
        "{differ} of {} pixels differ",
        linear.pixels().len()
    );
}

#[test]
fn bad_skinning_values_exit_2_naming_the_choices() {
    let model = cesium();
    let out = puppetry(&["pose", model.to_str().unwrap(), "--skinning", "quaternion"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("expected linear or dual-quaternion"), "{err}");

    let dir = temp("suite");
    let suite = dir.join("suite.toml");
    std::fs::write(
        &suite,
        format!(
            "name = \"bad\"\n\n[[case]]\nname = \"c\"\nmodel = {:?}\ntimes = [0.0]\nskinning = \"dq\"\n",
            model.display().to_string()
        ),
    )
    .unwrap();
    let out = puppetry(&[
        "test",
        suite.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("expected linear or dual-quaternion") && err.contains(":7"),
        "{err}"
    );
}
