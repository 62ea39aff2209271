//! The operation budget of one call, charged in proportion to the work done, and the size
//! checks Rhai leaves out.
//!
//! Rhai counts one operation per expression or statement, whatever the data it touches, and
//! checks a string, array or map against its size limit only when the value comes out of
//! a function or operator — not when an element of a container is assigned. Two kinds of
//! script slip through that:
//!
//! - **Work per operation.** Reading a variable as a value copies it (a whole
//!   100 000-element array), every native call copies its arguments for the debugger's call
//!   stack, `s.pad(60000, 'x')` writes 60 000 characters, a host API call looks things up
//!   and evaluates poses: one operation each, so a loop runs for tens of seconds inside the
//!   operation limit.
//! - **Memory through element assignment.** `m[key] = s + i` checks the new element only,
//!   so a map of 32 KiB strings grows by gigabytes before the operation limit stops it.
//!
//! A third comes from Rhai itself: a native function that calls back into the engine
//! (`contains` comparing each element, `map` calling its closure) does so on a copy of the
//! call's state, copying the call stack's arguments each time and dropping the operations
//! counted there, so 1 000 closures of 900 000 operations each all run.
//!
//! The meter closes all three from the engine's debugger hook, which sees every step and
//! every function exit, and keeps its own count of the call's operations:
//!
//! ```text
//!  step on a variable read as a value ──▶ measure it (limits checked) ───────────┐
//!  step on `root[..] = v` / `root.x = v` ─▶ re-measure root every few assignments ┤ units
//!  a function returns ──▶ its arguments, its result (+ the call stack if called  │
//!                         back by a native function, + the length `pad` asked)  ─┘
//!  host API call ──▶ Meter::charge ──▶ pending operations
//!
//!  Rhai's operations (every copy of the count) + units / 8 + pending > limit
//!      ──▶ ErrorTooManyOperations at this step
//! ```
//!
//! Work is counted in units ([`UNITS_PER_OPERATION`] to one operation): one per array
//! element, [`MAP_ENTRY_UNITS`] per map entry, [`BOXED_UNITS`] more per `vec3` or `quat`,
//! one per [`BYTES_PER_UNIT`] bytes of string, BLOB or long map key. Measuring a value is
//! itself work of the same size, so the checks cost the script, not the host. The rates
//! were set from measurements: an operation of plain arithmetic, copying eight integers
//! and copying one `vec3` element take about the same time.

use crate::types::NativeResult;
use rhai::debugger::DebuggerEvent;
use rhai::{ASTNode, Dynamic, EvalAltResult, EvalContext, Expr, ImmutableString, Position, Stmt};
use std::collections::HashSet;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

/// Units of work that make one operation. One operation of plain arithmetic takes about
/// as long as copying eight array elements (measured with the debugger hook in place).
pub(crate) const UNITS_PER_OPERATION: u64 = 8;
/// Units per map entry (an entry costs about four array elements to copy or compare).
pub(crate) const MAP_ENTRY_UNITS: u64 = 4;
/// Bytes of string or BLOB per unit (128 bytes make one operation).
pub(crate) const BYTES_PER_UNIT: u64 = 16;
/// Deepest nesting of arrays and maps a value may have. Rhai measures and drops nested
/// values recursively, so a value nested 100 000 deep (within the array limit) could
/// overflow the stack.
pub const MAX_NESTING: usize = 64;
/// Map keys up to this many bytes live inside the entry (Rhai's inline identifier); longer
/// keys are heap strings and count towards the string limit.
const INLINE_KEY_BYTES: usize = 23;
/// Extra units per value of a host type (`vec3`, `quat`): Rhai boxes them, so copying one
/// allocates.
pub(crate) const BOXED_UNITS: u64 = 6;
/// An element assignment re-measures its container every `units / REMEASURE_UNITS`
/// assignments (every one while it is small): about 16 operations per assignment.
const REMEASURE_UNITS: u64 = 128;
/// Chain roots remembered at once (stale ones come from chains aborted by a caught error).
const MAX_CHAIN_ROOTS: usize = 256;

