//! A `[joints.NAME]` entry into a [`JointKind`]: the keys its kind takes, the defaults of
//! the ones left out, axes normalised, degrees into radians.

use super::check::Ctx;
use super::raw::RawJoint;
use super::{MAX_ANGLE_DEG, MAX_DH_LENGTH, RigFileError, RigFileProblem};
use crate::JointKind;
use std::ops::Range;

const HINGE_KEYS: &str = "`axis` and `limits_deg`";
const UNIVERSAL_KEYS: &str = "`axes` and `limits_deg`";
const BALL_KEYS: &str = "`swing_deg` and `twist_deg`";
const PRISMATIC_KEYS: &str = "`axis` and `range`";
const NO_KEYS: &str = "no other keys";

impl RawJoint {
    /// The optional keys that are present, with their spans.
    fn present(&self) -> Vec<(&'static str, Range<usize>)> {
        let mut out = Vec::new();
        if let Some(v) = &self.axis {
            out.push(("axis", v.span()));
        }
        if let Some(v) = &self.axes {
            out.push(("axes", v.span()));
        }
        if let Some(v) = &self.limits_deg {
            out.push(("limits_deg", v.span()));
        }
        if let Some(v) = &self.swing_deg {
            out.push(("swing_deg", v.span()));
        }
        if let Some(v) = &self.twist_deg {
            out.push(("twist_deg", v.span()));
        }
        if let Some(v) = &self.range {
            out.push(("range", v.span()));
        }
        out
    }

    pub(super) fn to_kind(&self, ctx: &Ctx<'_>) -> Result<JointKind, RigFileError> {
        let (kind, allowed_keys, allowed): (&'static str, &[&str], &'static str) =
            match self.kind.get_ref().as_str() {
                "hinge" => ("hinge", &["axis", "limits_deg"], HINGE_KEYS),
                "universal" => ("universal", &["axes", "limits_deg"], UNIVERSAL_KEYS),
                "ball" => ("ball", &["swing_deg", "twist_deg"], BALL_KEYS),
                "prismatic" => ("prismatic", &["axis", "range"], PRISMATIC_KEYS),
                "fixed" => ("fixed", &[], NO_KEYS),
                "free" => ("free", &[], NO_KEYS),
                other => {
                    return Err(ctx.at(
                        self.kind.span(),
                        RigFileProblem::UnknownKind {
                            kind: other.to_owned(),
                        },
                    ));
                }
            };
        for (key, span) in self.present() {
            if !allowed_keys.contains(&key) {
                return Err(ctx.at(span, RigFileProblem::KeyNotForKind { kind, key, allowed }));
            }
        }
        let missing = |key| ctx.at(self.kind.span(), RigFileProblem::MissingKey { kind, key });
        let full_turn = [-std::f32::consts::PI, std::f32::consts::PI];
        Ok(match kind {
            "hinge" => {
                let axis = self.axis.as_ref().ok_or_else(|| missing("axis"))?;
                let axis = ctx.axis("axis", axis.get_ref().get(), axis.span())?;
                let [min, max] = match &self.limits_deg {
                    Some(l) => {
                        let [a, b] = ctx.pair_value(
                            "limits_deg",
                            l.get_ref(),
                            l.span(),
                            -MAX_ANGLE_DEG,
                            MAX_ANGLE_DEG,
                        )?;
                        [a.to_radians(), b.to_radians()]
                    }
                    None => full_turn,
                };
                JointKind::Hinge { axis, min, max }
            }
            "universal" => {
                let axes = self.axes.as_ref().ok_or_else(|| missing("axes"))?;
                let [a0, a1] = &axes.get_ref().0;
                let (a0, a1) = (a0.get(), a1.get());
                let a = ctx.axis("axes", a0, axes.span())?;
                let b = ctx.axis("axes", a1, axes.span())?;
                if a.cross(b).length() < 1e-3 {
                    return Err(ctx.at(axes.span(), RigFileProblem::ParallelAxes { a, b }));
                }
                let limits = match &self.limits_deg {
                    Some(l) => {
                        let bad = || {
                            ctx.at(
                                l.span(),
                                RigFileProblem::Toml {
                                    message: "`limits_deg` of a universal joint must be two \
                                              pairs [[min, max], [min, max]], one per axis"
                                        .to_owned(),
                                },
                            )
                        };
                        let arr = l.get_ref().as_array().ok_or_else(bad)?;
                        if arr.len() != 2 {
                            return Err(bad());
                        }
                        let mut out = [[0.0; 2]; 2];
                        for (o, v) in out.iter_mut().zip(arr) {
                            if !v.is_array() {
                                return Err(bad());
                            }
                            let [lo, hi] = ctx.pair_value(
                                "limits_deg",
                                v,
                                l.span(),
                                -MAX_ANGLE_DEG,
                                MAX_ANGLE_DEG,
                            )?;
                            *o = [lo.to_radians(), hi.to_radians()];
                        }
                        out
                    }
                    None => [full_turn; 2],
                };
                JointKind::Universal {
                    axes: [a, b],
                    limits,
                }
            }
            "ball" => {
                let swing = match &self.swing_deg {
                    Some(s) => {
                        let v = ctx.finite("swing_deg", s)?;
                        if !(0.0..=180.0).contains(&v) {
                            return Err(ctx.at(
                                s.span(),
                                RigFileProblem::OutOfRange {
                                    key: "swing_deg",
                                    value: v,
                                    lo: 0.0,
                                    hi: 180.0,
                                },
                            ));
                        }
                        v.to_radians()
                    }
                    None => std::f32::consts::PI,
                };
                let [twist_min, twist_max] = match &self.twist_deg {
                    Some(t) => {
                        let [a, b] =
                            ctx.pair("twist_deg", t.get_ref().get(), t.span(), -180.0, 180.0)?;
                        [a.to_radians(), b.to_radians()]
                    }
                    None => full_turn,
                };
                JointKind::Ball {
                    swing,
                    twist_min,
                    twist_max,
                }
            }
            "prismatic" => {
                let axis = self.axis.as_ref().ok_or_else(|| missing("axis"))?;
                let axis = ctx.axis("axis", axis.get_ref().get(), axis.span())?;
                let range = self.range.as_ref().ok_or_else(|| missing("range"))?;
                let [min, max] = ctx.pair(
                    "range",
                    range.get_ref().get(),
                    range.span(),
                    -MAX_DH_LENGTH,
                    MAX_DH_LENGTH,
                )?;
                JointKind::Prismatic { axis, min, max }
            }
            "fixed" => JointKind::Fixed,
            _ => JointKind::Free,
        })
    }
}
