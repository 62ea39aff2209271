//! The value types a script sees: `vec3` (a [`glam::Vec3`]), `quat` (a [`glam::Quat`]) and
//! a few numeric helpers Rhai lacks (`clamp`, `lerp`, `deg`, `rad`, `smoothstep`).
//!
//! Rhai numbers are `f64` (`FLOAT`) or `i64` (`INT`); every function here takes either for a
//! number, so `vec3(0, 1, 0)` and `vec3(0.0, 1.0, 0.0)` are the same. Angles in the script
//! API are **degrees**; positions are metres.

use glam::{EulerRot, Quat, Vec3};
use rhai::{Dynamic, Engine, EvalAltResult, FLOAT, INT, Position};

/// Result type of native functions registered with Rhai.
pub(crate) type NativeResult<T> = Result<T, Box<EvalAltResult>>;

/// A runtime error raised from a native function; Rhai fills in the call position.
pub(crate) fn runtime_error(message: impl Into<String>) -> Box<EvalAltResult> {
    Box::new(EvalAltResult::ErrorRuntime(
        Dynamic::from(message.into()),
        Position::NONE,
    ))
}

/// A number argument (INT or FLOAT) as `f64`, or an error naming `what`.
pub(crate) fn number(value: &Dynamic, what: &str) -> NativeResult<f64> {
    if let Ok(f) = value.as_float() {
        Ok(f)
    } else if let Ok(i) = value.as_int() {
        Ok(i as f64)
    } else {
        Err(runtime_error(format!(
            "{what} must be a number, not {}",
            value.type_name()
        )))
    }
}

/// A finite number argument as `f32`, or an error naming `what`.
pub(crate) fn finite_f32(value: &Dynamic, what: &str) -> NativeResult<f32> {
    let v = number(value, what)?;
    let f = v as f32;
    if f.is_finite() {
        Ok(f)
    } else {
        Err(runtime_error(format!("{what} must be finite, got {v}")))
    }
}

/// A `vec3` argument, also accepting an array of three numbers, or an error naming `what`.
pub(crate) fn vec3_arg(value: &Dynamic, what: &str) -> NativeResult<Vec3> {
    if let Some(v) = value.clone().try_cast::<Vec3>() {
        return finite_vec3(v, what);
    }
    if value.is_array() {
        let items = value.clone().into_array().unwrap_or_default();
        if items.len() == 3 {
            let v = Vec3::new(
                finite_f32(&items[0], what)?,
                finite_f32(&items[1], what)?,
                finite_f32(&items[2], what)?,
            );
            return Ok(v);
        }
        return Err(runtime_error(format!(
            "{what} must be a vec3 or an array of 3 numbers, got an array of {}",
            items.len()
        )));
    }
    Err(runtime_error(format!(
        "{what} must be a vec3, not {}",
        value.type_name()
    )))
}

/// Checks that every component is finite.
pub(crate) fn finite_vec3(v: Vec3, what: &str) -> NativeResult<Vec3> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(runtime_error(format!("{what} must be finite, got {v}")))
    }
}

fn vec_from(x: &Dynamic, y: &Dynamic, z: &Dynamic) -> NativeResult<Vec3> {
    Ok(Vec3::new(
        number(x, "vec3 x")? as f32,
        number(y, "vec3 y")? as f32,
        number(z, "vec3 z")? as f32,
    ))
}

fn quat_from(x: &Dynamic, y: &Dynamic, z: &Dynamic, w: &Dynamic) -> NativeResult<Quat> {
    let q = Quat::from_xyzw(
        number(x, "quat x")? as f32,
        number(y, "quat y")? as f32,
        number(z, "quat z")? as f32,
        number(w, "quat w")? as f32,
    );
    let len = q.length();
    if !len.is_finite() || len < 1e-12 {
        return Err(runtime_error(format!(
            "quat({}, {}, {}, {}) cannot be normalized",
            q.x, q.y, q.z, q.w
        )));
    }
    Ok(q / len)
}