/// The size limits a value is measured against (from [`crate::Limits`]).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SizeLimits {
    /// Total string bytes in one value (long map keys included).
    pub string_bytes: usize,
    /// Total array elements (nested included) and BLOB bytes in one value.
    pub array_elements: usize,
    /// Total map entries (nested included) in one value.
    pub map_entries: usize,
}

/// What a value holds, nested contents included.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Size {
    /// Array elements and BLOB bytes (Rhai counts both against the array limit).
    pub elements: usize,
    /// BLOB bytes (also in `elements`).
    pub blob_bytes: usize,
    /// Map entries.
    pub entries: usize,
    /// String bytes, map keys longer than the inline size included.
    pub string_bytes: usize,
    /// Values of host types (boxed by Rhai).
    pub boxed: usize,
}

impl Size {
    /// The work of copying or scanning the value once, in units.
    pub fn units(&self) -> u64 {
        let elements = (self.elements - self.blob_bytes) as u64;
        elements
            + BOXED_UNITS * self.boxed as u64
            + MAP_ENTRY_UNITS * self.entries as u64
            + (self.string_bytes + self.blob_bytes) as u64 / BYTES_PER_UNIT
    }
}

/// Which limit a value is over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Over {
    Strings,
    Array,
    Map,
    Nesting,
}

impl Over {
    fn error(self, limits: &SizeLimits, pos: Position) -> Box<EvalAltResult> {
        let what = match self {
            Self::Strings => format!(
                "Length of string (all strings in the value together, {} bytes)",
                limits.string_bytes
            ),
            Self::Array => format!(
                "Size of array/BLOB (nested elements included, {})",
                limits.array_elements
            ),
            Self::Map => format!(
                "Size of object map (nested entries included, {})",
                limits.map_entries
            ),
            Self::Nesting => format!("Nesting of arrays and maps ({MAX_NESTING} levels)"),
        };
        Box::new(EvalAltResult::ErrorDataTooLarge(what, pos))
    }
}

/// Measures `value` into `size`, stopping at the first limit it is over. Shared values
/// (captured by closures) are measured through their lock; one that is locked (the
/// native function running holds it) counts as a single value.
pub(crate) fn measure(
    value: &Dynamic,
    depth: usize,
    limits: &SizeLimits,
    size: &mut Size,
) -> Result<(), Over> {
    if value.is_shared() {
        return match value.read_lock::<Dynamic>() {
            Some(inner) if !inner.is_shared() => measure(&inner, depth, limits, size),
            _ => Ok(()),
        };
    }
    if value.is_string() {
        if let Ok(s) = value.as_immutable_string_ref() {
            size.string_bytes += s.len();
        }
    } else if value.is_blob() {
        if let Ok(b) = value.as_blob_ref() {
            size.elements += b.len();
            size.blob_bytes += b.len();
        }
    } else if value.is_array() {
        if depth >= MAX_NESTING {
            return Err(Over::Nesting);
        }
        if let Ok(items) = value.as_array_ref() {
            for item in items.iter() {
                size.elements += 1;
                if size.elements > limits.array_elements {
                    return Err(Over::Array);
                }
                measure(item, depth + 1, limits, size)?;
            }
        }
    } else if value.is_map() {
        if depth >= MAX_NESTING {
            return Err(Over::Nesting);
        }
        if let Ok(map) = value.as_map_ref() {
            for (key, item) in map.iter() {
                size.entries += 1;
                if size.entries > limits.map_entries {
                    return Err(Over::Map);
                }
                if key.len() > INLINE_KEY_BYTES {
                    size.string_bytes += key.len();
                }
                measure(item, depth + 1, limits, size)?;
            }
        }
    } else if value.is_fnptr() {
        if let Some(f) = value.read_lock::<rhai::FnPtr>() {
            for item in f.curry() {
                measure(item, depth + 1, limits, size)?;
            }
        }
    } else if !(value.is_unit()
        || value.is_int()
        || value.is_float()
        || value.is_bool()
        || value.is_char())
    {
        size.boxed += 1;
    }
    if size.elements > limits.array_elements {
        return Err(Over::Array);
    }
    if size.string_bytes > limits.string_bytes {
        return Err(Over::Strings);
    }
    Ok(())
}

