//! The right panel, one collapsing section each: clips (play, loop, bind pose, speed,
//! blend weights), IK chains (add, solver, weight, the last report; a script's chains and
//! their pins), overlay layers and floor, morph targets (a slider per target of the selected
//! mesh), picture (tone curve, exposure, shading view; the weights view follows the selection),
//! camera (presets, frame, where it is) and statistics.

use super::{PanelState, v3};
use crate::camera::preset_for_key;
use crate::state::{Command, Scene, Shown, Viewer};
use crate::view::View3d;
use egui::Color32;
use puppetry_ik::Solver;
use puppetry_session::ChainRef;

/// Draws the panel.
pub fn show(ui: &mut egui::Ui, v: &mut Viewer, commands: &mut Vec<Command>) {
    egui::ScrollArea::vertical()
        .id_salt("inspector")
        .show(ui, |ui| {
            egui::CollapsingHeader::new("Clips")
                .default_open(true)
                .show(ui, |ui| clips(ui, &mut v.scene, commands));
            egui::CollapsingHeader::new("IK chains")
                .default_open(true)
                .show(ui, |ui| {
                    chains(ui, &mut v.scene, &v.shown, &mut v.panels, commands)
                });
            egui::CollapsingHeader::new("Overlay")
                .default_open(true)
                .show(ui, |ui| {
                    overlay(ui, &mut v.scene, &mut v.shown, &mut v.view)
                });
            egui::CollapsingHeader::new("Morph targets")
                .default_open(false)
                .show(ui, |ui| morphs(ui, &mut v.scene, &v.shown));
            egui::CollapsingHeader::new("Picture")
                .default_open(true)
                .show(ui, |ui| {
                    picture(
                        ui,
                        &v.scene.model.asset.skeleton,
                        &mut v.shown,
                        &v.panels.environments,
                    )
                });
            if !v.scene.model.asset.variants.is_empty() {
                egui::CollapsingHeader::new("Material variant")
                    .default_open(true)
                    .show(ui, |ui| {
                        variant(ui, &v.scene.model.asset.variants, &mut v.shown.settings)
                    });
            }
            egui::CollapsingHeader::new("Camera")
                .default_open(false)
                .show(ui, |ui| camera(ui, &v.view, commands));
            egui::CollapsingHeader::new("Statistics")
                .default_open(true)
                .show(ui, |ui| stats(ui, &v.scene, &v.shown, &v.panels));
        });
}

fn clips(ui: &mut egui::Ui, s: &mut Scene, commands: &mut Vec<Command>) {
    if let Some(sc) = &s.script {
        ui.colored_label(
            Color32::LIGHT_BLUE,
            format!("script {} drives the clips", sc.path.display()),
        );
    }
    let p = &mut s.playback;
    ui.horizontal(|ui| {
        if ui
            .button(if p.playing { "Pause" } else { "Play" })
            .clicked()
        {
            p.playing = !p.playing;
        }
        ui.checkbox(&mut p.looping, "Loop");
        ui.checkbox(&mut s.rest_pose, "Bind pose");
    });
    ui.add(egui::Slider::new(&mut p.speed, -2.0..=4.0).text("speed"));
    let clips = &s.model.asset.clips;
    if clips.is_empty() {
        ui.label("The model has no clips.");
    }
    for (i, clip) in clips.iter().enumerate() {
        ui.horizontal(|ui| {
            let name = if clip.name.is_empty() {
                format!("clip {i}")
            } else {
                clip.name.clone()
            };
            if ui
                .selectable_label(
                    s.current_clip == Some(i),
                    format!("{name} ({:.2} s)", clip.duration),
                )
                .clicked()
            {
                commands.push(Command::SelectClip(i));
            }
        });
        ui.add(egui::Slider::new(&mut s.clip_weights[i], 0.0..=1.0).text("weight"));
    }
}