fn quat_axis_angle(axis: Vec3, degrees: &Dynamic) -> NativeResult<Quat> {
    let angle = number(degrees, "quat_axis_angle angle")? as f32;
    let axis = axis.normalize_or_zero();
    if axis == Vec3::ZERO {
        return Err(runtime_error("quat_axis_angle: the axis has zero length"));
    }
    if !angle.is_finite() {
        return Err(runtime_error(format!(
            "quat_axis_angle: the angle must be finite, got {angle}"
        )));
    }
    Ok(Quat::from_axis_angle(axis, angle.to_radians()))
}

fn fmt_vec3(v: &mut Vec3) -> String {
    format!("vec3({}, {}, {})", v.x, v.y, v.z)
}

fn fmt_quat(q: &mut Quat) -> String {
    format!("quat({}, {}, {}, {})", q.x, q.y, q.z, q.w)
}

/// Registers `vec3`, `quat` and the numeric helpers on `engine`.
pub(crate) fn register(engine: &mut Engine) {
    register_numbers(engine);
    register_vec3(engine);
    register_quat(engine);
}

fn register_numbers(engine: &mut Engine) {
    engine
        .register_fn(
            "clamp",
            |x: Dynamic, lo: Dynamic, hi: Dynamic| -> NativeResult<FLOAT> {
                let (x, lo, hi) = (
                    number(&x, "clamp value")?,
                    number(&lo, "clamp lower bound")?,
                    number(&hi, "clamp upper bound")?,
                );
                if lo > hi {
                    return Err(runtime_error(format!(
                        "clamp: lower bound {lo} is above upper bound {hi}"
                    )));
                }
                Ok(x.clamp(lo, hi))
            },
        )
        .register_fn(
            "lerp",
            |a: FLOAT, b: FLOAT, t: Dynamic| -> NativeResult<FLOAT> {
                let t = number(&t, "lerp t")?;
                Ok(a + (b - a) * t)
            },
        )
        .register_fn(
            "smoothstep",
            |e0: Dynamic, e1: Dynamic, x: Dynamic| -> NativeResult<FLOAT> {
                let (e0, e1, x) = (
                    number(&e0, "smoothstep edge0")?,
                    number(&e1, "smoothstep edge1")?,
                    number(&x, "smoothstep x")?,
                );
                if e0 == e1 {
                    return Ok(if x < e0 { 0.0 } else { 1.0 });
                }
                let s = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
                Ok(s * s * (3.0 - 2.0 * s))
            },
        )
        .register_fn("deg", |r: Dynamic| -> NativeResult<FLOAT> {
            Ok(number(&r, "deg")?.to_degrees())
        })
        .register_fn("rad", |d: Dynamic| -> NativeResult<FLOAT> {
            Ok(number(&d, "rad")?.to_radians())
        });
    // Rhai's trigonometry takes FLOAT only; let `sin(1)` work too.
    for (name, f) in [
        ("sin", f64::sin as fn(f64) -> f64),
        ("cos", f64::cos),
        ("tan", f64::tan),
        ("sqrt", f64::sqrt),
    ] {
        engine.register_fn(name, move |x: INT| -> FLOAT { f(x as f64) });
    }
}