/// The container an element assignment went into.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Root {
    Variable(ImmutableString),
    This,
}

/// Element assignments into one container since it was last measured.
#[derive(Debug)]
struct Assigned {
    root: Root,
    /// Assignments since the last measurement.
    count: u64,
    /// Assignments between measurements (1 for small containers).
    interval: u64,
}

#[derive(Debug, Default)]
struct State {
    /// Work below one operation, carried to the next charge.
    units: u64,
    /// Positions of variables stepped on as the root of an index or property chain, not
    /// read as a whole value.
    chain_roots: Vec<Position>,
    /// The container of the latest element assignment.
    assigned: Option<Assigned>,
    /// Rhai operations seen in this call, over every copy of the count.
    counted: u64,
    /// The operation count at the last event.
    last_count: u64,
    /// Names of the script's own functions (closures included): a call whose caller is
    /// not one of them was made by a native function.
    script_functions: HashSet<String>,
}

#[derive(Debug, Default)]
struct Inner {
    limits: SizeLimits,
    /// [`crate::Limits::max_operations`] (0: no limit).
    max_operations: u64,
    /// The last step's position, packed as `line << 16 | column` (0: none).
    last_position: AtomicU32,
    /// Operations charged by native functions, not yet accounted.
    pending: AtomicU64,
    /// Operations charged in the current call, in total.
    charged: AtomicU64,
    state: Mutex<State>,
}

/// The meter of one script: shared by the engine's debugger hook and the host API.
#[derive(Clone, Debug, Default)]
pub(crate) struct Meter(Arc<Inner>);

impl Meter {
    /// A meter measuring values against `limits` and stopping a call at
    /// `max_operations`.
    pub fn new(limits: SizeLimits, max_operations: u64) -> Self {
        Self(Arc::new(Inner {
            limits,
            max_operations,
            ..Inner::default()
        }))
    }

    /// Tells the meter the names of the script's functions (closures included).
    pub fn set_script_functions(&self, names: impl IntoIterator<Item = String>) {
        self.state().script_functions = names.into_iter().collect();
    }

    /// Starts a new call: no position, nothing counted or charged.
    pub fn reset(&self) {
        self.0.last_position.store(0, Ordering::Relaxed);
        self.0.pending.store(0, Ordering::Relaxed);
        self.0.charged.store(0, Ordering::Relaxed);
        let mut state = self.state();
        let script_functions = std::mem::take(&mut state.script_functions);
        *state = State {
            script_functions,
            ..State::default()
        };
    }

    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        self.0.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Charges `operations` for work a native function does; they count from the script's
    /// next step or function exit.
    pub fn charge(&self, operations: u64) {
        self.0.pending.fetch_add(operations, Ordering::Relaxed);
    }

    /// Operations charged in the current call so far (beyond Rhai's own count).
    pub fn charged(&self) -> u64 {
        self.0.charged.load(Ordering::Relaxed) + self.0.pending.load(Ordering::Relaxed)
    }

    /// The position of the last step, or `Position::NONE`. Rhai reports the sandbox limits
    /// without a position when they are raised deep inside a script function.
    pub fn last_position(&self) -> Position {
        let packed = self.0.last_position.load(Ordering::Relaxed);
        if packed == 0 {
            Position::NONE
        } else {
            Position::new((packed >> 16) as u16, (packed & 0xffff) as u16)
        }
    }

    fn store_position(&self, pos: Position) {
        if let (Some(line), Some(col)) = (pos.line(), pos.position()) {
            let packed = (line.min(0xffff) as u32) << 16 | col.min(0xffff) as u32;
            self.0.last_position.store(packed, Ordering::Relaxed);
        }
    }

    /// The debugger hook: called by Rhai at every step and function exit.
    pub fn on_event(
        &self,
        ctx: &mut EvalContext,
        event: &DebuggerEvent,
        node: ASTNode,
        pos: Position,
    ) -> NativeResult<()> {
        let mut units = 0;
        match event {
            DebuggerEvent::Step => {
                self.store_position(pos);
                units += self.on_step(ctx, node, pos)?;
            }
            DebuggerEvent::FunctionExitWithValue(result) => {
                units += self.size_units(result);
                units += self.call_units(ctx);
            }
            DebuggerEvent::FunctionExitWithError(_) => units += self.call_units(ctx),
            _ => {}
        }
        self.account(ctx, units, pos)
    }

