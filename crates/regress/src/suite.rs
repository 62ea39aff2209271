//! Suite files: which model to render, at which clip times, how, and how close to the golden.
//!
//! ```toml
//! golden_dir = "golden"                       # optional; relative to this file, inside its folder
//!
//! [defaults]                                  # any case key except name and model
//! size = "256x256"
//! camera = "three-quarter"
//! threshold = { mean = 0.005, p99 = 0.05 }   # FLIP; percentile = 0.99 by default
//!
//! [[case]]
//! name = "fox-walk"
//! model = "models/Fox.glb"                    # relative to this file
//! clip = "Walk"                               # a name or an index
//! times = [0.0, 0.3]                          # one golden per time: golden/fox-walk@0.3.png
//! ```
//!
//! This module owns the keys every suite has (`name`, `golden_dir`, `model`, `times`,
//! `threshold`, `pose`, `pose_tolerance`); every other key of `[defaults]` and `[[case]]` belongs to the caller's
//! options type ([`CaseOptions`]: puppetry's is `puppetry_session::CaseSpec`, the same types
//! the command line parses), read from the case's table merged over `[defaults]`, with the
//! spans kept.
//!
//! Loading is `text ─▶ toml tables (spans kept) ─▶ defaults ← case merge ─▶ O::from_table ─▶ Case`.
//! Every unknown key and every bad value is an error naming the file, line and column.

use std::fmt;
use std::path::{Component, Path, PathBuf};

use serde::de::{self, Deserializer};
use serde::{Deserialize, Serialize};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::compare::Thresholds;

/// One case's options table: the case's own keys over `[defaults]`, minus the keys this
/// module owns. Spans index the suite text.
pub type CaseTable<'a> = Spanned<DeTable<'a>>;

/// Why a case's options could not be read: a message and, where known, the span of the
/// offending key or value in the suite text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OptionsError {
    /// What is wrong.
    pub message: String,
    /// Byte range in the suite text.
    pub span: Option<std::ops::Range<usize>>,
}

impl From<toml::de::Error> for OptionsError {
    fn from(e: toml::de::Error) -> Self {
        Self {
            message: e.message().trim().to_owned(),
            span: e.span(),
        }
    }
}

/// The render options of a case, as the caller defines them.
pub trait CaseOptions: Sized + Clone + fmt::Debug + Send + Sync {
    /// Reads the options from a case's merged table. Errors carry the span of the
    /// offending key or value.
    ///
    /// # Errors
    /// Unknown keys and bad values.
    fn from_table(table: CaseTable<'_>) -> Result<Self, OptionsError>;

    /// Files the options name, as `(key, path)`: resolved against the suite's folder after
    /// loading, and they must exist.
    fn files_mut(&mut self) -> Vec<(&'static str, &mut PathBuf)> {
        Vec::new()
    }

    /// Rules across keys, checked on each case's merged options (not on `[defaults]` alone).
    ///
    /// # Errors
    /// What is wrong, reported at the case's line.
    fn validate(&self) -> Result<(), String> {
        Ok(())
    }
}

/// Any keys, kept as a plain TOML table (for tools that do not interpret the options).
impl CaseOptions for toml::Table {
    fn from_table(table: CaseTable<'_>) -> Result<Self, OptionsError> {
        Ok(toml::Table::deserialize(toml::de::Deserializer::from(
            table,
        ))?)
    }
}

/// Why a suite could not be loaded. Every variant maps to exit code 2 ([`SuiteError::exit_code`]).
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// The suite file could not be read (missing, not a regular file, over
    /// [`puppetry_io::MAX_SUITE_FILE`], not UTF-8).
    #[error("cannot read suite: {0}")]
    Read(#[from] puppetry_io::ReadError),
    /// TOML syntax error, unknown key or bad value.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The suite file.
        path: PathBuf,
        /// 1-based line of the offending key or value.
        line: usize,
        /// 1-based column (in characters) of the offending key or value.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A rule across keys was broken (missing `times`, duplicate case name …).
    #[error("{path}:{line}: case {case:?}: {message}")]
    Invalid {
        /// The suite file.
        path: PathBuf,
        /// 1-based line of the case's `name`.
        line: usize,
        /// The case's name.
        case: String,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A file the suite names (model, rig or script) does not exist.
    #[error("{path}:{line}: case {case:?}: {what} {file} not found")]
    MissingFile {
        /// The suite file.
        path: PathBuf,
        /// 1-based line of the key naming the file.
        line: usize,
        /// The case's name.
        case: String,
        /// `model`, `rig` or `script`.
        what: &'static str,
        /// The resolved path that does not exist.
        file: PathBuf,
    },
}

impl SuiteError {
    /// The process exit code for this error: always 2 ("the suite or a model could not be read").
    #[must_use]
    pub fn exit_code(&self) -> i32 {
        2
    }
}

fn de_times<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f32>>, D::Error> {
    let v = Vec::<f32>::deserialize(d)?;
    if v.is_empty() {
        return Err(de::Error::custom(
            "bad times []: list at least one clip time in seconds",
        ));
    }
    for (i, t) in v.iter().enumerate() {
        if !(t.is_finite() && *t >= 0.0) {
            return Err(de::Error::custom(format!(
                "bad time {t}: clip times are seconds >= 0"
            )));
        }
        if v[..i].contains(t) {
            return Err(de::Error::custom(format!("time {t} is listed twice")));
        }
    }
    Ok(Some(v))
}

fn de_limit<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    if !(v.is_finite() && v >= 0.0) {
        return Err(de::Error::custom(format!(
            "bad threshold {v}: must be a finite number >= 0"
        )));
    }
    Ok(Some(v))
}

fn de_percentile<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = f32::deserialize(d)?;
    if !(v > 0.0 && v <= 1.0) {
        return Err(de::Error::custom(format!(
            "bad percentile {v}: a fraction in (0, 1], e.g. 0.99"
        )));
    }
    Ok(Some(v))
}

