//! The sandboxed Rhai engine every script runs in.
//!
//! Rhai itself has no file, network, process or clock access. On top of that the engine
//! here: has no module resolver and forbids `import` and `eval` (a script is one
//! self-contained file), and bounds every call of `setup` / `frame` by [`Limits`], so an
//! endless loop, endless recursion or a memory bomb stops with
//! [`crate::ScriptError::LimitExceeded`] instead of hanging or exhausting the host. The
//! operation limit counts work, not only steps: the engine's debugger hook charges
//! operations for the data each step copies or scans and for host API calls, and checks
//! the containers Rhai leaves unchecked (see `meter.rs`).
//! `print` and `debug` go to the `log` crate (target `puppetry_script`, levels info and
//! debug).

use crate::meter::{Meter, SizeLimits};
use crate::types::NativeResult;
use rhai::{Engine, EvalAltResult, INT, ImmutableString, NativeCallContext, Position};

/// Resource limits of one script. The operation limit and the data-size limits apply to
/// each call of `setup` and `frame` separately (and to the top-level statements once).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Operations per call: one per expression or statement evaluated, plus the work
    /// charged for the data that variable reads and calls copy or scan (one per 8 array
    /// elements, 2 map entries, `vec3` or `quat` values, or 128 bytes of string) and for
    /// host API calls. Default 1 000 000, far more than a frame needs, and stops an endless
    /// loop within about a quarter of a second.
    pub max_operations: u64,
    /// Nesting depth of script function calls. Default 64.
    pub max_call_levels: usize,
    /// Longest string, in bytes; also the most string bytes one array or map may hold in
    /// all (map keys longer than 23 bytes included). Default 64 KiB.
    pub max_string_size: usize,
    /// Largest array or BLOB, in elements (nested arrays count all their elements).
    /// Default 100 000.
    pub max_array_size: usize,
    /// Largest object map, in entries (nested maps count all their entries). Default
    /// 10 000.
    pub max_map_size: usize,
    /// Deepest expression nesting (also inside functions). Default 64.
    pub max_expr_depth: usize,
    /// Most variables alive at once. Default 10 000.
    pub max_variables: usize,
    /// Most functions a script may define (closures included), checked while it is
    /// compiled. Default 1 000.
    pub max_functions: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_operations: 1_000_000,
            max_call_levels: 64,
            max_string_size: 64 * 1024,
            max_array_size: 100_000,
            max_map_size: 10_000,
            max_expr_depth: 64,
            max_variables: 10_000,
            max_functions: 1_000,
        }
    }
}

/// A Rhai engine with the sandbox and limits applied and the `vec3` / `quat` types
/// registered, but none of the character API (see [`crate::Script`]).
#[must_use]
pub fn sandboxed_engine(limits: &Limits) -> Engine {
    sandboxed_engine_metered(
        limits,
        &Meter::new(size_limits(limits), limits.max_operations),
    )
}

/// The size limits the meter checks, as Rhai applies them (0 would mean none).
pub(crate) fn size_limits(limits: &Limits) -> SizeLimits {
    SizeLimits {
        string_bytes: limits.max_string_size.max(1),
        array_elements: limits.max_array_size.max(1),
        map_entries: limits.max_map_size.max(1),
    }
}

/// As [`sandboxed_engine`], with every step and function exit going through `meter`
/// (positions, work charged, container checks).
pub(crate) fn sandboxed_engine_metered(limits: &Limits, meter: &Meter) -> Engine {
    let mut engine = Engine::new();
    let meter = meter.clone();
    // Rhai marks its debugger interface volatile; it is the one hook that sees every step.
    #[allow(deprecated)]
    engine.register_debugger(
        |_, debugger| debugger,
        move |mut ctx, event, node, _, pos| {
            meter.on_event(&mut ctx, &event, node, pos)?;
            Ok(rhai::debugger::DebuggerCommand::StepInto)
        },
    );
    engine
        .set_module_resolver(rhai::module_resolvers::DummyModuleResolver::new())
        .set_max_modules(0)
        .set_max_operations(limits.max_operations.max(1))
        .set_max_call_levels(limits.max_call_levels)
        .set_max_string_size(limits.max_string_size.max(1))
        .set_max_array_size(limits.max_array_size.max(1))
        .set_max_map_size(limits.max_map_size.max(1))
        .set_max_expr_depths(limits.max_expr_depth, limits.max_expr_depth)
        .set_max_variables(limits.max_variables)
        .set_max_functions(limits.max_functions)
        // A typo in a variable name is an error at compile time, not a silent unit value.
        .set_strict_variables(true)
        .set_fail_on_invalid_map_property(true);
    engine.disable_symbol("import");
    engine.disable_symbol("eval");
    engine.on_print(|s| log::info!(target: "puppetry_script", "{s}"));
    engine.on_debug(|s, src, pos| match src {
        Some(src) => log::debug!(target: "puppetry_script", "{src}:{pos}: {s}"),
        None => log::debug!(target: "puppetry_script", "{pos}: {s}"),
    });
    crate::types::register(&mut engine);
    register_string_pad(&mut engine);
    engine
}