    /// The work of the call that is returning, beyond its result: copying its arguments
    /// for the call stack, the length `pad` asked for, and — for a call a native function
    /// made back into the engine (`contains` comparing each element, `map` calling its
    /// closure) — the copy of the whole call stack Rhai makes for each such call.
    fn call_units(&self, ctx: &EvalContext) -> u64 {
        let Some(stack) = ctx.debugger().map(|d| d.call_stack()) else {
            return 0;
        };
        let Some((frame, outer)) = stack.split_last() else {
            return 0;
        };
        let mut units = frame.args.iter().map(|a| self.size_units(a)).sum::<u64>();
        units += padded_units(&frame.fn_name, &frame.args);
        let called_back = outer.last().is_some_and(|caller| {
            !self
                .state()
                .script_functions
                .contains(caller.fn_name.as_str())
        });
        if called_back {
            units += outer
                .iter()
                .flat_map(|f| f.args.iter())
                .map(|a| self.size_units(a))
                .sum::<u64>();
        }
        units
    }

    /// Counts Rhai's operations since the last event and `units` of work plus the pending
    /// host charges, and stops the script when the total is over the limit. Rhai's own
    /// count cannot carry the charges: a native function calling back into the engine
    /// works on a copy of it and drops what was counted there.
    fn account(&self, ctx: &EvalContext, units: u64, pos: Position) -> NativeResult<()> {
        let now = ctx.global_runtime_state().num_operations;
        let mut state = self.state();
        // A copy of the count (inside a call back) starts from where its caller was; only
        // what is added on top of the count last seen is new.
        state.counted += now.saturating_sub(state.last_count);
        state.last_count = now;
        state.units += units;
        let operations =
            self.0.pending.swap(0, Ordering::Relaxed) + state.units / UNITS_PER_OPERATION;
        state.units %= UNITS_PER_OPERATION;
        let charged = self.0.charged.fetch_add(operations, Ordering::Relaxed) + operations;
        if self.0.max_operations > 0 && state.counted.max(now) + charged > self.0.max_operations {
            return Err(Box::new(EvalAltResult::ErrorTooManyOperations(pos)));
        }
        Ok(())
    }

    /// Units of copying `value` once (no limit check: the value exists already).
    fn size_units(&self, value: &Dynamic) -> u64 {
        let mut size = Size::default();
        // Over a limit: stop there; what was counted is charged.
        let _ = measure(value, 0, &self.0.limits, &mut size);
        size.units()
    }

    /// Measures `value` against the limits: its units, or the limit error at `pos`.
    fn checked_units(&self, value: &Dynamic, pos: Position) -> NativeResult<u64> {
        let mut size = Size::default();
        match measure(value, 0, &self.0.limits, &mut size) {
            Ok(()) => Ok(size.units()),
            Err(over) => Err(over.error(&self.0.limits, pos)),
        }
    }

    fn on_step(&self, ctx: &mut EvalContext, node: ASTNode, pos: Position) -> NativeResult<u64> {
        match node {
            ASTNode::Expr(Expr::Dot(x, ..) | Expr::Index(x, ..)) => {
                if let Expr::Variable(..) = x.lhs {
                    self.push_chain_root(x.lhs.position());
                }
                Ok(0)
            }
            ASTNode::Expr(var @ Expr::Variable(..)) => {
                if self.pop_chain_root(var.position()) {
                    return Ok(0);
                }
                let (units, measured) = with_variable(ctx, var, |v| self.checked_units(v, pos));
                Ok(units + measured.transpose()?.unwrap_or(0))
            }
            ASTNode::Expr(Expr::ThisPtr(..)) => match ctx.this_ptr() {
                Some(this) => self.checked_units(this, pos),
                None => Ok(0),
            },
            ASTNode::Stmt(Stmt::Assignment(x)) => self.on_element_assignment(ctx, &x.1.lhs, pos),
            _ => Ok(0),
        }
    }

