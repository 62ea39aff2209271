//! A `[[dh]]` row into a [`DhRow`]: the joint type, θ, d, a, α within their limits and the
//! limits the type takes (`limits_deg` for revolute rows, `range` for prismatic ones).

use super::check::Ctx;
use super::raw::RawDhRow;
use super::{MAX_ANGLE_DEG, MAX_DH_LENGTH, RigFileError, RigFileProblem};
use crate::dh::{DhJoint, DhRow};
use toml::Spanned;

impl RawDhRow {
    pub(super) fn to_row(&self, index: usize, ctx: &Ctx<'_>) -> Result<DhRow, RigFileError> {
        let joint = match self.joint.get_ref().as_str() {
            "revolute" => DhJoint::Revolute,
            "prismatic" => DhJoint::Prismatic,
            other => {
                return Err(ctx.at(
                    self.joint.span(),
                    RigFileProblem::UnknownDhJoint {
                        joint: other.to_owned(),
                    },
                ));
            }
        };
        let num = |key: &'static str, v: &Option<Spanned<f32>>, max: f32| match v {
            Some(v) => ctx.bounded(key, v, -max, max),
            None => Ok(0.0),
        };
        let limits = match (joint, &self.limits_deg, &self.range) {
            (DhJoint::Revolute, Some(l), None) => {
                Some(ctx.deg_pair("limits_deg", l.get_ref().get(), l.span())?)
            }
            (DhJoint::Prismatic, None, Some(r)) => Some(ctx.pair(
                "range",
                r.get_ref().get(),
                r.span(),
                -MAX_DH_LENGTH,
                MAX_DH_LENGTH,
            )?),
            (_, None, None) => None,
            (DhJoint::Revolute, _, Some(r)) => {
                return Err(ctx.at(
                    r.span(),
                    RigFileProblem::KeyNotForKind {
                        kind: "revolute DH",
                        key: "range",
                        allowed: "`limits_deg` (degrees)",
                    },
                ));
            }
            (DhJoint::Prismatic, Some(l), _) => {
                return Err(ctx.at(
                    l.span(),
                    RigFileProblem::KeyNotForKind {
                        kind: "prismatic DH",
                        key: "limits_deg",
                        allowed: "`range` (metres)",
                    },
                ));
            }
        };
        let name = match &self.name {
            Some(n) => ctx.name("a DH row name", n)?,
            None => format!("joint{}", index + 1),
        };
        Ok(DhRow {
            name,
            joint,
            theta: num("theta_deg", &self.theta_deg, MAX_ANGLE_DEG)?.to_radians(),
            d: num("d", &self.d, MAX_DH_LENGTH)?,
            a: num("a", &self.a, MAX_DH_LENGTH)?,
            alpha: num("alpha_deg", &self.alpha_deg, MAX_ANGLE_DEG)?.to_radians(),
            limits,
        })
    }
}
