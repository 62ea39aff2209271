//! Script errors: where in which file, and what went wrong.
//!
//! Every error a script can cause — a syntax error, an unknown joint, chain or clip, a wrong
//! argument type, a runaway loop stopped by the operation limit — becomes a [`ScriptError`]
//! whose `Display` starts with `file:line:column:` (Rhai's 1-based line and column), the
//! form editors and terminals link to. Nothing a script does panics the host.

use rhai::{EvalAltResult, ParseError, ParseErrorType, Position};
use std::fmt;
use std::path::PathBuf;
use thiserror::Error;

/// A place in a script file: the file, and the 1-based line and column when known.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The script file (as given when it was loaded).
    pub file: String,
    /// 1-based line, when the error has a position.
    pub line: Option<usize>,
    /// 1-based column, when the error has a position.
    pub column: Option<usize>,
}

impl Location {
    pub(crate) fn new(file: &str, pos: Position) -> Self {
        Self {
            file: file.to_owned(),
            line: pos.line(),
            column: pos.position(),
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "{}:{l}:{c}", self.file),
            (Some(l), None) => write!(f, "{}:{l}", self.file),
            _ => write!(f, "{}", self.file),
        }
    }
}

/// Which sandbox limit a script ran into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limit {
    /// More operations in one call of `setup` / `frame` than
    /// [`crate::Limits::max_operations`] (usually an endless loop).
    Operations,
    /// Deeper function calls than [`crate::Limits::max_call_levels`] (usually endless
    /// recursion).
    CallLevels,
    /// A string, array or map larger than its limit, or nested deeper than
    /// [`crate::MAX_NESTING`] (a memory bomb).
    DataSize,
    /// More functions defined than [`crate::Limits::max_functions`].
    Functions,
    /// An expression nested deeper than [`crate::Limits::max_expr_depth`].
    ExpressionDepth,
    /// A script longer than [`puppetry_io::MAX_SCRIPT_FILE`].
    ScriptSize,
    /// More variables than allowed.
    Other,
}

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Operations => "operation limit",
            Self::CallLevels => "call depth limit",
            Self::DataSize => "data size limit",
            Self::Functions => "function limit",
            Self::ExpressionDepth => "expression depth limit",
            Self::ScriptSize => "script size limit",
            Self::Other => "script limit",
        })
    }
}

/// Why a script could not be loaded or run.
#[derive(Debug, Error)]
pub enum ScriptError {
    /// The script file could not be read: it is missing, not a regular file (a FIFO or a
    /// device such as `/dev/zero` is refused before it is opened), larger than
    /// [`puppetry_io::MAX_SCRIPT_FILE`] or not UTF-8. The cause names the file.
    #[error("cannot read script {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why, with the file named.
        source: puppetry_io::ReadError,
    },
    /// The script does not parse. Fix the syntax at the location.
    #[error("{location}: syntax error: {message}")]
    Syntax {
        /// Where.
        location: Location,
        /// Rhai's description.
        message: String,
    },
    /// A call failed while the script ran: an unknown joint / chain / clip, an argument of
    /// the wrong type, a function that does not exist, a `throw`.
    #[error("{location}: {message}{stack}")]
    Runtime {
        /// Where (the innermost position Rhai knows).
        location: Location,
        /// What went wrong.
        message: String,
        /// `" (in frame → helper)"`: the script functions that were running, outermost
        /// first; empty when the error is at the top level.
        stack: String,
    },
    /// The script ran into a sandbox limit; raise [`crate::Limits`] if the script is
    /// legitimately that heavy.
    #[error("{location}: the script exceeded the {limit}: {message}{stack}")]
    LimitExceeded {
        /// Where the limit was hit.
        location: Location,
        /// Which limit.
        limit: Limit,
        /// Rhai's description.
        message: String,
        /// The script functions that were running, as for [`ScriptError::Runtime`].
        stack: String,
    },
    /// A problem with the script as a whole or with a value it set, found outside any one
    /// call (for example a chain whose solver failed, or a non-finite time).
    #[error("{file}: {message}")]
    Invalid {
        /// The script file.
        file: String,
        /// What is wrong.
        message: String,
    },
}

