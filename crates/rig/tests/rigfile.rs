//! Rig files: every kind parses to the right limits, every bad value is an error naming
//! the line, and names are checked against a skeleton.

use puppetry_rig::glam::Vec3;
use puppetry_rig::rigfile::{
    IK_SOLVER_SPELLINGS, IK_SOLVERS, Location, MAX_CHAINS, MAX_DH_ROWS, MAX_JOINTS, MAX_NAME_LEN,
    RigFileProblem, is_known_solver,
};
use puppetry_rig::{
    DhJoint, JointKind, RawJoint, RawSkeleton, RigFile, RigFileError, Skeleton, Transform,
};
use std::f32::consts::PI;
use std::path::Path;

const ISSUE_EXAMPLE: &str = r#"[joints.elbow]
kind = "hinge"            # revolute, 1 DOF
axis = [0, 0, 1]
limits_deg = [-150, 0]
[joints.shoulder]
kind = "ball"             # revolute, 3 DOF: swing cone + twist range
swing_deg = 80
twist_deg = [-45, 45]
[joints.wrist]
kind = "universal"        # revolute, 2 DOF
axes = [[1, 0, 0], [0, 0, 1]]
limits_deg = [[-60, 60], [-30, 30]]
[joints.slide]
kind = "prismatic"
axis = [1, 0, 0]
range = [0.0, 0.5]        # metres
"#;

fn parse(text: &str) -> Result<RigFile, RigFileError> {
    RigFile::parse(text, Path::new("arm.rig.toml"))
}

fn parse_err(text: &str) -> RigFileError {
    match parse(text) {
        Ok(r) => panic!("expected an error, got {r:?}"),
        Err(e) => e,
    }
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-6
}

/// shoulder → elbow → wrist → slide, plus a sibling `jaw` root.
fn arm_skeleton() -> Skeleton {
    let names = ["shoulder", "elbow", "wrist", "slide"];
    let mut joints: Vec<RawJoint> = names
        .iter()
        .enumerate()
        .map(|(i, n)| RawJoint {
            name: (*n).to_owned(),
            parent: i.checked_sub(1),
            rest: Transform::from_translation(Vec3::new(0.3, 0.0, 0.0)),
        })
        .collect();
    joints.push(RawJoint {
        name: "jaw".to_owned(),
        parent: None,
        rest: Transform::IDENTITY,
    });
    Skeleton::build(&RawSkeleton { joints }).unwrap().0
}

