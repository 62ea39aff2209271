//! Hostile scripts (issue 18, "Rhai"): files that are not files, memory bombs through
//! containers, loops of costly calls, scripts with too many functions. Each must stop with
//! a typed error naming the limit, after a bounded amount of work and memory. Nothing here
//! measures wall time: the bounds are asserted as error kinds, operation counts and memory.

mod common;

use common::character;
use puppetry_script::{Limit, Limits, MAX_CHAINS, Script, ScriptError};
use std::path::{Path, PathBuf};

fn tmp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("puppetry-script-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The error of binding `source` to the test character and evaluating one frame.
fn err(source: &str) -> ScriptError {
    match character(source) {
        Err(e) => e,
        Ok(mut c) => c.evaluate(0.0).expect_err("the script should fail"),
    }
}

/// The limit a script ran into, or a panic showing the error it gave instead.
#[track_caller]
fn limit_of(e: &ScriptError) -> Limit {
    match e {
        ScriptError::LimitExceeded { limit, .. } => *limit,
        other => panic!("expected a limit error, got: {other}"),
    }
}

/// The operations charged beyond Rhai's own count, from an operation-limit message.
#[track_caller]
fn charged_operations(e: &ScriptError) -> u64 {
    let msg = e.to_string();
    let Some(end) = msg.find(" of them charged") else {
        panic!("no charged operations in: {msg}");
    };
    let start = msg[..end].rfind(' ').map_or(0, |i| i + 1);
    msg[start..end]
        .parse()
        .unwrap_or_else(|_| panic!("no count in: {msg}"))
}

/// Peak resident memory of this test process, bytes (Linux only).
fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Every test in this file together stays far below what the bombs would take unchecked
/// (gigabytes).
const MEMORY_BUDGET: u64 = 512 << 20;

#[track_caller]
fn assert_memory_within_budget() {
    if let Some(peak) = peak_resident_bytes() {
        assert!(
            peak < MEMORY_BUDGET,
            "peak resident memory {} MiB is over {} MiB",
            peak >> 20,
            MEMORY_BUDGET >> 20
        );
    }
}

#[cfg(unix)]
#[test]
fn a_device_as_script_is_refused_naming_the_file() {
    let e = Script::from_file(Path::new("/dev/zero")).unwrap_err();
    let ScriptError::Read { path, source } = &e else {
        panic!("expected a read error, got {e}")
    };
    assert_eq!(path, Path::new("/dev/zero"));
    assert!(
        matches!(source, puppetry_io::ReadError::NotRegular { .. }),
        "{source}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("/dev/zero") && msg.contains("not a regular file"),
        "{msg}"
    );
}

#[cfg(unix)]
#[test]
fn a_named_pipe_as_script_is_refused_without_blocking() {
    let fifo = tmp_dir().join("script.rhai");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success(), "mkfifo failed");
    // Opening a FIFO for reading blocks until a writer comes: run the load on its own
    // thread so a regression fails the test instead of hanging it.
    let (send, receive) = std::sync::mpsc::channel();
    let path = fifo.clone();
    std::thread::spawn(move || {
        let _ = send.send(
            Script::from_file(&path)
                .map(|_| ())
                .map_err(|e| e.to_string()),
        );
    });
    let result = receive
        .recv_timeout(std::time::Duration::from_secs(30))
        .expect("loading a named pipe blocked");
    let _ = std::fs::remove_file(&fifo);
    let msg = result.expect_err("a named pipe is not a script");
    assert!(
        msg.contains("script.rhai") && msg.contains("named pipe"),
        "{msg}"
    );
}