fn register_vec3(engine: &mut Engine) {
    engine
        .register_type_with_name::<Vec3>("vec3")
        .register_fn("vec3", || Vec3::ZERO)
        .register_fn("vec3", |x: Dynamic, y: Dynamic, z: Dynamic| {
            vec_from(&x, &y, &z)
        })
        .register_get_set(
            "x",
            |v: &mut Vec3| v.x as FLOAT,
            |v: &mut Vec3, x: FLOAT| v.x = x as f32,
        )
        .register_get_set(
            "y",
            |v: &mut Vec3| v.y as FLOAT,
            |v: &mut Vec3, y: FLOAT| v.y = y as f32,
        )
        .register_get_set(
            "z",
            |v: &mut Vec3| v.z as FLOAT,
            |v: &mut Vec3, z: FLOAT| v.z = z as f32,
        )
        .register_set("x", |v: &mut Vec3, x: INT| v.x = x as f32)
        .register_set("y", |v: &mut Vec3, y: INT| v.y = y as f32)
        .register_set("z", |v: &mut Vec3, z: INT| v.z = z as f32)
        .register_fn("+", |a: Vec3, b: Vec3| a + b)
        .register_fn("-", |a: Vec3, b: Vec3| a - b)
        .register_fn("-", |a: Vec3| -a)
        .register_fn("*", |a: Vec3, b: Vec3| a * b)
        .register_fn("*", |a: Vec3, s: FLOAT| a * s as f32)
        .register_fn("*", |s: FLOAT, a: Vec3| a * s as f32)
        .register_fn("*", |a: Vec3, s: INT| a * s as f32)
        .register_fn("*", |s: INT, a: Vec3| a * s as f32)
        .register_fn("/", |a: Vec3, s: FLOAT| a / s as f32)
        .register_fn("/", |a: Vec3, s: INT| a / s as f32)
        .register_fn("==", |a: Vec3, b: Vec3| a == b)
        .register_fn("!=", |a: Vec3, b: Vec3| a != b)
        .register_fn("length", |v: Vec3| v.length() as FLOAT)
        .register_fn("normalize", |v: Vec3| v.normalize_or_zero())
        .register_fn("dot", |a: Vec3, b: Vec3| a.dot(b) as FLOAT)
        .register_fn("cross", |a: Vec3, b: Vec3| a.cross(b))
        .register_fn("distance", |a: Vec3, b: Vec3| a.distance(b) as FLOAT)
        .register_fn(
            "lerp",
            |a: Vec3, b: Vec3, t: Dynamic| -> NativeResult<Vec3> {
                Ok(a.lerp(b, number(&t, "lerp t")? as f32))
            },
        )
        .register_fn("to_string", fmt_vec3)
        .register_fn("to_debug", fmt_vec3);
}

