//! Cost of one scripted frame (script + FK + IK + look-at) on the built-in demo character,
//! and of baking two seconds at 30 fps.

use criterion::{Criterion, criterion_group, criterion_main};
use puppetry_rig::RigFile;
use puppetry_script::{BakeOptions, Script, ScriptedCharacter, bake};
use std::hint::black_box;
use std::path::Path;

fn character(script: &str) -> ScriptedCharacter {
    let asset = puppetry_assets::demo_character();
    let rig = RigFile::parse(puppetry_assets::DEMO_RIG, Path::new("demo.rig.toml")).unwrap();
    let kinds = rig.resolve(&asset.skeleton).unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scripts")
        .join(script);
    ScriptedCharacter::from_asset(&asset, &kinds, Script::from_file(&path).unwrap()).unwrap()
}

fn frames(c: &mut Criterion) {
    for script in [
        "hand-circle.rhai",
        "head-look-at.rhai",
        "feet-on-ground.rhai",
        "hands-on-bar.rhai",
    ] {
        let mut ch = character(script);
        let mut frame = puppetry_script::EvaluatedFrame::default();
        let mut t = 0.0f32;
        c.bench_function(&format!("evaluate/{script}"), |b| {
            b.iter(|| {
                t += 1.0 / 60.0;
                ch.evaluate_into(black_box(t), &mut frame).unwrap();
            });
        });
    }
    c.bench_function("bake/hand-circle 2 s @ 30 fps", |b| {
        b.iter(|| {
            let mut ch = character("hand-circle.rhai");
            let options = BakeOptions {
                end: 2.0,
                ..BakeOptions::default()
            };
            black_box(bake(&mut ch, &options).unwrap());
        });
    });
}

criterion_group!(benches, frames);
criterion_main!(benches);