fn solver_combo(ui: &mut egui::Ui, id: &str, solver: &mut Solver) {
    egui::ComboBox::from_id_salt(id)
        .selected_text(solver.name())
        .show_ui(ui, |ui| {
            for s in Solver::ALL {
                ui.selectable_value(solver, s, s.name());
            }
        });
}

fn chains(
    ui: &mut egui::Ui,
    scene: &mut Scene,
    shown: &Shown,
    panels: &mut PanelState,
    commands: &mut Vec<Command>,
) {
    let skel = &scene.model.asset.skeleton;
    let name = |j: Option<puppetry_rig::JointIndex>| j.map(|j| skel.name(j).to_owned());
    let (root, effector) = (name(panels.pick_root), name(panels.pick_effector));
    ui.label(format!(
        "root: {}",
        root.as_deref().unwrap_or("(pick a joint)")
    ));
    ui.label(format!(
        "effector: {}",
        effector.as_deref().unwrap_or("(pick a joint)")
    ));
    ui.horizontal(|ui| {
        solver_combo(ui, "new solver", &mut panels.new_solver);
        if ui.button("Add chain").clicked() {
            commands.push(match root.zip(effector) {
                Some((root, effector)) => Command::AddChain(ChainRef { root, effector }),
                None => Command::Error(
                    "pick a root and an effector joint first (joint details, left)".into(),
                ),
            });
        }
    });
    let mut remove = None;
    for (i, c) in scene.chains.iter_mut().enumerate() {
        ui.separator();
        ui.horizontal(|ui| {
            ui.checkbox(&mut c.enabled, c.ik.chain.to_string());
            if ui.small_button("remove").clicked() {
                remove = Some(i);
            }
        });
        solver_combo(ui, &format!("solver {i}"), &mut c.solver);
        ui.add(egui::Slider::new(&mut c.weight, 0.0..=1.0).text("weight"));
        ui.monospace(format!("target {}", v3(c.ik.position)));
    }
    if let Some(i) = remove {
        scene.chains.remove(i);
    }
    for c in &shown.eval.chains {
        ui.separator();
        ui.label(format!(
            "{}{}",
            c.name,
            match (c.viewer_index, c.pinned) {
                (Some(_), _) => "",
                (None, false) => " (script; drag its target to pin it)",
                (None, true) => " (script, target pinned by a drag)",
            }
        ));
        if c.pinned && ui.button("Give the target back to the script").clicked() {
            commands.push(Command::ReleaseScriptTargets);
        }
        match (c.reached, c.position_error, c.iterations) {
            (Some(r), Some(e), Some(it)) => {
                ui.monospace(format!(
                    "{} error {:.2} mm, {} it",
                    if r { "reached" } else { "NOT reached" },
                    e * 1000.0,
                    it
                ));
            }
            _ => {
                ui.label("not solved this frame");
            }
        }
    }
}

fn overlay(ui: &mut egui::Ui, scene: &mut Scene, shown: &mut Shown, view: &mut View3d) {
    let settings = &mut shown.settings;
    let l = &mut settings.overlay.0;
    ui.checkbox(&mut l.skeleton, "Skeleton (bones)");
    ui.checkbox(&mut l.joints, "Joints");
    ui.checkbox(&mut l.axes, "Joint axes (+ rig DOF axes)");
    ui.checkbox(&mut l.names, "Joint names");
    ui.checkbox(&mut l.targets, "IK chains and targets");
    ui.checkbox(&mut l.bounds, "Bounds");
    ui.checkbox(&mut l.wireframe, "Wireframe");
    ui.checkbox(&mut l.normals, "Normals");
    ui.checkbox(&mut settings.floor.0, "Floor");
    ui.checkbox(&mut view.show_gizmos, "Target gizmos (UI only)");
    ui.checkbox(&mut scene.rest_pose, "Bind (rest) pose");
    // `--skinning`: a field of the viewer's pose spec, read by every frame's upload.
    let skinning = &mut scene.ik_settings.skinning.0;
    egui::ComboBox::from_label("Skinning")
        .selected_text(skinning.name())
        .show_ui(ui, |ui| {
            for m in puppetry_rig::skinning::SkinningMethod::ALL {
                ui.selectable_value(skinning, m, m.name());
            }
        });
}