fn register_quat(engine: &mut Engine) {
    engine
        .register_type_with_name::<Quat>("quat")
        .register_fn("quat", || Quat::IDENTITY)
        .register_fn("quat", |x: Dynamic, y: Dynamic, z: Dynamic, w: Dynamic| {
            quat_from(&x, &y, &z, &w)
        })
        .register_fn("quat_axis_angle", |axis: Vec3, deg: Dynamic| {
            quat_axis_angle(axis, &deg)
        })
        .register_fn(
            "quat_euler",
            |x: Dynamic, y: Dynamic, z: Dynamic| -> NativeResult<Quat> {
                let (x, y, z) = (
                    number(&x, "quat_euler x")? as f32,
                    number(&y, "quat_euler y")? as f32,
                    number(&z, "quat_euler z")? as f32,
                );
                Ok(Quat::from_euler(
                    EulerRot::XYZ,
                    x.to_radians(),
                    y.to_radians(),
                    z.to_radians(),
                ))
            },
        )
        .register_fn(
            "quat_from_to",
            |from: Vec3, to: Vec3| -> NativeResult<Quat> {
                let (a, b) = (from.normalize_or_zero(), to.normalize_or_zero());
                if a == Vec3::ZERO || b == Vec3::ZERO {
                    return Err(runtime_error("quat_from_to: a direction has zero length"));
                }
                Ok(Quat::from_rotation_arc(a, b))
            },
        )
        .register_get("x", |q: &mut Quat| q.x as FLOAT)
        .register_get("y", |q: &mut Quat| q.y as FLOAT)
        .register_get("z", |q: &mut Quat| q.z as FLOAT)
        .register_get("w", |q: &mut Quat| q.w as FLOAT)
        .register_fn("*", |a: Quat, b: Quat| (a * b).normalize())
        .register_fn("*", |q: Quat, v: Vec3| q * v)
        .register_fn("==", |a: Quat, b: Quat| a == b)
        .register_fn("!=", |a: Quat, b: Quat| a != b)
        .register_fn("inverse", |q: Quat| q.inverse())
        .register_fn("normalize", |q: Quat| q.normalize())
        .register_fn("dot", |a: Quat, b: Quat| a.dot(b) as FLOAT)
        .register_fn("angle", |q: Quat| {
            // The rotation angle in degrees, in [0, 180].
            let (_, angle) = q.to_axis_angle();
            let a = angle.to_degrees();
            (if a > 180.0 { 360.0 - a } else { a }) as FLOAT
        })
        .register_fn("axis", |q: Quat| q.to_axis_angle().0)
        .register_fn(
            "slerp",
            |a: Quat, b: Quat, t: Dynamic| -> NativeResult<Quat> {
                Ok(a.slerp(b, number(&t, "slerp t")? as f32).normalize())
            },
        )
        .register_fn("to_string", fmt_quat)
        .register_fn("to_debug", fmt_quat);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn engine() -> Engine {
        crate::engine::sandboxed_engine(&crate::Limits::default())
    }

    #[test]
    fn vec3_arithmetic_mixes_ints_and_floats() {
        let e = engine();
        let v: Vec3 = e
            .eval("let a = vec3(1, 2.0, 3); let b = vec3(0.5, 0, -1); 2 * (a + b) - b * 0.5")
            .unwrap();
        assert_eq!(v, Vec3::new(2.75, 4.0, 4.5));
        let v: Vec3 = e
            .eval("let a = vec3(1, 2, 3); a.x = 5; a.y = 0.5; a")
            .unwrap();
        assert_eq!(v, Vec3::new(5.0, 0.5, 3.0));
        let d: f64 = e
            .eval("dot(vec3(1, 2, 3), vec3(4, 5, 6)) + vec3(3, 4, 0).length()")
            .unwrap();
        assert_eq!(d, 37.0);
        let c: Vec3 = e.eval("cross(vec3(1, 0, 0), vec3(0, 1, 0))").unwrap();
        assert_eq!(c, Vec3::Z);
        let n: Vec3 = e.eval("normalize(vec3(0, 0, 0))").unwrap();
        assert_eq!(n, Vec3::ZERO);
        let l: Vec3 = e.eval("lerp(vec3(0, 0, 0), vec3(2, 4, 6), 0.25)").unwrap();
        assert_eq!(l, Vec3::new(0.5, 1.0, 1.5));
        let s: String = e.eval("`${vec3(1, 2, 3)}`").unwrap();
        assert_eq!(s, "vec3(1, 2, 3)");
    }

    #[test]
    fn quat_axis_angle_is_in_degrees() {
        let e = engine();
        let v: Vec3 = e
            .eval("quat_axis_angle(vec3(0, 0, 1), 90) * vec3(1, 0, 0)")
            .unwrap();
        assert!((v - Vec3::Y).length() < 1e-6, "{v}");
        let a: f64 = e
            .eval("angle(quat_axis_angle(vec3(0, 1, 0), -30.0))")
            .unwrap();
        assert!((a - 30.0).abs() < 1e-4, "{a}");
        let q: Quat = e.eval("quat(0, 0, 0, 2)").unwrap();
        assert_eq!(q, Quat::IDENTITY);
        let err = e.eval::<Quat>("quat(0, 0, 0, 0)").unwrap_err();
        assert!(err.to_string().contains("cannot be normalized"), "{err}");
        let err = e
            .eval::<Quat>("quat_axis_angle(vec3(0, 0, 0), 10)")
            .unwrap_err();
        assert!(err.to_string().contains("zero length"), "{err}");
    }

    #[test]
    fn numeric_helpers() {
        let e = engine();
        assert_eq!(e.eval::<f64>("clamp(1.5, 0.0, 1.0)").unwrap(), 1.0);
        assert_eq!(e.eval::<f64>("clamp(-2, 0, 1)").unwrap(), 0.0);
        assert_eq!(e.eval::<f64>("lerp(1.0, 3.0, 0.5)").unwrap(), 2.0);
        assert_eq!(e.eval::<f64>("smoothstep(0, 1, 0.5)").unwrap(), 0.5);
        assert!((e.eval::<f64>("deg(PI())").unwrap() - 180.0).abs() < 1e-12);
        assert_eq!(e.eval::<f64>("sin(0)").unwrap(), 0.0);
        assert!(e.eval::<f64>("clamp(0, 1, 0)").is_err());
    }
}
