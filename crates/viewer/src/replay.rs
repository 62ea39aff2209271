//! Scripted input: a replay file of mouse and key events, turned into egui input events
//! and injected before the frame they belong to, so they go through exactly the input
//! handling that real window events go through (egui's pointer and key state, which the
//! 3-D view and the panels read).
//!
//! # Format
//! JSON Lines: one JSON object per line; blank lines and lines starting with `#` are
//! skipped. Every object has `frame` (the 0-based frame number the event is injected
//! before) and `event`:
//!
//! | `event`   | fields | meaning |
//! | --- | --- | --- |
//! | `move`    | `x`, `y` (view pixels) or `at` (`"target:NAME"`, `"joint:NAME"`), optional `dx`, `dy` | pointer moves to that point of the 3-D view (origin top-left), offset by `dx`, `dy`; with neither `x`/`y` nor `at`, by `dx`, `dy` from where it is |
//! | `press`   | `button` (`left`, `middle`, `right`; default `left`), optional `shift` | button goes down at the pointer |
//! | `release` | `button`, optional `shift` | button goes up at the pointer |
//! | `wheel`   | `dy` (lines; positive zooms in) | mouse wheel over the pointer |
//! | `key`     | `key` (egui key name: `F`, `P`, `Num1`…`Num6`, `Space`…), optional `shift` | key pressed and released |
//! | `quit`    | — | close the viewer |
//!
//! `at` resolves at injection time: `target:NAME` is the projected IK target of the chain
//! called `NAME` (e.g. `"target:LeftUpperArm..LeftHand"`), `joint:NAME` the projected
//! joint; `dx`/`dy` add a pixel offset. Example — drag a chain's target 40 px right
//! (egui starts a drag once the pointer has moved a few pixels from the press):
//! ```text
//! {"frame": 2, "event": "move", "at": "target:LeftUpperArm..LeftHand"}
//! {"frame": 3, "event": "press", "button": "left"}
//! {"frame": 4, "event": "move", "dx": 20}
//! {"frame": 5, "event": "move", "dx": 20}
//! {"frame": 6, "event": "release", "button": "left"}
//! ```

use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a replay file could not be read.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// The file could not be read.
    #[error("{path}: cannot read replay file: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A line that is not a replay event.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// A mouse button.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Button {
    /// Left (primary).
    #[default]
    Left,
    /// Middle.
    Middle,
    /// Right (secondary).
    Right,
}

impl From<Button> for egui::PointerButton {
    fn from(b: Button) -> Self {
        match b {
            Button::Left => Self::Primary,
            Button::Middle => Self::Middle,
            Button::Right => Self::Secondary,
        }
    }
}

/// One replayed input.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "event", rename_all = "lowercase", deny_unknown_fields)]
pub enum ReplayInput {
    /// Pointer moves.
    Move {
        /// View pixel x (when `at` is absent).
        #[serde(default)]
        x: Option<f32>,
        /// View pixel y (when `at` is absent).
        #[serde(default)]
        y: Option<f32>,
        /// `target:CHAIN` or `joint:NAME`.
        #[serde(default)]
        at: Option<String>,
        /// Offset added, pixels.
        #[serde(default)]
        dx: f32,
        /// Offset added, pixels.
        #[serde(default)]
        dy: f32,
    },
    /// Button down.
    Press {
        /// Which.
        #[serde(default)]
        button: Button,
        /// Shift held.
        #[serde(default)]
        shift: bool,
    },
    /// Button up.
    Release {
        /// Which.
        #[serde(default)]
        button: Button,
        /// Shift held.
        #[serde(default)]
        shift: bool,
    },
    /// Wheel, lines (positive: zoom in).
    Wheel {
        /// Lines.
        dy: f32,
    },
    /// Key press and release.
    Key {
        /// egui key name.
        key: String,
        /// Shift held.
        #[serde(default)]
        shift: bool,
    },
    /// Close the viewer.
    Quit,
}

/// A replay event with its frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayEvent {
    /// Frame number (0-based) the event is injected before.
    pub frame: u64,
    /// The input.
    pub input: ReplayInput,
}