#[test]
fn issue_example_parses_to_radians_and_unit_axes() {
    let rig = parse(ISSUE_EXAMPLE).unwrap();
    let names: Vec<&str> = rig.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["elbow", "shoulder", "wrist", "slide"], "file order");
    assert_eq!(rig.joints[0].location, Location { line: 1, column: 9 });
    assert_eq!(rig.joints[3].location.line, 13);
    match rig.joints[0].kind {
        JointKind::Hinge { axis, min, max } => {
            assert_eq!(axis, Vec3::Z);
            assert!(close(min, -150f32.to_radians()) && close(max, 0.0));
        }
        k => panic!("{k:?}"),
    }
    match rig.joints[1].kind {
        JointKind::Ball {
            swing,
            twist_min,
            twist_max,
        } => {
            assert!(close(swing, 80f32.to_radians()));
            assert!(close(twist_min, -PI / 4.0) && close(twist_max, PI / 4.0));
        }
        k => panic!("{k:?}"),
    }
    match rig.joints[2].kind {
        JointKind::Universal { axes, limits } => {
            assert_eq!(axes, [Vec3::X, Vec3::Z]);
            assert!(close(limits[0][0], -PI / 3.0) && close(limits[0][1], PI / 3.0));
            assert!(close(limits[1][0], -PI / 6.0) && close(limits[1][1], PI / 6.0));
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(
        rig.joints[3].kind,
        JointKind::Prismatic {
            axis: Vec3::X,
            min: 0.0,
            max: 0.5
        }
    );
}

#[test]
fn axes_are_normalised_and_defaults_are_full_range() {
    let rig = parse(
        "[joints.a]\nkind = \"hinge\"\naxis = [0, 3, 4]\n[joints.b]\nkind = \"ball\"\n\
         [joints.c]\nkind = \"fixed\"\n[joints.d]\nkind = \"free\"\n",
    )
    .unwrap();
    match rig.joints[0].kind {
        JointKind::Hinge { axis, min, max } => {
            assert!((axis - Vec3::new(0.0, 0.6, 0.8)).length() < 1e-6, "{axis}");
            assert!(close(min, -PI) && close(max, PI));
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(
        rig.joints[1].kind,
        JointKind::Ball {
            swing: PI,
            twist_min: -PI,
            twist_max: PI
        }
    );
    assert_eq!(rig.joints[2].kind, JointKind::Fixed);
    assert_eq!(rig.joints[3].kind, JointKind::Free);
}

#[test]
fn resolve_gives_one_kind_per_joint_free_elsewhere() {
    let rig = parse(ISSUE_EXAMPLE).unwrap();
    let skeleton = arm_skeleton();
    let kinds = rig.resolve(&skeleton).unwrap();
    assert_eq!(kinds.len(), skeleton.len());
    let by_name = |n: &str| kinds[skeleton.find(n).unwrap().get()];
    assert_eq!(by_name("shoulder").name(), "ball");
    assert_eq!(by_name("elbow").name(), "hinge");
    assert_eq!(by_name("wrist").name(), "universal");
    assert_eq!(by_name("slide").name(), "prismatic");
    assert_eq!(by_name("jaw"), JointKind::Free);
}

/// Asserts the error is at `line` (and `column` when given), and its message contains
/// the file name, `line:column` and each of `words`.
fn assert_error(e: &RigFileError, line: usize, column: Option<usize>, words: &[&str]) {
    let msg = e.to_string();
    assert_eq!(e.location.line, line, "{msg}");
    if let Some(c) = column {
        assert_eq!(e.location.column, c, "{msg}");
    }
    assert!(msg.starts_with(&format!("arm.rig.toml:{}:", line)), "{msg}");
    for w in words {
        assert!(msg.contains(w), "`{w}` missing from: {msg}");
    }
}

#[test]
fn unknown_joint_names_the_line_and_lists_the_joints() {
    let text =
        "[joints.shoulder]\nkind = \"ball\"\n\n# comment\n\n\n[joints.foo]\nkind = \"fixed\"\n";
    let rig = parse(text).unwrap();
    let e = rig.resolve(&arm_skeleton()).unwrap_err();
    assert_error(
        &e,
        7,
        Some(9),
        &[
            "unknown joint `foo` (line 7); the model's joints are: shoulder, elbow, wrist, slide, jaw",
        ],
    );
}

#[test]
fn unknown_joint_suggests_a_close_name() {
    let rig = parse("[joints.elbo]\nkind = \"fixed\"\n").unwrap();
    let e = rig.resolve(&arm_skeleton()).unwrap_err();
    assert!(e.to_string().contains("did you mean `elbow`?"), "{e}");
}

#[test]
fn bad_values_name_their_line() {
    // (text, line, column, words)
    let cases: &[(&str, usize, Option<usize>, &[&str])] = &[
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 0]\n",
            3,
            Some(8),
            &["`axis` is the zero vector"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = [10, -10]\n",
            4,
            Some(14),
            &["`limits_deg` has min 10 greater than max -10"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [0, nan, 1]\n",
            3,
            None,
            &["`axis` holds NaN", "finite"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = [-inf, 0]\n",
            4,
            None,
            &["finite"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = [-400, 0]\n",
            4,
            None,
            &["-400 is outside -360..=360"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = [1, 2, 3]\n",
            4,
            None,
            &["pair of numbers"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\n",
            2,
            Some(8),
            &["a hinge joint needs `axis`"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [1, 0, 0]\nswing_deg = 30\n",
            4,
            None,
            &["`swing_deg` does not apply to a hinge joint"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [1, 0, 0]\nlimit_deg = [0, 1]\n",
            4,
            None,
            &["unknown field `limit_deg`"],
        ),
        (
            "[joints.a]\nkind = \"socket\"\n",
            2,
            Some(8),
            &["unknown joint kind `socket`"],
        ),
        (
            "[joints.a]\nkind = \"ball\"\nswing_deg = 190\n",
            3,
            None,
            &["`swing_deg` = 190 is outside 0..=180"],
        ),
        (
            "[joints.a]\nkind = \"ball\"\ntwist_deg = [30, -30]\n",
            3,
            None,
            &["min 30 greater than max -30"],
        ),
        (
            "[joints.a]\nkind = \"universal\"\naxes = [[1, 0, 0], [2, 0, 0]]\n",
            3,
            None,
            &["parallel"],
        ),
        (
            "[joints.a]\nkind = \"universal\"\naxes = [[1, 0, 0], [0, 1, 0]]\nlimits_deg = [-10, 10]\n",
            4,
            None,
            &["two pairs"],
        ),
        (
            "[joints.a]\nkind = \"universal\"\naxes = [[1, 0, 0], [0, 1, 0]]\nlimits_deg = [[0, 1], [5, -5]]\n",
            4,
            None,
            &["min 5 greater than max -5"],
        ),
        (
            "[joints.a]\nkind = \"prismatic\"\naxis = [1, 0, 0]\n",
            2,
            None,
            &["a prismatic joint needs `range`"],
        ),
        (
            "[joints.a]\nkind = \"prismatic\"\naxis = [1, 0, 0]\nrange = [0.5, 0.0]\n",
            4,
            None,
            &["`range` has min 0.5 greater than max 0"],
        ),
        (
            "[joints.a]\nkind = \"fixed\"\naxis = [1, 0, 0]\n",
            3,
            None,
            &["`axis` does not apply to a fixed joint"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = [1, 0]\n",
            3,
            None,
            &["arm.rig.toml:3"],
        ),
        (
            "[joints.a]\nkind = \"hinge\"\naxis = \"x\"\n",
            3,
            None,
            &["arm.rig.toml:3"],
        ),
        (
            "\n\n[bones.a]\nkind = \"hinge\"\n",
            3,
            None,
            &["unknown field `bones`"],
        ),
        ("[joints.a\nkind = 1\n", 1, None, &["arm.rig.toml:1"]),
    ];
    for (text, line, column, words) in cases {
        let e = parse_err(text);
        assert_error(&e, *line, *column, words);
    }
}

#[test]
fn chains_are_stored_and_resolved() {
    let text = "[chains.arm]\nroot = \"shoulder\"\neffector = \"wrist\"\nsolver = \"fabrik\"\n\
                [chains.all]\nroot = \"shoulder\"\neffector = \"slide\"\n";
    let rig = parse(text).unwrap();
    assert_eq!(rig.chains.len(), 2);
    assert_eq!(rig.chains[0].name, "arm");
    assert_eq!(rig.chains[0].solver.as_deref(), Some("fabrik"));
    assert_eq!(rig.chains[1].solver, None);
    let skeleton = arm_skeleton();
    let chains = rig.resolve_chains(&skeleton).unwrap();
    assert_eq!(chains[0].root, skeleton.find("shoulder").unwrap());
    assert_eq!(chains[0].effector, skeleton.find("wrist").unwrap());
    assert_eq!(chains[1].effector, skeleton.find("slide").unwrap());
}

#[test]
fn bad_chains_are_errors_with_lines() {
    let skeleton = arm_skeleton();
    let rig = parse("[chains.arm]\nroot = \"wrist\"\neffector = \"shoulder\"\n").unwrap();
    let e = rig.resolve_chains(&skeleton).unwrap_err();
    assert_error(&e, 1, None, &["`wrist` is not an ancestor of `shoulder`"]);
    assert!(rig.resolve(&skeleton).is_err(), "resolve checks chains too");

    let rig = parse("[chains.arm]\nroot = \"shoulder\"\neffector = \"hand\"\n").unwrap();
    let e = rig.resolve_chains(&skeleton).unwrap_err();
    assert_error(&e, 3, Some(12), &["unknown joint `hand` (line 3)"]);

    let e = parse_err("[chains.arm]\nroot = \"shoulder\"\n");
    assert_error(&e, 1, None, &["effector"]);
}

#[test]
fn dh_rows_parse_in_degrees_with_defaults() {
    let text = "[[dh]]\njoint = \"revolute\"\na = 0.5\nlimits_deg = [-90, 90]\n\
                [[dh]]\nname = \"lift\"\njoint = \"prismatic\"\ntheta_deg = 90\nd = 0.1\nalpha_deg = -90\nrange = [0, 0.3]\n";
    let rig = parse(text).unwrap();
    let dh = rig.dh_chain().unwrap();
    assert_eq!(dh.len(), 2);
    let r0 = &dh.rows[0];
    assert_eq!(r0.name, "joint1");
    assert_eq!(r0.joint, DhJoint::Revolute);
    assert!(close(r0.a, 0.5) && r0.d == 0.0 && r0.theta == 0.0 && r0.alpha == 0.0);
    let [lo, hi] = r0.limits.unwrap();
    assert!(close(lo, -PI / 2.0) && close(hi, PI / 2.0));
    let r1 = &dh.rows[1];
    assert_eq!(r1.name, "lift");
    assert_eq!(r1.joint, DhJoint::Prismatic);
    assert!(close(r1.theta, PI / 2.0) && close(r1.alpha, -PI / 2.0) && close(r1.d, 0.1));
    assert_eq!(r1.limits, Some([0.0, 0.3]));
    assert_eq!(rig.dh_locations[0].line, 1);
    assert_eq!(rig.dh_locations[1].line, 5, "the row's [[dh]] header");
}

#[test]
fn bad_dh_rows_name_their_line() {
    let cases: &[(&str, usize, &[&str])] = &[
        (
            "[[dh]]\njoint = \"spherical\"\n",
            2,
            &["unknown DH joint type `spherical`"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\na = inf\n",
            3,
            &["`a` holds inf"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\nrange = [0, 1]\n",
            3,
            &["`range` does not apply"],
        ),
        (
            "[[dh]]\njoint = \"prismatic\"\nlimits_deg = [0, 1]\n",
            3,
            &["`limits_deg` does not apply"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\nlimits_deg = [5, 1]\n",
            3,
            &["min 5 greater than max 1"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\nlength = 1\n",
            3,
            &["unknown field `length`"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\n[[dh]]\nname = \"joint1\"\njoint = \"revolute\"\n",
            4,
            &["`joint1` is used twice"],
        ),
        (
            "[[dh]]\nname = \"base\"\njoint = \"revolute\"\n",
            2,
            &["`base`"],
        ),
    ];
    for (text, line, words) in cases {
        let e = parse_err(text);
        assert_error(&e, *line, None, words);
    }
}

#[test]
fn dh_rows_give_kinds_to_joints_of_the_same_name() {
    let rig =
        parse("[[dh]]\nname = \"elbow\"\njoint = \"revolute\"\nlimits_deg = [0, 90]\n").unwrap();
    let skeleton = arm_skeleton();
    let kinds = rig.resolve(&skeleton).unwrap();
    match kinds[skeleton.find("elbow").unwrap().get()] {
        JointKind::Hinge { axis, min, max } => {
            assert_eq!(axis, Vec3::Z);
            assert!(close(min, 0.0) && close(max, PI / 2.0));
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(
        kinds[skeleton.find("wrist").unwrap().get()],
        JointKind::Free
    );
}

#[test]
fn problems_are_typed() {
    let e = parse_err("[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 0]\n");
    assert_eq!(e.problem, RigFileProblem::ZeroAxis { key: "axis" });
    assert_eq!(e.path, Path::new("arm.rig.toml"));
}

#[test]
fn location_counts_characters_not_bytes() {
    let text = "# é\nab";
    assert_eq!(
        Location::of_offset(text, 6),
        Location { line: 2, column: 2 }
    );
    assert_eq!(
        Location::of_offset(text, 3),
        Location { line: 1, column: 3 }
    );
    assert_eq!(
        Location::of_offset(text, 999),
        Location { line: 2, column: 3 }
    );
}

// ---- limits (issue 18) -----------------------------------------------------------------

#[test]
fn dh_lengths_angles_and_ranges_are_bounded() {
    // (text, line, column, words)
    let cases: &[(&str, usize, Option<usize>, &[&str])] = &[
        // The issue's case: two rows of `a = 3e38` made `puppetry rig` allocate 8 GiB.
        (
            "[[dh]]\njoint = \"revolute\"\na = 3e38\n[[dh]]\njoint = \"revolute\"\na = 3e38\n",
            3,
            Some(5),
            &["`a` = ", "is outside -1000..=1000"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\nd = -1000.5\n",
            3,
            Some(5),
            &["`d` = -1000.5 is outside -1000..=1000"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\ntheta_deg = 1e9\n",
            3,
            Some(13),
            &["`theta_deg` = 1000000000 is outside -360..=360"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\nalpha_deg = -361\n",
            3,
            None,
            &["`alpha_deg` = -361 is outside -360..=360"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\nalpha_deg = nan\n",
            3,
            None,
            &["`alpha_deg` holds NaN"],
        ),
        (
            "[[dh]]\njoint = \"prismatic\"\nrange = [0, 1e6]\n",
            3,
            Some(9),
            &["`range` = 1000000 is outside -1000..=1000"],
        ),
        (
            "[[dh]]\njoint = \"revolute\"\nlimits_deg = [-1e30, 0]\n",
            3,
            None,
            &["is outside -360..=360"],
        ),
        (
            // 1e39 is finite in TOML but not in f32.
            "[[dh]]\njoint = \"revolute\"\na = 1e39\n",
            3,
            None,
            &["`a` holds inf"],
        ),
        (
            "[joints.a]\nkind = \"prismatic\"\naxis = [1, 0, 0]\nrange = [-2000, 0]\n",
            4,
            Some(9),
            &["`range` = -2000 is outside -1000..=1000"],
        ),
        (
            "[joints.a]\nkind = \"universal\"\naxes = [[1, 0, 0], [0, 1, 0]]\nlimits_deg = [[0, 1], [0, 1e20]]\n",
            4,
            None,
            &["is outside -360..=360"],
        ),
    ];
    for (text, line, column, words) in cases {
        let e = parse_err(text);
        assert_error(&e, *line, *column, words);
    }
    // The limits themselves are allowed.
    let rig = parse(
        "[[dh]]\njoint = \"revolute\"\na = -1000\nd = 1000\ntheta_deg = 360\nalpha_deg = -360\n\
         [[dh]]\njoint = \"prismatic\"\nrange = [-1000, 1000]\n",
    )
    .unwrap();
    assert_eq!(
        rig.dh_chain().unwrap().rows[1].limits,
        Some([-1000.0, 1000.0])
    );
}

/// `n` DH rows, each 2 lines, named so their order by name differs from file order.
fn dh_rows(n: usize) -> String {
    (0..n)
        .map(|i| {
            format!(
                "[[dh]]\nname = \"r{}\"\njoint = \"revolute\"\na = 0.1\n",
                n - i
            )
        })
        .collect()
}

#[test]
fn too_many_entries_are_errors_at_the_first_one_past_the_limit() {
    assert_eq!((MAX_DH_ROWS, MAX_JOINTS, MAX_CHAINS), (256, 10_000, 1_000));

    let rig = parse(&dh_rows(MAX_DH_ROWS)).unwrap();
    assert_eq!(rig.dh_chain().unwrap().len(), MAX_DH_ROWS);
    // The issue's second case: 10,000 rows took 4.1 GB in `puppetry rig`.
    let e = parse_err(&dh_rows(10_000));
    assert_error(
        &e,
        4 * MAX_DH_ROWS + 1,
        Some(1),
        &["10000 `[[dh]]` rows are more than the limit of 256"],
    );
    assert_eq!(
        e.problem,
        RigFileProblem::TooMany {
            what: "`[[dh]]` rows",
            count: 10_000,
            max: 256
        }
    );

    // Joints named backwards: the 10,001st in the file is `j0`, not the last by name.
    let joints = |n: usize| -> String {
        (0..n)
            .map(|i| format!("[joints.j{}]\nkind = \"free\"\n", n - 1 - i))
            .collect()
    };
    assert_eq!(parse(&joints(MAX_JOINTS)).unwrap().joints.len(), MAX_JOINTS);
    let e = parse_err(&joints(MAX_JOINTS + 1));
    assert_error(
        &e,
        2 * MAX_JOINTS + 1,
        Some(9),
        &["10001 `[joints]` entries are more than the limit of 10000"],
    );
    let rig = parse(&joints(3)).unwrap();
    let names: Vec<&str> = rig.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["j2", "j1", "j0"], "file order");

    let chains = |n: usize| -> String {
        (0..n)
            .map(|i| format!("[chains.c{i}]\nroot = \"a\"\neffector = \"b\"\n"))
            .collect()
    };
    assert_eq!(parse(&chains(MAX_CHAINS)).unwrap().chains.len(), MAX_CHAINS);
    let e = parse_err(&chains(MAX_CHAINS + 1));
    assert_error(
        &e,
        3 * MAX_CHAINS + 1,
        Some(9),
        &["1001 `[chains]` entries are more than the limit of 1000"],
    );
}

#[test]
fn long_names_are_errors() {
    let long = "x".repeat(MAX_NAME_LEN + 1);
    let ok = "x".repeat(MAX_NAME_LEN);
    assert!(parse(&format!("[joints.{ok}]\nkind = \"free\"\n")).is_ok());
    let cases = [
        (
            format!("[joints.{long}]\nkind = \"free\"\n"),
            1,
            "a joint name is 1025 bytes",
        ),
        (
            format!("[chains.{long}]\nroot = \"a\"\neffector = \"b\"\n"),
            1,
            "a chain name is 1025 bytes",
        ),
        (
            format!("[chains.c]\nroot = \"{long}\"\neffector = \"b\"\n"),
            2,
            "`root` is 1025 bytes",
        ),
        (
            format!("[chains.c]\nroot = \"a\"\neffector = \"{long}\"\n"),
            3,
            "`effector` is 1025 bytes",
        ),
        (
            format!("[chains.c]\nroot = \"a\"\neffector = \"b\"\nsolver = \"{long}\"\n"),
            4,
            "`solver` is 1025 bytes",
        ),
        (
            format!("[[dh]]\nname = \"{long}\"\njoint = \"revolute\"\n"),
            2,
            "a DH row name is 1025 bytes",
        ),
    ];
    for (text, line, words) in &cases {
        let e = parse_err(text);
        assert_error(&e, *line, None, &[words, "at most 1024 bytes"]);
    }
}

#[test]
fn unknown_solver_is_an_error_listing_the_solvers() {
    let e =
        parse_err("[chains.arm]\nroot = \"shoulder\"\neffector = \"wrist\"\nsolver = \"newton\"\n");
    assert_error(
        &e,
        4,
        Some(10),
        &[
            "unknown IK solver `newton`; expected one of: two-bone, ccd, fabrik, jt, pinv, dls, sdls",
        ],
    );
    assert_eq!(
        e.problem,
        RigFileProblem::UnknownSolver {
            solver: "newton".to_owned()
        }
    );
    // Every spelling the IK crate accepts, as the IK crate normalises it.
    for solver in [
        "fabrik",
        "FABRIK",
        " two_bone ",
        "Damped-Least-Squares",
        "2-bone",
        "pinv",
    ] {
        let rig = parse(&format!(
            "[chains.arm]\nroot = \"shoulder\"\neffector = \"wrist\"\nsolver = \"{solver}\"\n"
        ))
        .unwrap();
        assert_eq!(
            rig.chains[0].solver.as_deref(),
            Some(solver),
            "kept as written"
        );
    }
    for bad in ["", "fabrikk", "selectively-damped", "two bone"] {
        assert!(!is_known_solver(bad), "{bad:?}");
    }
}

/// The quoted strings of `text` between `from` and the first `to` after it.
fn quoted_between<'a>(text: &'a str, from: &str, to: &str) -> Vec<&'a str> {
    let start = text
        .find(from)
        .unwrap_or_else(|| panic!("`{from}` not found"));
    let rest = &text[start..];
    let end = rest
        .find(to)
        .unwrap_or_else(|| panic!("`{to}` not found after `{from}`"));
    rest[..end].split('"').skip(1).step_by(2).collect()
}

/// The rig crate cannot depend on the IK crate (the IK crate depends on it), so the
/// solver list is duplicated; this reads the IK crate's `Solver` source and fails when
/// the two drift apart.
#[test]
fn solver_names_match_the_ik_crate() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ik/src/problem.rs");
    let source = std::fs::read_to_string(&path).unwrap();
    // `Solver::from_str`'s match arms: every accepted spelling.
    let mut ik: Vec<&str> = quoted_between(&source, "match key.as_str()", "_ =>");
    ik.sort_unstable();
    let mut rig = IK_SOLVER_SPELLINGS.to_vec();
    rig.sort_unstable();
    assert_eq!(rig, ik, "IK_SOLVER_SPELLINGS vs {}", path.display());
    // `Solver::name`: the command-line names, in order.
    let names = quoted_between(&source, "fn name(self)", "\n    }\n");
    assert_eq!(IK_SOLVERS.to_vec(), names);
    // The IK crate's own message lists the same names.
    assert!(
        source.contains(&format!("expected one of: {}", IK_SOLVERS.join(", "))),
        "UnknownSolver's message"
    );
    for name in IK_SOLVERS {
        assert!(is_known_solver(name));
    }
}

#[test]
fn deep_nesting_and_huge_arrays_are_errors_not_crashes() {
    const DEEP: usize = 100_000;
    let cases = [
        // Arrays in a key that takes a `toml::Value`.
        format!(
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = {}0{}\n",
            "[".repeat(DEEP),
            "]".repeat(DEEP)
        ),
        // Inline tables.
        format!(
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = {}{}\n",
            "{ a = ".repeat(DEEP),
            "}".repeat(DEEP)
        ),
        // Dotted table headers build nested tables without nested brackets.
        format!("[joints.{}]\nkind = \"free\"\n", vec!["a"; DEEP].join(".")),
        format!("{} = 1\n", vec!["a"; DEEP].join(".")),
        // One huge flat array.
        format!(
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = [{}0]\n",
            "0, ".repeat(1_000_000)
        ),
        format!(
            "[[dh]]\njoint = \"revolute\"\nlimits_deg = [{}0]\n",
            "0, ".repeat(1_000_000)
        ),
    ];
    for text in &cases {
        let e = parse_err(text);
        assert!(e.to_string().starts_with("arm.rig.toml:"), "{e}");
    }
}

#[test]
fn arrays_with_extra_elements_are_errors() {
    // The TOML deserializer reads a fixed-size array's first elements and drops the rest.
    let cases = [
        "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1, 5]\n",
        "[joints.a]\nkind = \"universal\"\naxes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n",
        "[joints.a]\nkind = \"universal\"\naxes = [[1, 0, 0], [0, 1, 0, 0]]\n",
        "[joints.a]\nkind = \"ball\"\ntwist_deg = [-10, 10, 20]\n",
        "[joints.a]\nkind = \"prismatic\"\naxis = [1, 0, 0]\nrange = [0, 1, 2]\n",
        "[[dh]]\njoint = \"revolute\"\nlimits_deg = [-10, 10, 20]\n",
        "[[dh]]\njoint = \"prismatic\"\nrange = [0, 1, 2]\n",
    ];
    for text in cases {
        let e = parse_err(text);
        let line = text.lines().count();
        assert_error(&e, line, None, &["expected an array of"]);
    }
    let e = parse_err("[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1, 5]\n");
    assert_error(
        &e,
        3,
        Some(8),
        &["invalid length 4, expected an array of 3 elements"],
    );
}

#[test]
fn resolve_looks_names_up_once_per_entry() {
    // 10,000 entries against a 100,000-joint skeleton: a scan per entry would compare
    // a billion names.
    const JOINTS: usize = 100_000;
    let raw = RawSkeleton {
        joints: (0..JOINTS)
            .map(|i| RawJoint {
                name: format!("j{i}"),
                parent: i.checked_sub(1),
                rest: Transform::IDENTITY,
            })
            .collect(),
    };
    let (skeleton, _) = Skeleton::build(&raw).unwrap();
    let mut text: String = (0..MAX_JOINTS)
        .map(|i| format!("[joints.j{}]\nkind = \"fixed\"\n", JOINTS - 1 - i))
        .collect();
    text.push_str("[chains.all]\nroot = \"j0\"\neffector = \"j99999\"\n");
    text.push_str("[chains.tip]\nroot = \"j99998\"\neffector = \"j99999\"\n");
    let rig = parse(&text).unwrap();
    let kinds = rig.resolve(&skeleton).unwrap();
    assert_eq!(
        kinds.iter().filter(|k| **k == JointKind::Fixed).count(),
        MAX_JOINTS
    );
    assert_eq!(kinds[0], JointKind::Free);
    let chains = rig.resolve_chains(&skeleton).unwrap();
    assert_eq!(chains[1].root, skeleton.find("j99998").unwrap());
    // The "did you mean" search is bounded too, and still finds a close name.
    let rig = parse("[joints.j4242x]\nkind = \"fixed\"\n").unwrap();
    let e = rig.resolve(&skeleton).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("did you mean `j4242`?"),
        "{}",
        &msg[msg.len() - 200..]
    );
    assert!(
        msg.contains("… and 99936 more"),
        "the list of names is capped"
    );
}

/// Rig files at the size limit built to cost the parser the most memory (about 500 MB
/// for the array of arrays, measured): one huge array, the most entries that fit, the
/// deepest keys. Each is an error; none may need much
/// memory (see [`worst_case_files_under_a_memory_cap`]).
fn worst_case_files() -> Vec<String> {
    let size = usize::try_from(puppetry_io::MAX_RIG_FILE).unwrap();
    let fill = |head: &str, unit: &str, tail: &str| {
        let n = (size - head.len() - tail.len()) / unit.len();
        format!("{head}{}{tail}", unit.repeat(n))
    };
    vec![
        fill(
            "[joints.a]\nkind = \"hinge\"\naxis = [0, 0, 1]\nlimits_deg = [",
            "0,",
            "0]\n",
        ),
        fill("[[dh]]\njoint = \"revolute\"\nlimits_deg = [", "0,", "0]\n"),
        fill("", "[[dh]]\njoint='revolute'\n", ""),
        joints_up_to(size),
        fill("a = [", "[0],", "]\n"),
        fill("[joints.", "a.", "a]\n"),
    ]
}

/// `[joints.jN]` entries up to `size` bytes.
fn joints_up_to(size: usize) -> String {
    let mut text = String::with_capacity(size);
    for i in 0.. {
        let entry = format!("[joints.j{i}]\nkind='free'\n");
        if text.len() + entry.len() > size {
            break;
        }
        text.push_str(&entry);
    }
    text
}

/// The child half of [`worst_case_files_under_a_memory_cap`].
#[test]
#[ignore = "run by worst_case_files_under_a_memory_cap in a child process with a memory cap"]
fn worst_case_files_in_a_child() {
    for text in worst_case_files() {
        assert!(text.len() as u64 <= puppetry_io::MAX_RIG_FILE);
        assert!(parse(&text).is_err(), "{}", &text[..100]);
    }
}

/// Parses the worst cases in a child process limited to 1 GiB of address space, so a
/// regression fails with an allocation error instead of swapping.
#[cfg(unix)]
#[test]
fn worst_case_files_under_a_memory_cap() {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(&exe)
        .args([
            "--exact",
            "worst_case_files_in_a_child",
            "--ignored",
            "--test-threads=1",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "child: {}\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}
