//! A compiled script: the sandboxed engine with the character API, the AST, and the calls
//! of `setup()` and `frame(t)`.

use crate::engine::{Limits, sandboxed_engine_metered, size_limits};
use crate::error::{Limit, Location, ScriptError};
use crate::host::{self, Host, SharedHost};
use crate::meter::Meter;
use rhai::{AST, CallFnOptions, Dynamic, Engine, FLOAT, Scope};
use std::path::Path;
use std::sync::{Arc, Mutex};

/// A script compiled in its sandbox, not yet bound to a character (see
/// [`crate::ScriptedCharacter::new`]).
///
/// The script may define `fn setup()` (called once, before the first frame) and
/// `fn frame(t)` (called every frame with the time in seconds); both are optional.
/// Top-level statements run once when the script is bound (to report their errors early),
/// and again before every call of `setup` and `frame` (Rhai's rule that makes `const` values
/// visible in functions as `global::NAME`); keep them to `const` declarations and `fn`
/// definitions. The character API refuses calls from the top level.
pub struct Script {
    file: String,
    engine: Engine,
    ast: AST,
    scope: Scope<'static>,
    pub(crate) host: SharedHost,
    meter: Meter,
    max_operations: u64,
    has_setup: bool,
    has_frame: bool,
}

impl std::fmt::Debug for Script {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Script")
            .field("file", &self.file)
            .field("has_setup", &self.has_setup)
            .field("has_frame", &self.has_frame)
            .finish_non_exhaustive()
    }
}

impl Script {
    /// Reads and compiles a script file with the default [`Limits`].
    ///
    /// # Errors
    /// The file cannot be read ([`ScriptError::Read`]: missing, not a regular file, over
    /// [`puppetry_io::MAX_SCRIPT_FILE`], not UTF-8), does not parse, or defines `setup` /
    /// `frame` with the wrong number of parameters.
    pub fn from_file(path: &Path) -> Result<Self, ScriptError> {
        Self::from_file_with_limits(path, &Limits::default())
    }

    /// Reads and compiles a script file with the given limits.
    ///
    /// # Errors
    /// As [`Script::from_file`].
    pub fn from_file_with_limits(path: &Path, limits: &Limits) -> Result<Self, ScriptError> {
        let source = puppetry_io::read_limited_string(path, puppetry_io::MAX_SCRIPT_FILE).map_err(
            |source| ScriptError::Read {
                path: path.to_owned(),
                source,
            },
        )?;
        Self::from_source(&path.display().to_string(), &source, limits)
    }

    /// Compiles script text; `file` names it in messages.
    ///
    /// # Errors
    /// The text is longer than [`puppetry_io::MAX_SCRIPT_FILE`] or defines more than
    /// [`Limits::max_functions`] functions ([`ScriptError::LimitExceeded`]), does not
    /// parse, or defines `setup` / `frame` with the wrong number of parameters.
    pub fn from_source(file: &str, source: &str, limits: &Limits) -> Result<Self, ScriptError> {
        if source.len() as u64 > puppetry_io::MAX_SCRIPT_FILE {
            return Err(ScriptError::LimitExceeded {
                location: Location::new(file, rhai::Position::NONE),
                limit: Limit::ScriptSize,
                message: format!(
                    "{} bytes of script, over the limit of {} bytes",
                    source.len(),
                    puppetry_io::MAX_SCRIPT_FILE
                ),
                stack: String::new(),
            });
        }
        let meter = Meter::new(size_limits(limits), limits.max_operations.max(1));
        let host: SharedHost = Arc::new(Mutex::new(Host::new(meter.clone())));
        let mut engine = sandboxed_engine_metered(limits, &meter);
        host::register(&mut engine, &host);
        let mut ast = engine
            .compile(source)
            .map_err(|e| ScriptError::from_parse(file, &e, limits))?;
        ast.set_source(file);
        meter.set_script_functions(ast.iter_functions().map(|f| f.name.to_owned()));
        let mut has_setup = false;
        let mut has_frame = false;
        for f in ast.iter_functions() {
            let (wanted, flag) = match f.name {
                "setup" => (0, &mut has_setup),
                "frame" => (1, &mut has_frame),
                _ => continue,
            };
            if f.params.len() != wanted {
                return Err(ScriptError::Invalid {
                    file: file.to_owned(),
                    message: format!(
                        "fn {}({}) must take {}",
                        f.name,
                        f.params.join(", "),
                        if wanted == 0 {
                            "no parameters"
                        } else {
                            "one parameter, the time in seconds"
                        }
                    ),
                });
            }
            *flag = true;
        }
        Ok(Self {
            file: file.to_owned(),
            engine,
            ast,
            scope: Scope::new(),
            host,
            meter,
            max_operations: limits.max_operations,
            has_setup,
            has_frame,
        })
    }

    /// The script file as given (for messages).
    #[must_use]
    pub fn file(&self) -> &str {
        &self.file
    }

    /// True when the script defines `fn frame(t)`.
    #[must_use]
    pub fn has_frame(&self) -> bool {
        self.has_frame
    }

    fn eval_error(&self, err: &rhai::EvalAltResult, entry: Option<&str>) -> ScriptError {
        let mut e = ScriptError::from_eval(&self.file, err, entry, self.meter.last_position());
        if let ScriptError::LimitExceeded {
            limit: Limit::Operations,
            message,
            ..
        } = &mut e
        {
            let charged = self.meter.charged();
            message.push_str(&format!(" (over {}", self.max_operations));
            if charged > 0 {
                message.push_str(&format!(
                    ", {charged} of them charged for the data the calls copied or scanned \
                     and for host API calls"
                ));
            }
            message.push(')');
        }
        e
    }

    /// Runs the top-level statements, then `setup()` if defined.
    pub(crate) fn run_setup(&mut self) -> Result<(), ScriptError> {
        self.scope.clear();
        self.meter.reset();
        self.engine
            .run_ast_with_scope(&mut self.scope, &self.ast)
            .map_err(|e| self.eval_error(&e, None))?;
        if self.has_setup {
            self.call("setup", None)?;
        }
        Ok(())
    }

    /// Calls `frame(t)` if defined.
    pub(crate) fn run_frame(&mut self, t: f32) -> Result<(), ScriptError> {
        if self.has_frame {
            self.call("frame", Some(FLOAT::from(t)))?;
        }
        Ok(())
    }

    fn call(&mut self, name: &str, arg: Option<FLOAT>) -> Result<(), ScriptError> {
        // Top-level statements run first on every call: that is how Rhai makes `const`
        // values visible inside functions (as `global::NAME`).
        let options = CallFnOptions::new().eval_ast(true).rewind_scope(true);
        self.meter.reset();
        let result = match arg {
            Some(t) => self.engine.call_fn_with_options::<Dynamic>(
                options,
                &mut self.scope,
                &self.ast,
                name,
                (t,),
            ),
            None => self.engine.call_fn_with_options::<Dynamic>(
                options,
                &mut self.scope,
                &self.ast,
                name,
                (),
            ),
        };
        result
            .map(|_| ())
            .map_err(|e| self.eval_error(&e, Some(name)))
    }
}