#[derive(Deserialize)]
struct Line {
    frame: u64,
    #[serde(flatten)]
    input: serde_json::Value,
}

/// Parses replay text (see the module doc); `path` names the file in errors. Events are
/// returned sorted by frame, keeping file order within a frame.
///
/// # Errors
/// A line that is not JSON or not a known event, an unknown key name, or a `move`
/// without a position.
pub fn parse(text: &str, path: &Path) -> Result<Vec<ReplayEvent>, ReplayError> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let s = raw.trim();
        if s.is_empty() || s.starts_with('#') {
            continue;
        }
        let err = |message: String| ReplayError::Parse {
            path: path.to_owned(),
            line: i + 1,
            message,
        };
        let line: Line = serde_json::from_str(s).map_err(|e| err(e.to_string()))?;
        let input: ReplayInput =
            serde_json::from_value(line.input).map_err(|e| err(e.to_string()))?;
        match &input {
            ReplayInput::Move { x, y, at, .. } => {
                if x.is_some() != y.is_some() {
                    return Err(err("move needs both x and y (or at, or only dx/dy)".into()));
                }
                if let Some(a) = at
                    && !(a.starts_with("target:") || a.starts_with("joint:"))
                {
                    return Err(err(format!("at {a:?}: use target:CHAIN or joint:NAME")));
                }
            }
            ReplayInput::Key { key, .. } if egui::Key::from_name(key).is_none() => {
                return Err(err(format!(
                    "unknown key {key:?} (egui key names: F, P, Num1, Space, …)"
                )));
            }
            _ => {}
        }
        out.push(ReplayEvent {
            frame: line.frame,
            input,
        });
    }
    out.sort_by_key(|e| e.frame);
    Ok(out)
}

/// Reads and parses a replay file.
///
/// # Errors
/// See [`parse`].
pub fn load(path: &Path) -> Result<Vec<ReplayEvent>, ReplayError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReplayError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse(&text, path)
}

fn modifiers(shift: bool) -> egui::Modifiers {
    if shift {
        egui::Modifiers::SHIFT
    } else {
        egui::Modifiers::NONE
    }
}

