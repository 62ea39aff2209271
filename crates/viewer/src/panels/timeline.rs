//! The timeline: play/pause, the time, and a scrubber with the current clip's key ticks.

use crate::state::Scene;
use egui::{Color32, Pos2, Sense, Stroke, Vec2};

/// Draws the timeline.
pub fn show(ui: &mut egui::Ui, scene: &mut Scene) {
    let d = scene.duration();
    let p = &mut scene.playback;
    ui.horizontal(|ui| {
        if ui
            .button(if p.playing { "Pause" } else { "Play" })
            .clicked()
        {
            p.playing = !p.playing;
        }
        if scene.script.is_some() {
            // A script's time runs on past its clips' ends (it loops them itself).
            ui.monospace(format!("{:7.3} s script time", p.time));
        } else {
            ui.monospace(format!("{:7.3} / {:.3} s", p.time, d));
            if let Some(c) = scene.current_clip {
                ui.label(&scene.model.asset.clips[c].name);
            }
        }
    });
    let width = ui.available_width();
    let (rect, resp) = ui.allocate_exact_size(Vec2::new(width, 28.0), Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, Color32::from_gray(40));
    if d <= 0.0 {
        return;
    }
    let x_of = |t: f32| rect.left() + (t / d).clamp(0.0, 1.0) * rect.width();
    if let Some(c) = scene.current_clip {
        for t in scene.key_times(c) {
            let x = x_of(t);
            painter.line_segment(
                [
                    Pos2::new(x, rect.bottom() - 8.0),
                    Pos2::new(x, rect.bottom()),
                ],
                Stroke::new(1.0, Color32::from_gray(150)),
            );
        }
    }
    let p = &mut scene.playback;
    if let Some(pos) = resp.interact_pointer_pos()
        && (resp.dragged() || resp.clicked())
    {
        p.time = ((pos.x - rect.left()) / rect.width()).clamp(0.0, 1.0) * d;
    }
    let x = x_of(p.time);
    painter.line_segment(
        [Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
        Stroke::new(2.0, Color32::from_rgb(255, 180, 40)),
    );
}
