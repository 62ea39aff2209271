//! The left panel: the joint hierarchy (click to select) and the selected joint's
//! details (local and world transform, joint kind and limits, "chain root/effector").

use super::{PanelState, v3};
use crate::state::{Scene, Shown};
use puppetry_rig::{JointIndex, JointKind};

/// Draws the panel.
pub fn show(ui: &mut egui::Ui, scene: &Scene, shown: &mut Shown, panels: &mut PanelState) {
    ui.heading("Hierarchy");
    let details_h = 230.0;
    egui::ScrollArea::vertical()
        .id_salt("tree")
        .max_height((ui.available_height() - details_h).max(ui.available_height() * 0.5))
        .show(ui, |ui| {
            let skel = &scene.model.asset.skeleton;
            let roots: Vec<JointIndex> = (0..skel.len())
                .map(|j| JointIndex(j as u32))
                .filter(|&j| skel.parent(j).is_none())
                .collect();
            for r in roots {
                tree_node(ui, scene, &mut shown.selected, r);
            }
        });
    ui.separator();
    joint_details(ui, scene, shown, panels);
}

fn tree_node(ui: &mut egui::Ui, scene: &Scene, selected: &mut Option<JointIndex>, j: JointIndex) {
    let skel = &scene.model.asset.skeleton;
    let children: Vec<JointIndex> = skel.children(j).collect();
    let name = format!("{} {}", j.get(), skel.name(j));
    let is_selected = *selected == Some(j);
    if children.is_empty() {
        if ui.selectable_label(is_selected, name).clicked() {
            *selected = Some(j);
        }
        return;
    }
    let id = ui.make_persistent_id(("joint", j.get()));
    egui::collapsing_header::CollapsingState::load_with_default_open(
        ui.ctx(),
        id,
        skel.depth(j) < 6,
    )
    .show_header(ui, |ui| {
        if ui.selectable_label(is_selected, name).clicked() {
            *selected = Some(j);
        }
    })
    .body(|ui| {
        for c in children {
            tree_node(ui, scene, selected, c);
        }
    });
}

fn joint_details(ui: &mut egui::Ui, scene: &Scene, shown: &Shown, panels: &mut PanelState) {
    let skel = &scene.model.asset.skeleton;
    let Some(j) = shown.selected.filter(|j| j.get() < skel.len()) else {
        ui.label("Click a joint in the tree or the view.");
        return;
    };
    ui.strong(skel.name(j));
    ui.label(format!(
        "joint {}  parent {}",
        j.get(),
        skel.parent(j)
            .map_or("none".to_owned(), |p| skel.name(p).to_owned())
    ));
    let frame = &shown.eval.frame;
    if let Some(l) = frame.local.get(j.get()) {
        let (x, y, z) = l.rotation.to_euler(glam::EulerRot::XYZ);
        ui.label("local (parent space):");
        ui.monospace(format!(" T {}", v3(l.translation)));
        ui.monospace(format!(
            " R {:.1}, {:.1}, {:.1}°",
            x.to_degrees(),
            y.to_degrees(),
            z.to_degrees()
        ));
        ui.monospace(format!(" S {}", v3(l.scale)));
    }
    if let Some(m) = frame.world.get(j.get()) {
        let (s, r, t) = m.to_scale_rotation_translation();
        let (x, y, z) = r.to_euler(glam::EulerRot::XYZ);
        ui.label("world:");
        ui.monospace(format!(" T {}", v3(t)));
        ui.monospace(format!(
            " R {:.1}, {:.1}, {:.1}°",
            x.to_degrees(),
            y.to_degrees(),
            z.to_degrees()
        ));
        ui.monospace(format!(" S {}", v3(s)));
    }
    let kind = scene
        .model
        .constraints
        .get(j.get())
        .copied()
        .unwrap_or(JointKind::Free);
    ui.label(format!("{} — {} DOF", kind.name(), kind.dof()));
    ui.monospace(limits_text(&kind));
    ui.horizontal(|ui| {
        if ui.button("Chain root").clicked() {
            panels.pick_root = Some(j);
        }
        if ui.button("Chain effector").clicked() {
            panels.pick_effector = Some(j);
        }
    });
}

fn limits_text(kind: &JointKind) -> String {
    let deg = |r: f32| r.to_degrees();
    match kind {
        JointKind::Hinge { axis, min, max } => format!(
            "axis {}\nangle {:.1}..{:.1}°",
            v3(*axis),
            deg(*min),
            deg(*max)
        ),
        JointKind::Universal { axes, limits } => format!(
            "axis0 {} {:.1}..{:.1}°\naxis1 {} {:.1}..{:.1}°",
            v3(axes[0]),
            deg(limits[0][0]),
            deg(limits[0][1]),
            v3(axes[1]),
            deg(limits[1][0]),
            deg(limits[1][1])
        ),
        JointKind::Ball {
            swing,
            twist_min,
            twist_max,
        } => {
            format!(
                "swing ≤ {:.1}°\ntwist {:.1}..{:.1}°",
                deg(*swing),
                deg(*twist_min),
                deg(*twist_max)
            )
        }
        other => format!("{other:?}"),
    }
}