/// Turns one replayed input into egui events. `pointer` is the current pointer position
/// in window points (updated by moves); `resolve` maps a `move` to window points (view
/// origin + pixel position, or the projected `at` point) and returns `None` when `at`
/// names nothing.
pub fn to_egui(
    input: &ReplayInput,
    pointer: &mut egui::Pos2,
    resolve: impl Fn(Option<(f32, f32)>, Option<&str>) -> Option<egui::Pos2>,
) -> Vec<egui::Event> {
    match input {
        ReplayInput::Move { x, y, at, dx, dy } => {
            let xy = x.zip(*y);
            if xy.is_none() && at.is_none() {
                *pointer += egui::vec2(*dx, *dy);
                return vec![egui::Event::PointerMoved(*pointer)];
            }
            match resolve(xy, at.as_deref()) {
                Some(p) => {
                    *pointer = p + egui::vec2(*dx, *dy);
                    vec![egui::Event::PointerMoved(*pointer)]
                }
                None => {
                    log::warn!("replay: {at:?} names nothing; move skipped");
                    Vec::new()
                }
            }
        }
        ReplayInput::Press { button, shift } | ReplayInput::Release { button, shift } => {
            vec![egui::Event::PointerButton {
                pos: *pointer,
                button: (*button).into(),
                pressed: matches!(input, ReplayInput::Press { .. }),
                modifiers: modifiers(*shift),
            }]
        }
        ReplayInput::Wheel { dy } => vec![egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Line,
            delta: egui::vec2(0.0, *dy),
            phase: egui::TouchPhase::Move,
            source: egui::MouseWheelSource::Unknown,
            modifiers: egui::Modifiers::NONE,
        }],
        ReplayInput::Key { key, shift } => {
            let Some(k) = egui::Key::from_name(key) else {
                return Vec::new();
            };
            [true, false]
                .into_iter()
                .map(|pressed| egui::Event::Key {
                    key: k,
                    physical_key: Some(k),
                    pressed,
                    repeat: false,
                    modifiers: modifiers(*shift),
                })
                .collect()
        }
        ReplayInput::Quit => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_kind_sorted_by_frame() {
        let text = r#"
# a comment
{"frame": 5, "event": "release"}
{"frame": 1, "event": "move", "x": 10, "y": 20}
{"frame": 2, "event": "move", "at": "target:a..b", "dx": 4}
{"frame": 3, "event": "press", "button": "middle", "shift": true}
{"frame": 4, "event": "wheel", "dy": -2}
{"frame": 4, "event": "key", "key": "F"}
{"frame": 9, "event": "quit"}
"#;
        let ev = parse(text, Path::new("r.jsonl")).unwrap();
        let frames: Vec<u64> = ev.iter().map(|e| e.frame).collect();
        assert_eq!(frames, [1, 2, 3, 4, 4, 5, 9]);
        assert_eq!(
            ev[2].input,
            ReplayInput::Press {
                button: Button::Middle,
                shift: true
            }
        );
        assert_eq!(ev[3].input, ReplayInput::Wheel { dy: -2.0 });
        assert_eq!(
            ev[5].input,
            ReplayInput::Release {
                button: Button::Left,
                shift: false
            }
        );
    }

    #[test]
    fn bad_lines_name_the_line() {
        for (text, want) in [
            ("{\"frame\": 1, \"event\": \"jump\"}", "jump"),
            (
                "{\"frame\": 1, \"event\": \"move\", \"x\": 3}",
                "move needs",
            ),
            (
                "{\"frame\": 1, \"event\": \"key\", \"key\": \"Hyper\"}",
                "unknown key",
            ),
            ("{\"event\": \"quit\"}", "frame"),
            ("not json", "expected"),
            (
                "{\"frame\": 1, \"event\": \"move\", \"at\": \"bone:x\"}",
                "target:CHAIN",
            ),
        ] {
            let e = parse(&format!("\n{text}"), Path::new("r.jsonl"))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("r.jsonl:2: "), "{e}");
            assert!(e.contains(want), "{e} lacks {want}");
        }
    }

    #[test]
    fn events_become_egui_input() {
        let mut pointer = egui::pos2(0.0, 0.0);
        let origin = egui::pos2(100.0, 50.0);
        let resolve = |xy: Option<(f32, f32)>, at: Option<&str>| match (xy, at) {
            (Some((x, y)), _) => Some(origin + egui::vec2(x, y)),
            (_, Some("target:c")) => Some(egui::pos2(7.0, 8.0)),
            _ => None,
        };
        let ev = to_egui(
            &ReplayInput::Move {
                x: Some(10.0),
                y: Some(20.0),
                at: None,
                dx: 1.0,
                dy: 2.0,
            },
            &mut pointer,
            resolve,
        );
        assert_eq!(ev, [egui::Event::PointerMoved(egui::pos2(111.0, 72.0))]);
        let ev = to_egui(
            &ReplayInput::Press {
                button: Button::Left,
                shift: false,
            },
            &mut pointer,
            resolve,
        );
        assert!(
            matches!(ev[0], egui::Event::PointerButton { pos, pressed: true, button: egui::PointerButton::Primary, .. } if pos == egui::pos2(111.0, 72.0))
        );
        let ev = to_egui(
            &ReplayInput::Move {
                x: None,
                y: None,
                at: Some("target:c".into()),
                dx: 0.0,
                dy: 0.0,
            },
            &mut pointer,
            resolve,
        );
        assert_eq!(ev, [egui::Event::PointerMoved(egui::pos2(7.0, 8.0))]);
        let ev = to_egui(
            &ReplayInput::Move {
                x: None,
                y: None,
                at: Some("target:zz".into()),
                dx: 0.0,
                dy: 0.0,
            },
            &mut pointer,
            resolve,
        );
        assert!(ev.is_empty());
        assert_eq!(pointer, egui::pos2(7.0, 8.0));
        let ev = to_egui(
            &ReplayInput::Key {
                key: "F".into(),
                shift: false,
            },
            &mut pointer,
            resolve,
        );
        assert_eq!(ev.len(), 2);
    }
}