/// `threshold = { mean = …, p99 = …, percentile = … }`; each key optional, merged field by field.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThresholdSpec {
    #[serde(default, deserialize_with = "de_limit")]
    mean: Option<f32>,
    #[serde(default, deserialize_with = "de_limit")]
    p99: Option<f32>,
    #[serde(default, deserialize_with = "de_percentile")]
    percentile: Option<f32>,
}

impl ThresholdSpec {
    fn over(self, base: Self) -> Self {
        Self {
            mean: self.mean.or(base.mean),
            p99: self.p99.or(base.p99),
            percentile: self.percentile.or(base.percentile),
        }
    }

    fn resolve(self) -> Thresholds {
        let d = Thresholds::default();
        Thresholds {
            mean: self.mean.unwrap_or(d.mean),
            p99: self.p99.unwrap_or(d.p99),
            percentile: self.percentile.unwrap_or(d.percentile),
        }
    }
}

/// A case's options and the suite-owned keys, split.
struct RawCommon<'a> {
    name: Option<Spanned<DeValue<'a>>>,
    model: Option<Spanned<DeValue<'a>>>,
    times: Option<Spanned<DeValue<'a>>>,
    threshold: Option<Spanned<DeValue<'a>>>,
    pose: Option<Spanned<DeValue<'a>>>,
    pose_tolerance: Option<Spanned<DeValue<'a>>>,
    rest: DeTable<'a>,
}

fn split_common(table: DeTable<'_>) -> RawCommon<'_> {
    let mut out = RawCommon {
        name: None,
        model: None,
        times: None,
        threshold: None,
        pose: None,
        pose_tolerance: None,
        rest: DeTable::new(),
    };
    for (k, v) in table {
        match k.get_ref().as_ref() {
            "name" => out.name = Some(v),
            "model" => out.model = Some(v),
            "times" => out.times = Some(v),
            "threshold" => out.threshold = Some(v),
            "pose" => out.pose = Some(v),
            "pose_tolerance" => out.pose_tolerance = Some(v),
            _ => {
                out.rest.insert(k, v);
            }
        }
    }
    out
}

/// A deserialization error and the span to report when the error has none.
type SpannedError = (OptionsError, std::ops::Range<usize>);

/// Deserializes one value, keeping its span for errors.
fn value<'a, T: Deserialize<'a>>(v: Spanned<DeValue<'a>>) -> Result<T, SpannedError> {
    let span = v.span();
    T::deserialize(toml::de::ValueDeserializer::from(v)).map_err(|e| (e.into(), span))
}

struct PoseTolerance(f64);
impl<'de> Deserialize<'de> for PoseTolerance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = f64::deserialize(d)?;
        if !(v.is_finite() && v >= 0.0) {
            return Err(de::Error::custom(format!(
                "bad pose_tolerance {v}: a finite fraction of the model's size >= 0, e.g. 1e-5"
            )));
        }
        Ok(Self(v))
    }
}

struct Times(Vec<f32>);
impl<'de> Deserialize<'de> for Times {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        de_times(d).map(|t| Self(t.unwrap_or_default()))
    }
}

