//! The top bar: the path field with Open and Browse…, Demo, Reload, Screenshot, and the
//! newest message (all of them on hover).

use super::PanelState;
use crate::state::{Command, Messages};
use egui::Color32;
use std::path::{Path, PathBuf};

/// Draws the bar.
pub fn show(
    ui: &mut egui::Ui,
    panels: &mut PanelState,
    log: &Messages,
    commands: &mut Vec<Command>,
) {
    ui.horizontal_centered(|ui| {
        ui.label("File:");
        let r = ui.add(
            egui::TextEdit::singleline(&mut panels.path_text)
                .desired_width(300.0)
                .hint_text("model .glb/.gltf, rig .toml or script .rhai"),
        );
        let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        if ui.button("Open").clicked() || enter {
            commands.push(Command::Open(PathBuf::from(panels.path_text.trim())));
        }
        if ui
            .button("Browse…")
            .on_hover_text("a native file dialog (XDG portal, else zenity)")
            .clicked()
        {
            commands.push(Command::Browse);
        }
        if ui.button("Demo").clicked() {
            commands.push(Command::OpenDemo);
        }
        if ui.button("Reload").clicked() {
            commands.push(Command::Reload);
        }
        if ui.button("Screenshot (P)").clicked() {
            commands.push(Command::Screenshot);
        }
        if let Some((err, m)) = log.last() {
            let color = if *err {
                Color32::from_rgb(255, 110, 90)
            } else {
                Color32::from_rgb(140, 200, 140)
            };
            ui.colored_label(color, m).on_hover_text(
                log.iter()
                    .map(|(_, m)| m.as_str())
                    .collect::<Vec<_>>()
                    .join("\n"),
            );
        }
    });
}

/// Asks for a file with the desktop's file dialog, starting next to `current`. Blocks the
/// UI while the dialog is up, as native dialogs do.
#[must_use]
pub fn browse(current: Option<&Path>) -> Option<PathBuf> {
    let mut dialog = rfd::FileDialog::new()
        .set_title("Open a model, rig file or script")
        .add_filter("puppetry files", &["glb", "gltf", "bvh", "toml", "rhai"])
        .add_filter("glTF models", &["glb", "gltf"])
        .add_filter("BVH motion capture", &["bvh"])
        .add_filter("rig files", &["toml"])
        .add_filter("scripts", &["rhai"]);
    if let Some(dir) = current.and_then(Path::parent) {
        dialog = dialog.set_directory(dir);
    }
    dialog.pick_file()
}