impl ScriptError {
    /// The location of the error in the script, when it has one.
    #[must_use]
    pub fn location(&self) -> Option<&Location> {
        match self {
            Self::Syntax { location, .. }
            | Self::Runtime { location, .. }
            | Self::LimitExceeded { location, .. } => Some(location),
            Self::Read { .. } | Self::Invalid { .. } => None,
        }
    }

    pub(crate) fn from_parse(file: &str, err: &ParseError, limits: &crate::Limits) -> Self {
        let location = Location::new(file, err.position());
        let message = err.err_type().to_string();
        let (limit, max) = match err.err_type() {
            ParseErrorType::TooManyFunctions => (Limit::Functions, limits.max_functions),
            ParseErrorType::ExprTooDeep => (Limit::ExpressionDepth, limits.max_expr_depth),
            ParseErrorType::LiteralTooLarge(..) => (Limit::DataSize, 0),
            _ => return Self::Syntax { location, message },
        };
        Self::LimitExceeded {
            location,
            limit,
            message: if max > 0 {
                format!("{message} ({max})")
            } else {
                message
            },
            stack: String::new(),
        }
    }

    /// Converts a Rhai error. `entry` is the script function the host called (it is not
    /// in Rhai's nest of call errors); `fallback` the last position the engine stepped on,
    /// used when Rhai's error has none.
    pub(crate) fn from_eval(
        file: &str,
        err: &EvalAltResult,
        entry: Option<&str>,
        fallback: Position,
    ) -> Self {
        // Walk the nest of function-call errors down to the root cause, keeping the names
        // of the script functions on the way and the innermost known position.
        let mut stack: Vec<String> = entry.map(str::to_owned).into_iter().collect();
        let mut pos = err.position();
        let mut e = err;
        while let EvalAltResult::ErrorInFunctionCall(name, _, inner, call_pos) = e {
            if stack.last() != Some(name) {
                stack.push(name.to_string());
            }
            if !call_pos.is_none() {
                pos = *call_pos;
            }
            e = inner;
        }
        if !e.position().is_none() {
            pos = e.position();
        }
        let system = e.is_system_exception();
        if pos.is_none() || system {
            // System errors (the limits) carry the call site of the outermost function
            // at best; the last step is where the script really was.
            pos = if fallback.is_none() { pos } else { fallback };
        }
        let location = Location::new(file, pos);
        let stack = if stack.is_empty() {
            String::new()
        } else {
            format!(" (in {})", stack.join(" → "))
        };
        let limit = match e {
            EvalAltResult::ErrorTooManyOperations(..) => Some(Limit::Operations),
            EvalAltResult::ErrorStackOverflow(..) => Some(Limit::CallLevels),
            EvalAltResult::ErrorDataTooLarge(..) => Some(Limit::DataSize),
            EvalAltResult::ErrorTooManyVariables(..) | EvalAltResult::ErrorTooManyModules(..) => {
                Some(Limit::Other)
            }
            _ => None,
        };
        let message = match e {
            // Our own errors carry a plain message; Rhai would prefix "Runtime error: ".
            EvalAltResult::ErrorRuntime(d, _) if d.is_string() => d.to_string(),
            other => {
                // Rhai's Display ends with " (line L, position C)"; the location says it.
                let text = other.to_string();
                let suffix = format!(" ({})", other.position());
                match text.strip_suffix(&suffix) {
                    Some(bare) if !other.position().is_none() => bare.to_owned(),
                    _ => text,
                }
            }
        };
        match limit {
            Some(limit) => Self::LimitExceeded {
                location,
                limit,
                message,
                stack,
            },
            None => Self::Runtime {
                location,
                message,
                stack,
            },
        }
    }
}