    fn push_chain_root(&self, pos: Position) {
        let mut state = self.state();
        if state.chain_roots.len() >= MAX_CHAIN_ROOTS {
            state.chain_roots.remove(0);
        }
        state.chain_roots.push(pos);
    }

    /// True when `pos` is a chain root stepped on before (forgotten now, with any stale
    /// roots above it).
    fn pop_chain_root(&self, pos: Position) -> bool {
        let mut state = self.state();
        match state.chain_roots.iter().rposition(|p| *p == pos) {
            Some(i) => {
                state.chain_roots.truncate(i);
                true
            }
            None => false,
        }
    }

    /// `root[..] = v`, `root.x = v` (and `op=`): Rhai checks only the element, so the
    /// container is measured here, every assignment while it is small and every
    /// `units / REMEASURE_UNITS` assignments once it is large. Between two measurements
    /// it grows by at most that many elements, each within the limits (and each charged
    /// when it was read).
    fn on_element_assignment(
        &self,
        ctx: &mut EvalContext,
        lhs: &Expr,
        pos: Position,
    ) -> NativeResult<u64> {
        let (root_expr, root) = match lhs {
            Expr::Index(x, ..) | Expr::Dot(x, ..) => match &x.lhs {
                Expr::Variable(v, ..) => (&x.lhs, Root::Variable(v.1.clone())),
                Expr::ThisPtr(..) => (&x.lhs, Root::This),
                _ => return Ok(0),
            },
            _ => return Ok(0),
        };
        if let Expr::Variable(..) = root_expr {
            self.push_chain_root(root_expr.position());
        }
        let due = {
            let mut state = self.state();
            match &mut state.assigned {
                Some(a) if a.root == root => {
                    a.count += 1;
                    a.count >= a.interval
                }
                other => {
                    *other = Some(Assigned {
                        root: root.clone(),
                        count: 0,
                        interval: 1,
                    });
                    true
                }
            }
        };
        if !due {
            return Ok(0);
        }
        let measure_root = |v: &Dynamic| self.checked_units(v, pos);
        let (lookup_units, measured) = match &root {
            Root::Variable(_) => with_variable(ctx, root_expr, measure_root),
            Root::This => (0, ctx.this_ptr().map(measure_root)),
        };
        let Some(units) = measured.transpose()? else {
            return Ok(lookup_units);
        };
        if let Some(a) = &mut self.state().assigned {
            a.count = 0;
            a.interval = (units / REMEASURE_UNITS).max(1);
        }
        Ok(lookup_units + units)
    }
}

/// `pad(len, ..)` grows its receiver to `len` in place: the call's arguments (copied
/// before the call) do not show that, so the length asked for is charged.
fn padded_units(name: &str, args: &[Dynamic]) -> u64 {
    if name != "pad" || args.len() < 2 {
        return 0;
    }
    let Ok(len) = args[1].as_int() else {
        return 0;
    };
    let len = u64::try_from(len).unwrap_or(0);
    if args[0].is_array() {
        len
    } else {
        len / BYTES_PER_UNIT
    }
}

/// Runs `f` on the value of a variable expression, in place; returns the units of finding
/// it and what `f` returned (`None`: no such variable). Script constants (`global::NAME`)
/// are looked up among the global constants.
fn with_variable<R>(
    ctx: &EvalContext,
    var: &Expr,
    f: impl FnOnce(&Dynamic) -> R,
) -> (u64, Option<R>) {
    let Expr::Variable(v, ..) = var else {
        return (0, None);
    };
    let name = v.1.as_str();
    if !v.2.is_empty() {
        let Some(constants) = ctx.global_runtime_state().constants.as_ref() else {
            return (0, None);
        };
        let found = rhai::locked_read(constants).and_then(|c| c.get(name).map(f));
        return (1, found);
    }
    // Innermost first, as Rhai looks them up; every variable passed over is a unit.
    for (passed, (n, _, value)) in ctx.scope().iter_raw().enumerate() {
        if n == name {
            return (passed as u64, Some(f(value)));
        }
    }
    (ctx.scope().len() as u64, None)
}