/// One case of a suite, with defaults merged in and paths resolved.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Case<O> {
    /// The case's name (letters, digits, `.`, `_`, `-`); unique in the suite.
    pub name: String,
    /// The model file, resolved relative to the suite file.
    pub model: PathBuf,
    /// Clip times in seconds, one golden image each.
    pub times: Vec<f32>,
    /// Render options: the case's keys over `[defaults]`.
    #[serde(skip)]
    pub options: O,
    /// FLIP thresholds: the case's over `[defaults]` over [`Thresholds::default`].
    pub thresholds: Thresholds,
    /// `pose = true`: also compare the posed numbers with a pose golden
    /// (`<golden_dir>/<case>@<time>.pose.json`, see [`crate::pose`]).
    pub pose: bool,
    /// `pose_tolerance`: a fraction of the model's size (default
    /// [`crate::DEFAULT_POSE_TOLERANCE`]).
    pub pose_tolerance: f64,
    /// 1-based line of the case's `name` key in the suite file.
    pub line: usize,
}

impl<O> Case<O> {
    /// The id of one image of this case: `<name>@<time>` (time as [`format_time`] writes it).
    #[must_use]
    pub fn shot_id(&self, time: f32) -> String {
        format!("{}@{}", self.name, format_time(time))
    }
}

/// A loaded suite.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Suite<O> {
    /// The suite file as given.
    pub path: PathBuf,
    /// The suite's name: the `name` key, else the file stem.
    pub name: String,
    /// Folder of goldens, resolved relative to the suite file (default `golden`).
    pub golden_dir: PathBuf,
    /// True when `golden_dir` is absolute or climbs out of the suite's folder (`..`):
    /// `--update` refuses to write there unless asked to
    /// ([`crate::RunOptions::allow_outside_golden_dir`]).
    pub golden_dir_outside: bool,
    /// The cases in file order.
    pub cases: Vec<Case<O>>,
}

/// A time in seconds written minimally: `0.3` → `"0.3"`, `1.0` → `"1"`, `0.0` → `"0"`.
///
/// This is Rust's shortest round-trip form of the `f32`, so distinct times give distinct names.
#[must_use]
pub fn format_time(time: f32) -> String {
    format!("{}", time + 0.0) // `+ 0.0` turns -0 into 0
}

/// Largest number of cases in one suite.
pub const MAX_CASES: usize = 100_000;
/// Largest number of times in one case.
pub const MAX_TIMES: usize = 10_000;

/// The key whose value span holds `span`, to name it in an error.
fn key_at<'t>(table: &'t DeTable<'_>, span: &std::ops::Range<usize>) -> Option<&'t str> {
    table.iter().find_map(|(k, v)| {
        let vs = v.span();
        let ks = k.span();
        ((vs.start <= span.start && span.end <= vs.end)
            || (ks.start <= span.start && span.end <= ks.end))
            .then(|| k.get_ref().as_ref())
    })
}

impl<O: CaseOptions> Suite<O> {
    /// Reads and validates the suite at `path` (see the module docs); model, rig and script
    /// files must exist. The file must be a regular file of at most
    /// [`puppetry_io::MAX_SUITE_FILE`] bytes.
    ///
    /// # Errors
    /// [`SuiteError`] naming the file, line and column.
    pub fn load(path: &Path) -> Result<Self, SuiteError> {
        let text = puppetry_io::read_limited_string(path, puppetry_io::MAX_SUITE_FILE)?;
        Self::parse(&text, path)
    }

