//! IK requests as written on the command line and in suites:
//! `ROOT..EFFECTOR=X,Y,Z[@QX,QY,QZ,QW]` (joint names; world-space target position,
//! optional world orientation as a quaternion).

use glam::{Quat, Vec3};
use thiserror::Error;

/// One IK request, unresolved (joint names only).
#[derive(Clone, Debug, PartialEq)]
pub struct IkSpec {
    /// Name of the chain's first joint.
    pub root: String,
    /// Name of the effector joint.
    pub effector: String,
    /// World-space target position, metres.
    pub position: Vec3,
    /// World-space target orientation, if given (normalised).
    pub orientation: Option<Quat>,
}

/// Why an IK request could not be read.
#[derive(Debug, Error, PartialEq)]
pub enum IkSpecError {
    /// No `=` between the chain and the target.
    #[error("`{0}`: expected ROOT..EFFECTOR=X,Y,Z[@QX,QY,QZ,QW]")]
    Shape(String),
    /// No `..` between the joint names.
    #[error("`{0}`: the chain must be written ROOT..EFFECTOR")]
    Chain(String),
    /// A number that does not parse or is not finite.
    #[error("`{spec}`: `{text}` is not a finite number")]
    Number {
        /// The whole request.
        spec: String,
        /// The bad number.
        text: String,
    },
    /// The wrong count of numbers.
    #[error("`{spec}`: the {what} needs {expected} numbers, got {got}")]
    Count {
        /// The whole request.
        spec: String,
        /// "position" or "orientation".
        what: &'static str,
        /// Numbers expected.
        expected: usize,
        /// Numbers given.
        got: usize,
    },
    /// A zero quaternion.
    #[error("`{0}`: the orientation quaternion has zero length")]
    ZeroQuat(String),
}

fn numbers(
    spec: &str,
    text: &str,
    what: &'static str,
    expected: usize,
) -> Result<Vec<f32>, IkSpecError> {
    let values: Vec<f32> = text
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| IkSpecError::Number {
                    spec: spec.to_owned(),
                    text: t.trim().to_owned(),
                })
        })
        .collect::<Result<_, _>>()?;
    if values.len() != expected {
        return Err(IkSpecError::Count {
            spec: spec.to_owned(),
            what,
            expected,
            got: values.len(),
        });
    }
    Ok(values)
}

impl std::str::FromStr for IkSpec {
    type Err = IkSpecError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let (chain, target) = spec
            .rsplit_once('=')
            .ok_or_else(|| IkSpecError::Shape(spec.to_owned()))?;
        let (root, effector) = chain
            .split_once("..")
            .filter(|(r, e)| !r.is_empty() && !e.is_empty())
            .ok_or_else(|| IkSpecError::Chain(spec.to_owned()))?;
        let (pos, rot) = match target.split_once('@') {
            Some((p, r)) => (p, Some(r)),
            None => (target, None),
        };
        let p = numbers(spec, pos, "position", 3)?;
        let orientation = match rot {
            Some(r) => {
                let q = numbers(spec, r, "orientation", 4)?;
                let q = Quat::from_xyzw(q[0], q[1], q[2], q[3]);
                if q.length_squared() < 1e-12 {
                    return Err(IkSpecError::ZeroQuat(spec.to_owned()));
                }
                Some(q.normalize())
            }
            None => None,
        };
        Ok(Self {
            root: root.to_owned(),
            effector: effector.to_owned(),
            position: Vec3::new(p[0], p[1], p[2]),
            orientation,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_position_and_orientation() {
        let s: IkSpec = "Shoulder..Hand=0.5,1.25,-2".parse().expect("valid");
        assert_eq!(s.root, "Shoulder");
        assert_eq!(s.effector, "Hand");
        assert_eq!(s.position, Vec3::new(0.5, 1.25, -2.0));
        assert_eq!(s.orientation, None);
        let s: IkSpec = "a..b=1,2,3@0,0,2,0".parse().expect("valid");
        assert_eq!(s.orientation, Some(Quat::from_xyzw(0.0, 0.0, 1.0, 0.0)));
    }

    #[test]
    fn rejects_malformed_requests() {
        for bad in [
            "Hand=1,2,3",
            "..Hand=1,2,3",
            "a..b",
            "a..b=1,2",
            "a..b=1,2,x",
            "a..b=1,NaN,3",
            "a..b=1,inf,3",
            "a..b=1,2,3@0,0,0",
            "a..b=1,2,3@0,0,0,0",
        ] {
            assert!(bad.parse::<IkSpec>().is_err(), "{bad} should not parse");
        }
    }
}
