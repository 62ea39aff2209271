//! The sandboxed Rhai engine every script runs in.
//!
//! Rhai itself has no file, network, process or clock access. On top of that the engine
//! here: has no module resolver and forbids `import` and `eval` (a script is one
//! self-contained file), and bounds every call of `setup` / `frame` by [`Limits`], so an
//! endless loop, endless recursion or a memory bomb stops with
//! [`crate::ScriptError::LimitExceeded`] instead of hanging or exhausting the host.
//! `print` and `debug` go to the `log` crate (target `puppetry_script`, levels info and
//! debug).

use rhai::{Engine, Position};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

/// The position of the last statement or expression the engine stepped on, so that errors
/// Rhai reports without a position (the sandbox limits, raised deep inside a script
/// function, lose theirs at the function boundary) still get a line and column.
#[derive(Clone, Debug, Default)]
pub(crate) struct LastPosition(Arc<AtomicU32>);

impl LastPosition {
    /// Forgets the position (before a new call).
    pub fn reset(&self) {
        self.0.store(0, Ordering::Relaxed);
    }

    fn store(&self, pos: Position) {
        if let (Some(line), Some(col)) = (pos.line(), pos.position()) {
            let packed = (line.min(0xffff) as u32) << 16 | col.min(0xffff) as u32;
            self.0.store(packed, Ordering::Relaxed);
        }
    }

    /// The last position, or `Position::NONE`.
    pub fn get(&self) -> Position {
        let packed = self.0.load(Ordering::Relaxed);
        if packed == 0 {
            Position::NONE
        } else {
            Position::new((packed >> 16) as u16, (packed & 0xffff) as u16)
        }
    }
}

/// Resource limits of one script. The operation limit and the data-size limits apply to
/// each call of `setup` and `frame` separately (and to the top-level statements once).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Rhai operations (roughly: expressions evaluated) per call. Default 1 000 000, far more
    /// than a frame needs, and stops an endless loop within about a tenth of a second.
    pub max_operations: u64,
    /// Nesting depth of script function calls. Default 64.
    pub max_call_levels: usize,
    /// Longest string, in bytes. Default 64 KiB.
    pub max_string_size: usize,
    /// Largest array, in elements (nested arrays count all their elements). Default 100 000.
    pub max_array_size: usize,
    /// Largest object map, in entries. Default 10 000.
    pub max_map_size: usize,
    /// Deepest expression nesting (also inside functions). Default 64.
    pub max_expr_depth: usize,
    /// Most variables alive at once. Default 10 000.
    pub max_variables: usize,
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
        }
    }
}

/// A Rhai engine with the sandbox and limits applied and the `vec3` / `quat` types
/// registered, but none of the character API (see [`crate::Script`]).
#[must_use]
pub fn sandboxed_engine(limits: &Limits) -> Engine {
    sandboxed_engine_tracking(limits, &LastPosition::default())
}

/// As [`sandboxed_engine`], recording the position of every step into `last`.
pub(crate) fn sandboxed_engine_tracking(limits: &Limits, last: &LastPosition) -> Engine {
    let mut engine = Engine::new();
    let last = last.clone();
    // Rhai marks its debugger interface volatile; only the step positions are used here.
    #[allow(deprecated)]
    engine.register_debugger(
        |_, debugger| debugger,
        move |_, event, _, _, pos| {
            if matches!(event, rhai::debugger::DebuggerEvent::Step) {
                last.store(pos);
            }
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
    engine
}