/// Rhai's string `pad` appends one character at a time (about 100 ns each: 60 000
/// characters take milliseconds for one operation) and loops forever on an empty padding
/// string. These replace it (functions registered on the engine come before Rhai's
/// packages): the same result, built in one allocation, checked against the string limit
/// before it is built. The meter charges the length asked for.
fn register_string_pad(engine: &mut Engine) {
    engine
        .register_fn(
            "pad",
            |ctx: NativeCallContext, s: &mut ImmutableString, len: INT, c: char| {
                pad_string(&ctx, s, len, c.encode_utf8(&mut [0; 4]))
            },
        )
        .register_fn(
            "pad",
            |ctx: NativeCallContext, s: &mut ImmutableString, len: INT, padding: &str| {
                pad_string(&ctx, s, len, padding)
            },
        );
}

/// `string.pad(len, padding)`: appends copies of `padding` (the last one cut short) until
/// the string has `len` characters; nothing when it has that many already or `padding` is
/// empty.
fn pad_string(
    ctx: &NativeCallContext,
    string: &mut ImmutableString,
    len: INT,
    padding: &str,
) -> NativeResult<()> {
    let too_long = || {
        Box::new(EvalAltResult::ErrorDataTooLarge(
            "Length of string".to_owned(),
            Position::NONE,
        ))
    };
    let Ok(len) = usize::try_from(len) else {
        return Ok(()); // 0 or negative: nothing to pad
    };
    let max = ctx.engine().max_string_size();
    if max > 0 && len > max {
        return Err(too_long());
    }
    let have = string.chars().count();
    let padding_chars = padding.chars().count();
    if len <= have || padding_chars == 0 {
        return Ok(());
    }
    let missing = len - have;
    let (copies, rest) = (missing / padding_chars, missing % padding_chars);
    let rest_bytes = padding
        .char_indices()
        .nth(rest)
        .map_or(padding.len(), |(i, _)| i);
    let bytes = string.len() + copies * padding.len() + rest_bytes;
    if max > 0 && bytes > max {
        return Err(too_long());
    }
    let mut out = String::with_capacity(bytes);
    out.push_str(string);
    out.push_str(&padding.repeat(copies));
    out.push_str(&padding[..rest_bytes]);
    *string = out.into();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn string_pad_matches_rhai_and_stops_at_the_limit() {
        let engine = sandboxed_engine(&Limits {
            max_string_size: 100,
            ..Limits::default()
        });
        let pad = |src: &str| engine.eval::<String>(src).map_err(|e| e.to_string());
        assert_eq!(pad(r#"let s = "ab"; s.pad(5, '*'); s"#).unwrap(), "ab***");
        assert_eq!(
            pad(r#"let s = "héllo"; s.pad(10, "(!)"); s"#).unwrap(),
            "héllo(!)(!"
        );
        assert_eq!(
            pad(r#"let s = "ab"; s.pad(8, "éü"); s"#).unwrap(),
            "abéüéüéü"
        );
        assert_eq!(pad(r#"let s = "abc"; s.pad(2, 'x'); s"#).unwrap(), "abc");
        assert_eq!(pad(r#"let s = "abc"; s.pad(-4, 'x'); s"#).unwrap(), "abc");
        // Rhai's own loops forever here.
        assert_eq!(pad(r#"let s = "abc"; s.pad(10, ""); s"#).unwrap(), "abc");
        assert_eq!(pad(r#"let s = ""; s.pad(100, 'x'); s"#).unwrap().len(), 100);
        let e = pad(r#"let s = ""; s.pad(101, 'x'); s"#).unwrap_err();
        assert!(e.contains("Length of string"), "{e}");
        // 60 characters of 2 bytes: 120 bytes, over the limit.
        let e = pad(r#"let s = ""; s.pad(60, 'é'); s"#).unwrap_err();
        assert!(e.contains("Length of string"), "{e}");
    }
}