/// Tone curve, exposure and shading view: the `--tone-mapping`, `--exposure` and
/// `--shading` fields of the shown [`puppetry_session::RenderSpec`]; the weights view shows
/// the selected joint.
fn picture(
    ui: &mut egui::Ui,
    skeleton: &puppetry_rig::Skeleton,
    shown: &mut Shown,
    environments: &[puppetry_session::spec::EnvironmentArg],
) {
    use puppetry_session::gpu::{ShadingView, ToneMapping};
    let settings = &mut shown.settings;
    egui::ComboBox::from_label("Tone mapping")
        .selected_text(settings.tone_mapping.0.name())
        .show_ui(ui, |ui| {
            for t in ToneMapping::ALL {
                ui.selectable_value(&mut settings.tone_mapping.0, t, t.name());
            }
        });
    // `--lights`: studio, the file's punctual lights, or none.
    egui::ComboBox::from_label("Lights")
        .selected_text(settings.lights.0.name())
        .show_ui(ui, |ui| {
            for l in puppetry_session::gpu::LightRig::ALL {
                ui.selectable_value(&mut settings.lights.0, l, l.name());
            }
        });
    let mut exposure = settings.exposure.0;
    let slider = egui::Slider::new(&mut exposure, 1.0 / 64.0..=64.0)
        .logarithmic(true)
        .text("exposure");
    if ui.add(slider).changed()
        && let Ok(e) = puppetry_session::spec::Exposure::new(exposure)
    {
        settings.exposure = e;
    }
    // `--environment`: studio, none, or the file the viewer was started with; the next
    // frame filters the new map (Viewer::encode_view).
    let label = |e: &puppetry_session::spec::EnvironmentArg| {
        let text = e.to_string();
        // Short: the panel keeps its width (window_layout).
        match text.rsplit(['/', '\\']).next() {
            Some(name) if name.len() < text.len() => name.to_owned(),
            _ => text,
        }
    };
    egui::ComboBox::from_label("Environment")
        .selected_text(label(&settings.environment))
        .show_ui(ui, |ui| {
            for e in environments {
                ui.selectable_value(&mut settings.environment, e.clone(), label(e));
            }
        });
    // `--environment-intensity` and `--environment-rotation`, with `--environment`'s map.
    // Short labels: the panel keeps its width (window_layout).
    if settings.environment != puppetry_session::spec::EnvironmentArg::None {
        ui.add(egui::Slider::new(&mut settings.environment_intensity, 0.0..=8.0).text("env ×"))
            .on_hover_text(format!("environment {}: intensity", settings.environment));
        ui.add(egui::Slider::new(&mut settings.environment_rotation, -180.0..=180.0).text("env °"))
            .on_hover_text("environment rotation about +Y, degrees");
    }
    egui::ComboBox::from_label("Shading")
        .selected_text(settings.shading.view.name())
        .show_ui(ui, |ui| {
            for v in ShadingView::ALL {
                ui.selectable_value(&mut settings.shading.view, v, v.name());
            }
        });
    // The weights view shows the selected joint: keep the spec's JOINT in step with it.
    if settings.shading.view.takes_joint() {
        match shown.selected {
            Some(j) => {
                let name = skeleton.name(j).to_owned();
                ui.label(format!("weights of {name}"));
                settings.shading.joint = Some(name);
            }
            None => {
                ui.label("pick a joint (tree or view) to see its weights");
            }
        }
    } else {
        settings.shading.joint = None;
    }
}

