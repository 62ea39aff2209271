//! Script call arguments read and checked: strings, quaternions, weights, options maps
//! with only known keys, axes, `[min, max]` ranges, IK iteration counts and tolerances;
//! every failure a runtime error naming the argument.

use super::MAX_IK_ITERATIONS;
use crate::types::{NativeResult, finite_f32, number, runtime_error, vec3_arg};
use glam::{Quat, Vec3};
use rhai::{Dynamic, Map};

/// A string argument, or an error naming `what`.
pub(crate) fn string_arg(value: &Dynamic, what: &str) -> NativeResult<String> {
    if value.is_string() {
        Ok(value.to_string())
    } else {
        Err(runtime_error(format!(
            "{what} must be a string, not {}",
            value.type_name()
        )))
    }
}

/// A quaternion argument, normalized, or an error naming `what`.
pub(super) fn quat_arg(value: &Dynamic, what: &str) -> NativeResult<Quat> {
    match value.clone().try_cast::<Quat>() {
        Some(q) if q.is_finite() && q.length_squared() > 1e-12 => Ok(q.normalize()),
        Some(q) => Err(runtime_error(format!(
            "{what} is not a usable rotation: {q}"
        ))),
        None => Err(runtime_error(format!(
            "{what} must be a quat, not {}",
            value.type_name()
        ))),
    }
}

/// A weight in `[0, 1]`: finite, clamped.
pub(super) fn unit_weight(value: &Dynamic, what: &str) -> NativeResult<f32> {
    Ok(finite_f32(value, what)?.clamp(0.0, 1.0))
}

/// Reads an options map, refusing keys it does not know.
pub(super) struct Options<'a> {
    map: &'a Map,
    function: &'static str,
}

impl<'a> Options<'a> {
    pub(super) fn new(map: &'a Map, function: &'static str, known: &[&str]) -> NativeResult<Self> {
        if let Some(bad) = map.keys().find(|k| !known.contains(&k.as_str())) {
            return Err(runtime_error(format!(
                "{function}: unknown option {:?}; known options are {}",
                bad.as_str(),
                known.join(", ")
            )));
        }
        Ok(Self { map, function })
    }

    pub(super) fn get(&self, key: &str) -> Option<&'a Dynamic> {
        self.map.get(key)
    }

    pub(super) fn f32(&self, key: &str) -> NativeResult<Option<f32>> {
        self.get(key)
            .map(|v| finite_f32(v, &format!("{}: option {key}", self.function)))
            .transpose()
    }

    pub(super) fn vec3(&self, key: &str) -> NativeResult<Option<Vec3>> {
        self.get(key)
            .map(|v| vec3_arg(v, &format!("{}: option {key}", self.function)))
            .transpose()
    }

    pub(super) fn bool(&self, key: &str) -> NativeResult<Option<bool>> {
        self.get(key)
            .map(|v| {
                v.as_bool().map_err(|t| {
                    runtime_error(format!(
                        "{}: option {key} must be true or false, not {t}",
                        self.function
                    ))
                })
            })
            .transpose()
    }

    pub(super) fn string(&self, key: &str) -> NativeResult<Option<String>> {
        self.get(key)
            .map(|v| string_arg(v, &format!("{}: option {key}", self.function)))
            .transpose()
    }
}

/// A unit axis from an options map (`what` names it in messages).
pub(super) fn unit_axis(v: Vec3, what: &str) -> NativeResult<Vec3> {
    let n = v.normalize_or_zero();
    if n == Vec3::ZERO {
        Err(runtime_error(format!("{what} has zero length")))
    } else {
        Ok(n)
    }
}

/// A `[min, max]` pair of numbers.
pub(super) fn range_arg(value: &Dynamic, what: &str) -> NativeResult<[f32; 2]> {
    let items = value
        .clone()
        .into_array()
        .map_err(|t| runtime_error(format!("{what} must be an array [min, max], not {t}")))?;
    if items.len() != 2 {
        return Err(runtime_error(format!(
            "{what} must be an array [min, max], got {} values",
            items.len()
        )));
    }
    let r = [finite_f32(&items[0], what)?, finite_f32(&items[1], what)?];
    if r[0] > r[1] {
        return Err(runtime_error(format!(
            "{what}: min {} is above max {}",
            r[0], r[1]
        )));
    }
    Ok(r)
}

pub(super) fn ordered(min: f32, max: f32, what: &str) -> NativeResult<()> {
    if min > max {
        Err(runtime_error(format!(
            "{what}: min {min} is above max {max}"
        )))
    } else {
        Ok(())
    }
}

/// The argument of `ik_iterations`: a whole number in `1..=MAX_IK_ITERATIONS`.
pub(super) fn iteration_count(count: &Dynamic) -> NativeResult<u32> {
    let n = number(count, "ik_iterations: the count")?;
    if n.fract() != 0.0 || !(1.0..=f64::from(MAX_IK_ITERATIONS)).contains(&n) {
        return Err(runtime_error(format!(
            "ik_iterations: the count must be a whole number in 1..={MAX_IK_ITERATIONS}, got {n}"
        )));
    }
    Ok(n as u32)
}

/// The argument of `ik_tolerance`: finite metres above 0.
pub(super) fn tolerance_metres(metres: &Dynamic) -> NativeResult<f32> {
    let m = finite_f32(metres, "ik_tolerance: the tolerance")?;
    if m <= 0.0 {
        return Err(runtime_error(format!(
            "ik_tolerance: the tolerance must be > 0 metres, got {m}"
        )));
    }
    Ok(m)
}
