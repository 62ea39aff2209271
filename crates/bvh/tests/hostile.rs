//! Hostile BVH files: each is refused with its own error and line, none panics, and claims
//! the file cannot back are refused before anything is sized by them.

use puppetry_bvh::{
    BvhError, BvhErrorKind, BvhOptions, MAX_DEPTH, MAX_FRAMES, MAX_JOINTS, import, import_slice,
    parse,
};
use std::fmt::Write as _;
use std::path::Path;

const GOOD: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 90 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
0 90 0 0 0 0 0 0 0
1 90 0 10 0 0 5 0 0
";

fn err(text: &str) -> BvhError {
    match parse(text, Path::new("bad.bvh"), &BvhOptions::default()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn the_good_file_parses() {
    let m = parse(GOOD, Path::new("good.bvh"), &BvhOptions::default()).expect("parses");
    assert_eq!(m.skeleton.len(), 3);
    assert_eq!(m.frames, 2);
}

#[test]
fn every_truncation_is_an_error_never_a_panic() {
    // Every prefix that cuts a token or a structure is refused with a line; only cutting
    // the whitespace after the last value leaves a valid file.
    let full_end = GOOD.trim_end().len();
    for cut in 0..GOOD.len() {
        let r = parse(&GOOD[..cut], Path::new("cut.bvh"), &BvhOptions::default());
        match r {
            Ok(_) => assert!(cut >= full_end, "cut at {cut} accepted"),
            Err(e) => {
                assert!(cut < full_end, "cut at {cut}: {e}");
                assert!(e.line.is_some(), "cut at {cut}: {e} has no line");
            }
        }
    }
}

#[test]
fn truncated_motion_names_the_missing_frames() {
    let text = GOOD.replace("Frames: 2", "Frames: 3");
    let e = err(&text);
    assert!(
        matches!(
            e.kind,
            BvhErrorKind::MissingFrames {
                found: 2,
                frames: 3
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "bad.bvh:21: the file ends after 2 of 3 frames (truncated?)"
    );
    let e = err(&GOOD[..GOOD.find("MOTION").expect("MOTION")]);
    assert!(matches!(e.kind, BvhErrorKind::UnexpectedEnd { .. }), "{e}");
}

#[test]
fn huge_frame_counts_are_refused_before_allocating() {
    let e = err(&GOOD.replace("Frames: 2", "Frames: 999999"));
    assert!(
        matches!(
            e.kind,
            BvhErrorKind::TooMuchMotion {
                frames: 999_999,
                channels: 9,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.line, Some(17));
    let e = err(&GOOD.replace("Frames: 2", "Frames: 18446744073709551615"));
    assert!(
        matches!(
            e.kind,
            BvhErrorKind::TooManyFrames {
                max: MAX_FRAMES,
                ..
            }
        ),
        "{e}"
    );
    let e = err(&GOOD.replace("Frames: 2", "Frames: 99999999999999999999999"));
    assert!(matches!(e.kind, BvhErrorKind::BadNumber { .. }), "{e}");
    let e = err(&GOOD.replace("Frames: 2", "Frames: -1"));
    assert!(matches!(e.kind, BvhErrorKind::BadNumber { .. }), "{e}");
}

#[test]
fn non_finite_numbers_are_refused_with_their_line() {
    for (from, to, line) in [
        ("1 90 0 10 0 0 5 0 0", "1 90 0 NaN 0 0 5 0 0", 20),
        ("1 90 0 10 0 0 5 0 0", "1 90 0 10 0 0 inf 0 0", 20),
        ("1 90 0 10 0 0 5 0 0", "1 1e39 0 10 0 0 5 0 0", 20),
        ("OFFSET 0 10 0", "OFFSET 0 nan 0", 8),
        ("OFFSET 0 10 0", "OFFSET 0 -infinity 0", 8),
        ("Frame Time: 0.033333", "Frame Time: NaN", 18),
    ] {
        let e = err(&GOOD.replace(from, to));
        assert!(
            matches!(e.kind, BvhErrorKind::NotFinite { .. }),
            "{to}: {e}"
        );
        assert_eq!(e.line, Some(line), "{to}: {e}");
    }
    let e = err(&GOOD.replace("OFFSET 0 10 0", "OFFSET 0 ten 0"));
    assert!(matches!(e.kind, BvhErrorKind::BadNumber { .. }), "{e}");
    // Finite in f32 but beyond FK's range once in metres.
    let e = err(&GOOD.replace("OFFSET 0 10 0", "OFFSET 0 1e20 0"));
    assert!(matches!(e.kind, BvhErrorKind::TooFar { .. }), "{e}");
}

fn nested(depth: usize) -> String {
    let mut s = String::from("HIERARCHY\nROOT j0\n{\nOFFSET 0 1 0\n");
    for i in 1..=depth {
        let _ = writeln!(s, "JOINT j{i}\n{{\nOFFSET 0 1 0");
    }
    for _ in 0..=depth {
        s.push_str("}\n");
    }
    s.push_str("MOTION\nFrames: 0\nFrame Time: 0.1\n");
    s
}

#[test]
fn absurd_depth_and_joint_counts_are_refused() {
    assert!(
        parse(
            &nested(MAX_DEPTH),
            Path::new("d.bvh"),
            &BvhOptions::default()
        )
        .is_ok()
    );
    let e = err(&nested(MAX_DEPTH + 1));
    assert!(
        matches!(e.kind, BvhErrorKind::TooDeep { max: MAX_DEPTH }),
        "{e}"
    );
    assert!(e.line.is_some());
    let e = err(&nested(100_000));
    assert!(matches!(e.kind, BvhErrorKind::TooDeep { .. }), "{e}");
    // Wide: MAX_JOINTS siblings under one root.
    let mut s = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n");
    for i in 0..MAX_JOINTS {
        let _ = writeln!(s, "JOINT j{i} {{ OFFSET 1 0 0 }}");
    }
    s.push_str("}\nMOTION\nFrames: 0\nFrame Time: 0.1\n");
    let e = err(&s);
    assert!(
        matches!(e.kind, BvhErrorKind::TooManyJoints { max: MAX_JOINTS }),
        "{e}"
    );
    assert_eq!(e.line, Some(4 + MAX_JOINTS));
}

#[test]
fn wrong_value_counts_per_frame_line() {
    let e = err(&GOOD.replace("1 90 0 10 0 0 5 0 0", "1 90 0 10 0 0 5 0"));
    assert!(
        matches!(
            e.kind,
            BvhErrorKind::FrameLength {
                frame: 1,
                found: 8,
                expected: 9
            }
        ),
        "{e}"
    );
    assert_eq!(e.line, Some(20));
    let e = err(&GOOD.replace("1 90 0 10 0 0 5 0 0", "1 90 0 10 0 0 5 0 0 7 7"));
    assert!(
        matches!(
            e.kind,
            BvhErrorKind::FrameLength {
                frame: 1,
                found: 11,
                ..
            }
        ),
        "{e}"
    );
    // A frame split over two lines is two wrong lines, not one right frame.
    let e = err(&GOOD.replace("1 90 0 10 0 0 5 0 0", "1 90 0 10\n0 0 5 0 0"));
    assert!(
        matches!(e.kind, BvhErrorKind::FrameLength { found: 4, .. }),
        "{e}"
    );
    let e = err(&format!("{GOOD}2 90 0 0 0 0 0 0 0\n"));
    assert!(
        matches!(e.kind, BvhErrorKind::ExtraFrames { frames: 2 }),
        "{e}"
    );
    assert_eq!(e.line, Some(21));
}

#[test]
fn bad_hierarchies() {
    type Check = fn(&BvhErrorKind) -> bool;
    let cases: [(&str, &str, Check); 12] = [
        ("CHANNELS 3 Z", "CHANNELS 7 Z", |k| {
            matches!(k, BvhErrorKind::TooManyChannels { count: 7, .. })
        }),
        ("CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation", |k| {
            matches!(k, BvhErrorKind::UnknownChannel { .. })
        }),
        (
            "CHANNELS 3 Zrotation Xrotation",
            "CHANNELS 3 Zrotation Zrotation",
            |k| {
                matches!(
                    k,
                    BvhErrorKind::DuplicateChannel {
                        name: "Zrotation",
                        ..
                    }
                )
            },
        ),
        ("CHANNELS 3 Z", "CHANNELS x Z", |k| {
            matches!(k, BvhErrorKind::BadNumber { .. })
        }),
        (
            "    OFFSET 0 10 0\n",
            "",
            |k| matches!(k, BvhErrorKind::MissingOffset { joint } if joint == "Spine"),
        ),
        (
            "    OFFSET 0 10 0\n",
            "    OFFSET 0 10 0\n OFFSET 0 1 0\n",
            |k| {
                matches!(
                    k,
                    BvhErrorKind::Duplicate {
                        keyword: "OFFSET",
                        ..
                    }
                )
            },
        ),
        (
            "    CHANNELS 3 Zrotation Xrotation Yrotation\n",
            "    CHANNELS 3 Zrotation Xrotation Yrotation\n CHANNELS 0\n",
            |k| {
                matches!(
                    k,
                    BvhErrorKind::Duplicate {
                        keyword: "CHANNELS",
                        ..
                    }
                )
            },
        ),
        ("HIERARCHY", "HIERARCHIES", |k| {
            matches!(k, BvhErrorKind::Expected { .. })
        }),
        ("JOINT Spine", "JOINT", |k| {
            matches!(k, BvhErrorKind::BadName { .. })
        }),
        ("End Site", "End Sight", |k| {
            matches!(
                k,
                BvhErrorKind::Expected {
                    expected: "Site",
                    ..
                }
            )
        }),
        ("Frame Time: 0.033333", "Frame Time: 0", |k| {
            matches!(k, BvhErrorKind::BadFrameTime { .. })
        }),
        ("Frame Time: 0.033333", "Frame Time: -1", |k| {
            matches!(k, BvhErrorKind::BadFrameTime { .. })
        }),
    ];
    for (from, to, check) in cases {
        assert!(GOOD.contains(from), "{from}");
        let e = err(&GOOD.replacen(from, to, 1));
        assert!(check(&e.kind), "{from} → {to}: {e}");
        assert!(e.line.is_some(), "{e}");
    }
    for text in [
        "",
        "HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 1\n",
        "HIERARCHY\nROOT a\n{\n",
    ] {
        let e = err(text);
        assert!(e.line.is_some(), "{e}");
    }
    let long = "x".repeat(300);
    let e = err(&GOOD.replace("Spine", &long));
    assert!(
        matches!(e.kind, BvhErrorKind::BadName { max: 256, .. }),
        "{e}"
    );
}

#[test]
fn bad_bytes_scale_and_special_files() {
    let mut bytes = GOOD.as_bytes().to_vec();
    bytes[GOOD.find("Spine").expect("Spine")] = 0xff;
    let e = import_slice(&bytes, Path::new("bytes.bvh"), &BvhOptions::default())
        .expect_err("not UTF-8");
    assert!(matches!(e.kind, BvhErrorKind::NotText), "{e}");
    assert_eq!(e.line, Some(6));
    for scale in [0.0, -1.0, f32::NAN, f32::INFINITY, 1e9] {
        let e = parse(GOOD, Path::new("s.bvh"), &BvhOptions { scale }).expect_err("bad scale");
        assert!(
            matches!(e.kind, BvhErrorKind::BadScale { .. }),
            "{scale}: {e}"
        );
    }
    if Path::new("/dev/zero").exists() {
        let e = import(Path::new("/dev/zero"), &BvhOptions::default()).expect_err("device");
        assert!(matches!(e.kind, BvhErrorKind::Read(_)), "{e}");
        assert!(e.to_string().contains("/dev/zero"), "{e}");
    }
    // Bigger than MAX_BVH_FILE (sparse, so nothing is written): refused before reading.
    let dir = std::env::temp_dir().join(format!("puppetry-bvh-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let big = dir.join("big.bvh");
    let f = std::fs::File::create(&big).expect("create");
    f.set_len(puppetry_io::MAX_BVH_FILE + 1).expect("set_len");
    let e = import(&big, &BvhOptions::default()).expect_err("too big");
    assert!(matches!(e.kind, BvhErrorKind::Read(_)), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mutated_files_never_panic() {
    // Deterministic byte mutations of the good file: replaced, deleted and inserted
    // characters drawn from the file's own alphabet and a few hostile ones.
    let alphabet: Vec<u8> =
        b"{} \n0123456789.-eE+NaninfJOINTEnd Site:OFFSETCHANNELS6Xrotation".to_vec();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    for _ in 0..3000 {
        let mut b = GOOD.as_bytes().to_vec();
        for _ in 0..1 + rnd(4) {
            let at = rnd(b.len());
            match rnd(3) {
                0 => b[at] = alphabet[rnd(alphabet.len())],
                1 => {
                    b.remove(at);
                }
                _ => b.insert(at, alphabet[rnd(alphabet.len())]),
            }
        }
        if let Err(e) = import_slice(&b, Path::new("m.bvh"), &BvhOptions::default()) {
            assert!(!e.to_string().is_empty());
        }
    }
}
