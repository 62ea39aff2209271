//! Checks of one value at a time — finite, inside its range, a name within
//! [`MAX_NAME_LEN`], an axis with a direction, an ordered `[min, max]` pair, a section
//! within its entry limit — each failure a [`RigFileError`] at the value's span.

use super::location::LineIndex;
use super::{Location, MAX_ANGLE_DEG, MAX_NAME_LEN, RigFileError, RigFileProblem};
use glam::Vec3;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

/// Builds errors at spans of one file.
pub(super) struct Ctx<'a> {
    pub(super) lines: LineIndex<'a>,
    pub(super) path: &'a Path,
}

impl Ctx<'_> {
    pub(super) fn at(&self, span: Range<usize>, problem: RigFileProblem) -> RigFileError {
        RigFileError {
            path: self.path.to_path_buf(),
            location: self.loc(span),
            problem,
        }
    }

    /// At most `max` entries; the error points at the first one past the limit, in file
    /// order.
    pub(super) fn count(
        &self,
        what: &'static str,
        spans: impl ExactSizeIterator<Item = Range<usize>>,
        max: usize,
    ) -> Result<(), RigFileError> {
        let count = spans.len();
        if count <= max {
            return Ok(());
        }
        let mut starts: Vec<usize> = spans.map(|s| s.start).collect();
        starts.sort_unstable();
        let start = starts.get(max).copied().unwrap_or(0);
        Err(self.at(start..start, RigFileProblem::TooMany { what, count, max }))
    }

    pub(super) fn loc(&self, span: Range<usize>) -> Location {
        self.lines.locate(span.start)
    }

    pub(super) fn finite(&self, key: &'static str, v: &Spanned<f32>) -> Result<f32, RigFileError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.at(v.span(), RigFileProblem::NotFinite { key, value: x }))
        }
    }

    /// A finite number inside `lo..=hi`.
    pub(super) fn bounded(
        &self,
        key: &'static str,
        v: &Spanned<f32>,
        lo: f32,
        hi: f32,
    ) -> Result<f32, RigFileError> {
        let x = self.finite(key, v)?;
        if x < lo || x > hi {
            return Err(self.at(
                v.span(),
                RigFileProblem::OutOfRange {
                    key,
                    value: x,
                    lo,
                    hi,
                },
            ));
        }
        Ok(x)
    }

    /// A name of at most [`MAX_NAME_LEN`] bytes.
    pub(super) fn name(
        &self,
        what: &'static str,
        name: &Spanned<String>,
    ) -> Result<String, RigFileError> {
        let len = name.get_ref().len();
        if len > MAX_NAME_LEN {
            return Err(self.at(
                name.span(),
                RigFileProblem::NameTooLong {
                    what,
                    len,
                    max: MAX_NAME_LEN,
                },
            ));
        }
        Ok(name.get_ref().clone())
    }

    pub(super) fn axis(
        &self,
        key: &'static str,
        v: [f32; 3],
        span: Range<usize>,
    ) -> Result<Vec3, RigFileError> {
        if let Some(&bad) = v.iter().find(|x| !x.is_finite()) {
            return Err(self.at(span, RigFileProblem::NotFinite { key, value: bad }));
        }
        let a = Vec3::from_array(v);
        let len = a.length();
        if len <= 1e-6 {
            return Err(self.at(span, RigFileProblem::ZeroAxis { key }));
        }
        Ok(a / len)
    }

    /// `[min, max]` in the key's units, finite, ordered, inside `lo..=hi`.
    pub(super) fn pair(
        &self,
        key: &'static str,
        v: [f32; 2],
        span: Range<usize>,
        lo: f32,
        hi: f32,
    ) -> Result<[f32; 2], RigFileError> {
        for &x in &v {
            if !x.is_finite() {
                return Err(self.at(span, RigFileProblem::NotFinite { key, value: x }));
            }
            if x < lo || x > hi {
                return Err(self.at(
                    span,
                    RigFileProblem::OutOfRange {
                        key,
                        value: x,
                        lo,
                        hi,
                    },
                ));
            }
        }
        if v[0] > v[1] {
            return Err(self.at(
                span,
                RigFileProblem::MinAboveMax {
                    key,
                    min: v[0],
                    max: v[1],
                },
            ));
        }
        Ok(v)
    }

    /// A `[min, max]` pair from a TOML value (for `limits_deg`, whose shape depends on
    /// the kind).
    pub(super) fn pair_value(
        &self,
        key: &'static str,
        v: &toml::Value,
        span: Range<usize>,
        lo: f32,
        hi: f32,
    ) -> Result<[f32; 2], RigFileError> {
        let shape = || {
            self.at(
                span.clone(),
                RigFileProblem::Toml {
                    message: format!("`{key}` must be a pair of numbers [min, max]"),
                },
            )
        };
        let arr = v.as_array().ok_or_else(shape)?;
        if arr.len() != 2 {
            return Err(shape());
        }
        let num = |x: &toml::Value| match x {
            toml::Value::Integer(i) => Some(*i as f32),
            toml::Value::Float(f) => Some(*f as f32),
            _ => None,
        };
        let a = num(&arr[0]).ok_or_else(shape)?;
        let b = num(&arr[1]).ok_or_else(shape)?;
        self.pair(key, [a, b], span, lo, hi)
    }

    pub(super) fn deg_pair(
        &self,
        key: &'static str,
        v: [f32; 2],
        span: Range<usize>,
    ) -> Result<[f32; 2], RigFileError> {
        let [a, b] = self.pair(key, v, span, -MAX_ANGLE_DEG, MAX_ANGLE_DEG)?;
        Ok([a.to_radians(), b.to_radians()])
    }
}