/// One slider per morph target of the selected mesh (the mesh the selected node draws,
/// else the first with targets). Moving one pins that mesh's weights (replacing the clip's)
/// until "Back to the clip".
fn morphs(ui: &mut egui::Ui, scene: &mut Scene, shown: &Shown) {
    let Some(ii) = scene.morph_instance(shown.selected) else {
        ui.label("no mesh with morph targets");
        return;
    };
    let count = scene.morph_target_count(ii);
    let asset = &scene.model.asset;
    let inst = &asset.instances[ii];
    let node = inst.joint;
    let Some(mesh) = asset.meshes.get(inst.mesh) else {
        return;
    };
    let mesh_name = if mesh.name.is_empty() {
        format!("mesh {}", inst.mesh)
    } else {
        mesh.name.clone()
    };
    ui.label(format!("{mesh_name} on {}", asset.skeleton.name(node)));
    let mut weights = scene
        .morph_overrides
        .get(&node)
        .cloned()
        .unwrap_or_else(|| {
            let w = shown
                .eval
                .frame
                .weights
                .get(node.get())
                .cloned()
                .unwrap_or_default();
            if w.is_empty() {
                inst.weights.clone().unwrap_or_else(|| mesh.weights.clone())
            } else {
                w
            }
        });
    weights.resize(count, 0.0);
    let mut changed = false;
    for (t, w) in weights.iter_mut().enumerate() {
        let label = mesh
            .target_names
            .get(t)
            .filter(|n| !n.is_empty())
            .cloned()
            .unwrap_or_else(|| format!("target {t}"));
        changed |= ui
            .add(egui::Slider::new(w, 0.0..=1.0).text(label))
            .changed();
    }
    if changed {
        scene.morph_overrides.insert(node, weights);
    }
    if scene.morph_overrides.contains_key(&node) && ui.button("Back to the clip").clicked() {
        scene.morph_overrides.remove(&node);
    }
}

/// `--variant`: the file's own materials or one of its KHR_materials_variants (the viewer
/// applies a change and uploads the model again before the next frame).
fn variant(ui: &mut egui::Ui, variants: &[String], settings: &mut puppetry_session::RenderSpec) {
    egui::ComboBox::from_label("Variant")
        .selected_text(settings.variant.as_deref().unwrap_or("(file's materials)"))
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut settings.variant, None, "(file's materials)");
            for name in variants {
                ui.selectable_value(&mut settings.variant, Some(name.clone()), name);
            }
        });
}

fn camera(ui: &mut egui::Ui, view: &View3d, commands: &mut Vec<Command>) {
    ui.label(
        "Orbit: left drag · Pan: middle or shift drag · Zoom: wheel · F: frame · 1–6: presets",
    );
    ui.horizontal_wrapped(|ui| {
        for n in 1..=6u8 {
            if let Some(p) = preset_for_key(n)
                && ui.button(format!("{n} {p:?}")).clicked()
            {
                commands.push(Command::Preset(p));
            }
        }
        if ui.button("F frame").clicked() {
            commands.push(Command::FrameModel);
        }
    });
    ui.monospace(format!(
        "eye {}\ntarget {}",
        v3(view.camera.eye),
        v3(view.camera.target)
    ));
}

fn stats(ui: &mut egui::Ui, scene: &Scene, shown: &Shown, panels: &PanelState) {
    let avg = panels.mean_frame_ms();
    ui.monospace(format!(
        "frame {avg:.1} ms ({:.0} fps)",
        if avg > 0.0 { 1000.0 / avg } else { 0.0 }
    ));
    let asset = &scene.model.asset;
    ui.monospace(format!("vertices {}", scene.vertex_count()));
    ui.monospace(format!(
        "joints {}  skins {}",
        asset.skeleton.len(),
        asset.skins.len()
    ));
    ui.monospace(format!(
        "clips {}  chains {}",
        asset.clips.len(),
        shown.eval.chains.len()
    ));
    let size = shown.settings.size;
    ui.monospace(format!("view {}x{}", size.width, size.height));
}