    /// Parses suite `text` as if it were read from `path` (relative paths resolve against
    /// `path`'s folder); model, rig and script files must exist.
    ///
    /// # Errors
    /// [`SuiteError`] naming the file, line and column.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SuiteError> {
        let parse_error = |(e, fallback): SpannedError, table: Option<&DeTable<'_>>| {
            let span = e.span.or(Some(fallback));
            let (line, column) = span.clone().map_or((1, 1), |s| line_column(text, s.start));
            let mut message = e.message;
            if let (Some(t), Some(s)) = (table, span)
                && let Some(k) = key_at(t, &s)
                && !message.contains(k)
            {
                message = format!("{k}: {message}");
            }
            SuiteError::Parse {
                path: path.to_owned(),
                line,
                column,
                message,
            }
        };
        let at = |span: std::ops::Range<usize>, message: String| {
            let (line, column) = line_column(text, span.start);
            SuiteError::Parse {
                path: path.to_owned(),
                line,
                column,
                message,
            }
        };
        let lines = LineIndex::new(text);
        let root = DeTable::parse(text).map_err(|e| parse_error((e.into(), 0..0), None))?;
        let mut suite_name: Option<String> = None;
        let mut golden: Option<PathBuf> = None;
        let mut defaults = DeTable::new();
        let mut default_span = 0..0;
        let mut raw_cases: Vec<Spanned<DeValue<'_>>> = Vec::new();
        for (k, v) in root.into_inner() {
            match k.get_ref().as_ref() {
                "name" => suite_name = Some(value(v).map_err(|e| parse_error(e, None))?),
                "golden_dir" => golden = Some(value(v).map_err(|e| parse_error(e, None))?),
                "defaults" => {
                    default_span = v.span();
                    match v.into_inner() {
                        DeValue::Table(t) => defaults = t,
                        _ => return Err(at(k.span(), "defaults must be a table".into())),
                    }
                }
                "case" => match v.into_inner() {
                    DeValue::Array(a) => raw_cases = a.to_vec(),
                    _ => {
                        return Err(at(
                            k.span(),
                            "case must be an array of tables: write [[case]]".into(),
                        ));
                    }
                },
                other => {
                    return Err(at(
                        k.span(),
                        format!(
                            "unknown field `{other}`, expected one of `name`, `golden_dir`, `defaults`, `case`"
                        ),
                    ));
                }
            }
        }
        if raw_cases.len() > MAX_CASES {
            return Err(at(
                0..0,
                format!(
                    "{} cases: a suite holds at most {MAX_CASES}",
                    raw_cases.len()
                ),
            ));
        }
        let defaults = split_common(defaults);
        for (key, v) in [("name", &defaults.name), ("model", &defaults.model)] {
            if let Some(v) = v {
                return Err(at(
                    v.span(),
                    format!("`{key}` belongs to a [[case]], not to [defaults]"),
                ));
            }
        }
        let default_times: Option<Vec<f32>> = defaults
            .times
            .clone()
            .map(|v| value::<Times>(v).map(|t| t.0))
            .transpose()
            .map_err(|e| parse_error(e, None))?;
        let default_threshold: ThresholdSpec = defaults
            .threshold
            .clone()
            .map(value)
            .transpose()
            .map_err(|e| parse_error(e, None))?
            .unwrap_or_default();
        let default_pose: Option<bool> = defaults
            .pose
            .clone()
            .map(value)
            .transpose()
            .map_err(|e| parse_error(e, None))?;
        let default_pose_tolerance: Option<f64> = defaults
            .pose_tolerance
            .clone()
            .map(|v| value::<PoseTolerance>(v).map(|t| t.0))
            .transpose()
            .map_err(|e| parse_error(e, None))?;
        // `[defaults]` must read on its own too, so a bad default is reported once, at its
        // line, even in a suite with no cases.
        O::from_table(Spanned::new(default_span.clone(), defaults.rest.clone()))
            .map_err(|e| parse_error((e, default_span.clone()), Some(&defaults.rest)))?;

        let dir = path.parent().unwrap_or(Path::new("")).to_owned();
        let resolve = |p: &Path| {
            if p.is_absolute() {
                p.to_owned()
            } else {
                dir.join(p)
            }
        };
        let name = suite_name.unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| "suite".to_owned(), |s| s.to_string_lossy().into_owned())
        });
        let golden_rel = golden.unwrap_or_else(|| PathBuf::from("golden"));
        let golden_dir_outside = golden_rel.is_absolute()
            || golden_rel
                .components()
                .any(|c| matches!(c, Component::ParentDir | Component::Prefix(_)));
        let golden_dir = resolve(&golden_rel);

        let mut cases: Vec<Case<O>> = Vec::with_capacity(raw_cases.len());
        let mut seen = std::collections::HashMap::<String, usize>::new();
        for rc in raw_cases {
            let case_span = rc.span();
            let DeValue::Table(table) = rc.into_inner() else {
                return Err(at(case_span, "each [[case]] must be a table".into()));
            };
            let c = split_common(table);
            let Some(name_value) = c.name else {
                return Err(at(case_span, "a case needs name = \"...\"".into()));
            };
            let name_span = name_value.span();
            let case_name: String = value(name_value).map_err(|e| parse_error(e, None))?;
            let line = lines.line(name_span.start);
            let invalid = |message: String| SuiteError::Invalid {
                path: path.to_owned(),
                line,
                case: case_name.clone(),
                message,
            };
            let valid_name = !case_name.is_empty()
                && case_name
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || matches!(ch, '.' | '_' | '-'));
            if !valid_name {
                return Err(invalid(
                    "names use only letters, digits, '.', '_' and '-' (they become file names)"
                        .to_owned(),
                ));
            }
            if let Some(prev) = seen.get(&case_name) {
                return Err(invalid(format!(
                    "duplicate name (first used at line {prev})"
                )));
            }
            let times: Option<Vec<f32>> = c
                .times
                .map(|v| value::<Times>(v).map(|t| t.0))
                .transpose()
                .map_err(|e| parse_error(e, None))?;
            let threshold: ThresholdSpec = c
                .threshold
                .map(value)
                .transpose()
                .map_err(|e| parse_error(e, None))?
                .unwrap_or_default();
            let pose: Option<bool> = c
                .pose
                .map(value)
                .transpose()
                .map_err(|e| parse_error(e, None))?;
            let pose_tolerance: Option<f64> = c
                .pose_tolerance
                .map(|v| value::<PoseTolerance>(v).map(|t| t.0))
                .transpose()
                .map_err(|e| parse_error(e, None))?;
            let mut merged = defaults.rest.clone();
            for (k, v) in c.rest {
                merged.insert(k, v);
            }
            let key_lines: Vec<(String, usize)> = merged
                .iter()
                .map(|(k, _)| (k.get_ref().to_string(), lines.line(k.span().start)))
                .collect();
            let mut options = O::from_table(Spanned::new(case_span.clone(), merged.clone()))
                .map_err(|e| parse_error((e, case_span.clone()), Some(&merged)))?;
            options.validate().map_err(&invalid)?;
            let Some(model_value) = c.model else {
                return Err(invalid(
                    "no model: add model = \"path/to/model.glb\"".to_owned(),
                ));
            };
            let model_line = lines.line(model_value.span().start);
            let model: PathBuf = value(model_value).map_err(|e| parse_error(e, None))?;
            let Some(times) = times.or_else(|| default_times.clone()) else {
                return Err(invalid(
                    "no times: add times = [0.0] (seconds) here or in [defaults]".to_owned(),
                ));
            };
            if times.len() > MAX_TIMES {
                return Err(invalid(format!(
                    "{} times: a case holds at most {MAX_TIMES}",
                    times.len()
                )));
            }
            let missing = |what: &'static str, file: PathBuf, at: usize| SuiteError::MissingFile {
                path: path.to_owned(),
                line: at,
                case: case_name.clone(),
                what,
                file,
            };
            let model_path = resolve(&model);
            if !model_path.is_file() {
                return Err(missing("model", model_path, model_line));
            }
            for (what, p) in options.files_mut() {
                *p = resolve(p);
                if !p.is_file() {
                    let at = key_lines
                        .iter()
                        .find(|(k, _)| k == what)
                        .map_or(line, |(_, l)| *l);
                    return Err(missing(what, p.clone(), at));
                }
            }
            seen.insert(case_name.clone(), line);
            cases.push(Case {
                name: case_name,
                model: model_path,
                times,
                options,
                thresholds: threshold.over(default_threshold).resolve(),
                pose: pose.or(default_pose).unwrap_or(false),
                pose_tolerance: pose_tolerance
                    .or(default_pose_tolerance)
                    .unwrap_or(crate::pose::DEFAULT_POSE_TOLERANCE),
                line,
            });
        }
        Ok(Suite {
            path: path.to_owned(),
            name,
            golden_dir,
            golden_dir_outside,
            cases,
        })
    }
}

