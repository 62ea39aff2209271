//! `limit(joint, #{...})`: the options map of each joint kind into a [`JointKind`] (angles
//! in degrees, prismatic ranges in metres), refusing unknown kinds and keys.

use super::args::{Options, ordered, range_arg, string_arg, unit_axis};
use crate::types::{NativeResult, runtime_error, vec3_arg};
use puppetry_rig::JointKind;
use rhai::Map;

/// Parses the map of `limit(joint, #{...})` into a joint kind. Angles in degrees,
/// prismatic ranges in metres.
pub(crate) fn parse_limit(map: &Map) -> NativeResult<JointKind> {
    let kind = match map.get("kind") {
        Some(k) => string_arg(k, "limit: kind")?,
        None => {
            return Err(runtime_error(
                "limit: the map needs a kind (hinge, ball, universal, prismatic, fixed or free)",
            ));
        }
    };
    let rad = |d: f32| d.to_radians();
    match kind.as_str() {
        "hinge" => {
            let o = Options::new(map, "limit", &["kind", "axis", "min", "max"])?;
            let axis = o
                .vec3("axis")?
                .ok_or_else(|| runtime_error("limit: a hinge needs an axis"))?;
            let axis = unit_axis(axis, "limit: the hinge axis")?;
            let min = o.f32("min")?.unwrap_or(-180.0);
            let max = o.f32("max")?.unwrap_or(180.0);
            ordered(min, max, "limit: hinge")?;
            Ok(JointKind::Hinge {
                axis,
                min: rad(min),
                max: rad(max),
            })
        }
        "universal" => {
            let o = Options::new(map, "limit", &["kind", "axes", "limits"])?;
            let axes = o
                .get("axes")
                .ok_or_else(|| runtime_error("limit: a universal joint needs axes: [vec3, vec3]"))?
                .clone()
                .into_array()
                .map_err(|t| {
                    runtime_error(format!("limit: axes must be an array of two vec3, not {t}"))
                })?;
            if axes.len() != 2 {
                return Err(runtime_error(format!(
                    "limit: a universal joint needs 2 axes, got {}",
                    axes.len()
                )));
            }
            let a0 = unit_axis(vec3_arg(&axes[0], "limit: axes[0]")?, "limit: axes[0]")?;
            let a1 = unit_axis(vec3_arg(&axes[1], "limit: axes[1]")?, "limit: axes[1]")?;
            let limits = match o.get("limits") {
                Some(l) => {
                    let l = l.clone().into_array().map_err(|t| {
                        runtime_error(format!(
                            "limit: limits must be [[min, max], [min, max]], not {t}"
                        ))
                    })?;
                    if l.len() != 2 {
                        return Err(runtime_error(format!(
                            "limit: a universal joint needs 2 ranges, got {}",
                            l.len()
                        )));
                    }
                    let r0 = range_arg(&l[0], "limit: limits[0]")?;
                    let r1 = range_arg(&l[1], "limit: limits[1]")?;
                    [[rad(r0[0]), rad(r0[1])], [rad(r1[0]), rad(r1[1])]]
                }
                None => [[-std::f32::consts::PI, std::f32::consts::PI]; 2],
            };
            Ok(JointKind::Universal {
                axes: [a0, a1],
                limits,
            })
        }
        "ball" => {
            let o = Options::new(map, "limit", &["kind", "swing", "twist_min", "twist_max"])?;
            let swing = o.f32("swing")?.unwrap_or(180.0);
            if !(0.0..=180.0).contains(&swing) {
                return Err(runtime_error(format!(
                    "limit: swing must be in [0, 180] degrees, got {swing}"
                )));
            }
            let twist_min = o.f32("twist_min")?.unwrap_or(-180.0);
            let twist_max = o.f32("twist_max")?.unwrap_or(180.0);
            ordered(twist_min, twist_max, "limit: ball twist")?;
            Ok(JointKind::Ball {
                swing: rad(swing),
                twist_min: rad(twist_min),
                twist_max: rad(twist_max),
            })
        }
        "prismatic" => {
            let o = Options::new(map, "limit", &["kind", "axis", "min", "max"])?;
            let axis = o
                .vec3("axis")?
                .ok_or_else(|| runtime_error("limit: a prismatic joint needs an axis"))?;
            let axis = unit_axis(axis, "limit: the prismatic axis")?;
            let min = o
                .f32("min")?
                .ok_or_else(|| runtime_error("limit: a prismatic joint needs min (metres)"))?;
            let max = o
                .f32("max")?
                .ok_or_else(|| runtime_error("limit: a prismatic joint needs max (metres)"))?;
            ordered(min, max, "limit: prismatic")?;
            Ok(JointKind::Prismatic { axis, min, max })
        }
        "fixed" => {
            Options::new(map, "limit", &["kind"])?;
            Ok(JointKind::Fixed)
        }
        "free" => {
            Options::new(map, "limit", &["kind"])?;
            Ok(JointKind::Free)
        }
        other => Err(runtime_error(format!(
            "limit: unknown kind {other:?}; use hinge, ball, universal, prismatic, fixed or free"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn limit_maps_become_joint_kinds() {
        let engine = crate::engine::sandboxed_engine(&crate::Limits::default());
        let map: Map = engine
            .eval("#{ kind: \"hinge\", axis: vec3(0, 0, 2), min: -150.0, max: 0 }")
            .unwrap();
        let kind = parse_limit(&map).unwrap();
        let JointKind::Hinge { axis, min, max } = kind else {
            panic!("{kind:?}")
        };
        assert_eq!(axis, Vec3::Z);
        assert!((min + 150f32.to_radians()).abs() < 1e-6);
        assert_eq!(max, 0.0);

        let map: Map = engine
            .eval("#{ kind: \"ball\", swing: 45, twist_min: -10, twist_max: 20 }")
            .unwrap();
        assert_eq!(
            parse_limit(&map).unwrap(),
            JointKind::Ball {
                swing: 45f32.to_radians(),
                twist_min: (-10f32).to_radians(),
                twist_max: 20f32.to_radians()
            }
        );
        let map: Map = engine
            .eval("#{ kind: \"universal\", axes: [vec3(1, 0, 0), [0, 0, 1]], limits: [[-60, 60], [-30, 30]] }")
            .unwrap();
        let JointKind::Universal { axes, limits } = parse_limit(&map).unwrap() else {
            panic!()
        };
        assert_eq!(axes, [Vec3::X, Vec3::Z]);
        assert!((limits[1][0] + 30f32.to_radians()).abs() < 1e-6);
        let map: Map = engine
            .eval("#{ kind: \"prismatic\", axis: vec3(1, 0, 0), min: 0.0, max: 0.5 }")
            .unwrap();
        assert_eq!(
            parse_limit(&map).unwrap(),
            JointKind::Prismatic {
                axis: Vec3::X,
                min: 0.0,
                max: 0.5
            }
        );

        for (src, needle) in [
            ("#{ kind: \"hinge\" }", "needs an axis"),
            ("#{ kind: \"hinge\", axis: vec3(0, 0, 0) }", "zero length"),
            (
                "#{ kind: \"hinge\", axis: vec3(0, 0, 1), min: 10, max: -10 }",
                "above max",
            ),
            (
                "#{ kind: \"hinge\", axis: vec3(0, 0, 1), mni: 10 }",
                "unknown option \"mni\"",
            ),
            ("#{ kind: \"elbow\" }", "unknown kind"),
            ("#{ axis: vec3(0, 0, 1) }", "needs a kind"),
            ("#{ kind: \"ball\", swing: 200 }", "swing must be in"),
            (
                "#{ kind: \"prismatic\", axis: vec3(1, 0, 0), min: 0 }",
                "needs max",
            ),
        ] {
            let map: Map = engine.eval(src).unwrap();
            let err = parse_limit(&map).unwrap_err().to_string();
            assert!(err.contains(needle), "{src}: {err}");
        }
    }
}