#[test]
fn a_script_over_the_size_limit_is_refused_before_it_is_read() {
    let path = tmp_dir().join("huge.rhai");
    let size = puppetry_io::MAX_SCRIPT_FILE + 1;
    let file = std::fs::File::create(&path).expect("create");
    file.set_len(size).expect("set_len");
    drop(file);
    let e = Script::from_file(&path).unwrap_err();
    let _ = std::fs::remove_file(&path);
    assert!(
        matches!(
            &e,
            ScriptError::Read {
                source: puppetry_io::ReadError::TooLarge { .. },
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("huge.rhai"), "{e}");

    // The same limit holds for script text handed over directly.
    let text = " ".repeat(usize::try_from(size).expect("fits"));
    let e = Script::from_source("big.rhai", &text, &Limits::default()).unwrap_err();
    assert_eq!(limit_of(&e), Limit::ScriptSize, "{e}");
    assert!(e.to_string().starts_with("big.rhai:"), "{e}");
}

#[test]
fn a_missing_or_non_utf8_script_names_the_file() {
    let e = Script::from_file(Path::new("no/such/script.rhai")).unwrap_err();
    assert!(e.to_string().contains("no/such/script.rhai"), "{e}");
    let path = tmp_dir().join("latin1.rhai");
    std::fs::write(&path, [b'/', b'/', 0xe9, b'\n']).expect("write");
    let e = Script::from_file(&path).unwrap_err();
    let _ = std::fs::remove_file(&path);
    assert!(
        e.to_string().contains("latin1.rhai") && e.to_string().contains("UTF-8"),
        "{e}"
    );
}

#[test]
fn a_map_of_large_strings_stops_at_the_string_limit() {
    // 32 KiB strings, each a new allocation, into one map: 3 GB before the operation limit
    // if only the elements were checked.
    let e = err(r#"
        fn frame(t) {
            let s = "";
            s.pad(32768, 'x');
            let m = #{};
            for i in 0..100000 {
                m[`k${i}`] = s + i;
            }
        }
    "#);
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
    assert!(e.to_string().contains("Length of string"), "{e}");
    assert!(e.to_string().contains("(in frame)"), "{e}");
    assert_memory_within_budget();
}

#[test]
fn property_assignment_and_methods_on_this_are_checked_too() {
    let e = err(r#"
        fn add(i, s) { this[`k${i}`] = s + i; }
        fn frame(t) {
            let s = "";
            s.pad(32768, 'x');
            let m = #{};
            for i in 0..100000 { m.add(i, s); }
        }
    "#);
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
    let e = err(r#"
        fn frame(t) {
            let s = "";
            s.pad(32768, 'x');
            let m = #{ inner: #{} };
            for i in 0..100000 { m.inner[`k${i}`] = s + i; }
        }
    "#);
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
    assert_memory_within_budget();
}

#[test]
fn an_array_filled_with_large_strings_stops_at_the_string_limit() {
    let e = err(r#"
        fn frame(t) {
            let s = "";
            s.pad(30000, 'x');
            let a = [];
            a.pad(50000, ());
            for i in 0..50000 { a[i] = s + i; }
        }
    "#);
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
    assert_memory_within_budget();
}

#[test]
fn a_map_that_only_grows_stops_at_the_map_limit() {
    // Never used as a whole value: the element assignments alone must hit the limit.
    let e = err("fn frame(t) { let m = #{}; for i in 0..100000 { m[`k${i}`] = i; } }");
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
    assert!(e.to_string().contains("Size of object map"), "{e}");
}

#[test]
fn long_map_keys_count_as_strings() {
    let e = err(r#"
        fn frame(t) {
            let s = "";
            s.pad(30000, 'k');
            let m = #{};
            for i in 0..10000 { m[s + i] = 0; }
        }
    "#);
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
    assert!(e.to_string().contains("Length of string"), "{e}");
    assert_memory_within_budget();
}

#[test]
fn deep_nesting_stops_at_the_nesting_limit() {
    // Rhai measures and drops nested values recursively: 100 000 levels would overflow
    // the stack.
    let e = err("fn frame(t) { let a = []; for i in 0..100000 { a = [a]; } }");
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
    assert!(e.to_string().contains("Nesting"), "{e}");
    let e = err("fn frame(t) { let m = #{}; for i in 0..100000 { m = #{ m: m }; } }");
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
    // Nesting within the limit is fine.
    character("fn frame(t) { let a = []; for i in 0..50 { a = [a]; } let b = a; }\nfn setup() {}")
        .unwrap()
        .evaluate(0.0)
        .unwrap();
}

#[test]
fn padding_strings_in_a_loop_stops_at_the_operation_limit() {
    // One Rhai operation each, 60 000 characters written each.
    let e = err(r#"fn frame(t) { loop { let s = ""; s.pad(60000, 'x'); } }"#);
    assert_eq!(limit_of(&e), Limit::Operations, "{e}");
    let charged = charged_operations(&e);
    assert!(
        charged > Limits::default().max_operations / 2,
        "the padding should be most of the budget, charged {charged}: {e}"
    );
    let e = err(r#"fn frame(t) { loop { let s = ""; s.pad(60000, "xy"); } }"#);
    assert_eq!(limit_of(&e), Limit::Operations, "{e}");
    let e = err("fn frame(t) { loop { let a = []; a.pad(100000, 0); } }");
    assert_eq!(limit_of(&e), Limit::Operations, "{e}");
    assert!(
        charged_operations(&e) > Limits::default().max_operations / 2,
        "{e}"
    );
    // Padding past the string limit fails at once.
    let e = err(r#"fn frame(t) { let s = ""; s.pad(100000, 'x'); }"#);
    assert_eq!(limit_of(&e), Limit::DataSize, "{e}");
}

#[test]
fn a_million_api_calls_stop_at_the_operation_limit() {
    let e = err(r#"
        fn setup() {
            for i in 0..1000000 { chain("arm", "A", "C"); }
        }
    "#);
    assert_eq!(limit_of(&e), Limit::Operations, "{e}");
    assert!(e.to_string().contains("(in setup)"), "{e}");
    let charged = charged_operations(&e);
    assert!(
        charged > Limits::default().max_operations / 2,
        "the API calls should be most of the budget, charged {charged}: {e}"
    );
    // Queries and target updates are charged the same way.
    let e = err(r#"
        fn setup() { chain("arm", "A", "C"); }
        fn frame(t) {
            loop { target("arm", joint_position("C")); set_weight("Lift", 1.0); }
        }
    "#);
    assert_eq!(limit_of(&e), Limit::Operations, "{e}");
    assert!(
        charged_operations(&e) > Limits::default().max_operations / 2,
        "{e}"
    );
}

#[test]
fn declaring_distinct_chains_stops_at_the_chain_limit() {
    let e = err(r#"fn setup() { let i = 0; loop { chain(`c${i}`, "A", "C"); i += 1; } }"#);
    let msg = e.to_string();
    assert!(matches!(e, ScriptError::Runtime { .. }), "{msg}");
    assert!(
        msg.contains(&format!("at most {MAX_CHAINS} chains")) && msg.contains("\"c256\""),
        "{msg}"
    );
    // Redeclaring one of them is still allowed at the limit.
    let mut src = String::from("fn setup() {\n");
    for i in 0..MAX_CHAINS {
        src.push_str(&format!("chain(\"c{i}\", \"A\", \"C\");\n"));
    }
    src.push_str("chain(\"c0\", \"A\", \"B\");\n}\n");
    let c = character(&src).unwrap();
    drop(c);
}

#[test]
fn copying_or_scanning_a_large_array_in_a_loop_is_charged() {
    for body in [
        "let b = a;",
        "a.contains(1);",
        "let n = a.len();",
        "let c = a == a;",
    ] {
        let e = err(&format!(
            "fn frame(t) {{ let a = []; a.pad(100000, 0); loop {{ {body} }} }}"
        ));
        assert_eq!(limit_of(&e), Limit::Operations, "{body}: {e}");
        assert!(
            charged_operations(&e) > Limits::default().max_operations / 2,
            "{body}: {e}"
        );
    }
}

#[test]
fn closures_called_by_native_functions_count_against_the_limit() {
    // Rhai runs each call back on a copy of the operation count and drops what was
    // counted there: 1 000 closures of 15 000 operations each used to finish.
    let e = err(r#"
        fn frame(t) {
            let a = [];
            a.pad(1000, 0);
            let b = a.map(|x| { let s = 0; for i in 0..5000 { s += i; } s });
        }
    "#);
    assert_eq!(limit_of(&e), Limit::Operations, "{e}");
    // Each call back copies the call stack's arguments: a large argument of the calling
    // function makes every element of a small `contains` cost its size.
    let e = err(r#"
        fn look(big, small) { for i in 0..1000000 { small.contains(7); } }
        fn frame(t) {
            let big = [];
            big.pad(100000, 0);
            look(big, [1, 2, 3, 4, 5, 6, 7]);
        }
    "#);
    assert_eq!(limit_of(&e), Limit::Operations, "{e}");
    assert!(
        charged_operations(&e) > Limits::default().max_operations / 2,
        "{e}"
    );
}

#[test]
fn a_script_with_too_many_functions_is_refused_while_compiling() {
    let max = Limits::default().max_functions;
    let mut src = String::with_capacity(150_000 * 16);
    for i in 0..150_000 {
        src.push_str(&format!("fn f{i}() {{ }}\n"));
    }
    assert!((src.len() as u64) < puppetry_io::MAX_SCRIPT_FILE);
    let e = Script::from_source("many.rhai", &src, &Limits::default()).unwrap_err();
    assert_eq!(limit_of(&e), Limit::Functions, "{e}");
    let location = e.location().expect("a location");
    assert_eq!(location.line, Some(max + 1), "{e}");
    assert!(e.to_string().contains(&format!("({max})")), "{e}");
    // Closures count as functions.
    let mut src = String::from("fn setup() {\n");
    for _ in 0..=max {
        src.push_str("let f = || 1;\n");
    }
    src.push_str("}\n");
    let e = Script::from_source("closures.rhai", &src, &Limits::default()).unwrap_err();
    assert_eq!(limit_of(&e), Limit::Functions, "{e}");
    // Up to the limit is fine.
    let src: String = (0..max).map(|i| format!("fn f{i}() {{ }}\n")).collect();
    Script::from_source("ok.rhai", &src, &Limits::default()).unwrap();
}

#[test]
fn ordinary_data_work_fits_the_budget() {
    // Tables of a few thousand entries, built element by element and read back, in one
    // call. (`push` copies the whole array each time, through the debugger's call stack;
    // padding first and assigning elements does not.)
    let mut c = character(
        r#"
        fn setup() {
            let pts = [];
            for i in 0..1000 { pts.push(vec3(i, 0, 0)); }
            let table = [];
            table.pad(5000, vec3());
            for i in 0..5000 { table[i] = vec3(i, 0, 0); }
            let total = 0.0;
            for p in table { total += p.x; }
            let m = #{};
            for i in 0..2000 { m[`k${i}`] = i; }
            let grid = [];
            grid.pad(5000, 0.0);
            for i in 0..5000 { grid[i] = i * 0.5; }
            let names = joint_names();
            chain("arm", names[1], names[3]);
            ik_iterations("arm", 50);
        }
        fn frame(t) {
            target("arm", joint_position("C") + vec3(0, 0.1 * t, 0));
        }
        "#,
    )
    .unwrap();
    for k in 0..10 {
        c.evaluate(k as f32 / 30.0).unwrap();
    }
}