impl<O> Suite<O> {
    /// Where the golden of `case` at `time` lives: `<golden_dir>/<name>@<time>.png`.
    #[must_use]
    pub fn golden_path(&self, case: &Case<O>, time: f32) -> PathBuf {
        self.golden_dir.join(format!("{}.png", case.shot_id(time)))
    }

    /// Where the pose golden of `case` at `time` lives (cases with `pose = true`):
    /// `<golden_dir>/<name>@<time>.pose.json`.
    #[must_use]
    pub fn pose_golden_path(&self, case: &Case<O>, time: f32) -> PathBuf {
        self.golden_dir
            .join(format!("{}.pose.json", case.shot_id(time)))
    }
}

/// The start of every line of a text, so that the line of an offset is a binary search: a
/// 50,000-case suite asks for some 150,000 lines, and counting newlines from the start each
/// time made loading it quadratic (22 s for 10,000 cases).
struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    fn new(text: &str) -> Self {
        let starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Self { starts }
    }

    /// 1-based line of byte `offset` (the one [`line_column`] gives).
    fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset)
    }
}

/// 1-based (line, column in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod line_tests {
    use super::{LineIndex, line_column};

    #[test]
    fn line_index_agrees_with_counting_newlines() {
        let text = "a = 1\n\n[[case]]\nname = \"é\"\n\nlast";
        let index = LineIndex::new(text);
        for offset in 0..=text.len() + 2 {
            let expected = line_column(text, offset).0;
            assert_eq!(
                index.line(offset.min(text.len())),
                expected,
                "offset {offset}"
            );
        }
    }
}
