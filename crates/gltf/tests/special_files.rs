//! Files that are not regular files: a model, buffer or image that is a named pipe or a
//! device must be an error naming the file, never a wait (a FIFO's `open` blocks until a
//! writer comes) or an endless read (`/dev/zero`). Each import runs on a thread with a
//! deadline, so a regression fails here instead of hanging the suite.
#![cfg(unix)]

mod common;

use common::{base, to_gltf};
use puppetry_gltf::{Asset, ImportError, ImportOptions, WarningCode, import, import_slice};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

/// A fresh folder for one test.
fn folder(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "puppetry-gltf-special-{}-{tag}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("mkdir");
    dir
}

fn mkfifo(path: &Path) {
    let status = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo is needed for these tests");
    assert!(status.success(), "mkfifo {}", path.display());
}

/// Runs `f` on a thread; panics if it has not returned within 20 s.
#[track_caller]
fn within_deadline<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(20))
        .expect("import blocked (a named pipe or device was opened)")
}

fn import_file(path: &Path) -> Result<Asset, ImportError> {
    let path = path.to_path_buf();
    within_deadline(move || import(&path, &ImportOptions::default()))
}

#[track_caller]
fn expect_not_regular(e: &ImportError, file: &Path, pointer: &str, kind: &str) {
    let msg = e.to_string();
    assert_eq!(e.pointer, pointer, "{msg}");
    assert!(
        msg.contains(&format!(
            "{} is not a regular file ({kind})",
            file.display()
        )),
        "{msg}"
    );
}

#[test]
fn a_buffer_that_is_a_named_pipe_is_an_error() {
    let dir = folder("buffer-fifo");
    mkfifo(&dir.join("pipe.bin"));
    let mut d = base();
    d.json["buffers"][0]["uri"] = json!("pipe.bin");
    let model = dir.join("model.gltf");
    std::fs::write(&model, to_gltf(&d)).expect("write");
    let e = import_file(&model).expect_err("a FIFO buffer imported");
    assert!(
        e.to_string().starts_with(&model.display().to_string()),
        "{e}"
    );
    let real = dir.canonicalize().expect("real path").join("pipe.bin");
    expect_not_regular(&e, &real, "/buffers/0/uri", "a named pipe");
}

#[test]
fn an_image_that_is_a_named_pipe_is_an_error() {
    let dir = folder("image-fifo");
    mkfifo(&dir.join("pipe.png"));
    let mut d = base();
    d.json["images"] = json!([{"uri": "pipe.png"}]);
    let model = dir.join("model.gltf");
    std::fs::write(&model, to_gltf(&d)).expect("write");
    let e = import_file(&model).expect_err("a FIFO image imported");
    let real = dir.canonicalize().expect("real path").join("pipe.png");
    expect_not_regular(&e, &real, "/images/0/uri", "a named pipe");
}

#[test]
fn a_model_that_is_a_named_pipe_or_a_device_is_an_error() {
    let dir = folder("model-fifo");
    let model = dir.join("model.gltf");
    mkfifo(&model);
    let e = import_file(&model).expect_err("a FIFO model imported");
    expect_not_regular(&e, &model, "", "a named pipe");
    assert!(
        e.to_string().starts_with(&model.display().to_string()),
        "{e}"
    );
    let zero = Path::new("/dev/zero");
    let e = import_file(zero).expect_err("/dev/zero imported");
    expect_not_regular(&e, zero, "", "a character device");
    let e = import_file(&dir).expect_err("a folder imported");
    expect_not_regular(&e, &dir, "", "a directory");
}

#[test]
fn a_device_in_the_model_folder_is_an_error() {
    // `/dev` as the model's folder: `zero` resolves inside it and is a character device.
    let mut d = base();
    d.json["buffers"][0]["uri"] = json!("zero");
    let bytes = to_gltf(&d);
    let e = within_deadline(move || {
        import_slice(
            &bytes,
            Some(Path::new("/dev")),
            Path::new("dev-model.gltf"),
            &ImportOptions::default(),
        )
    })
    .expect_err("/dev/zero as a buffer imported");
    expect_not_regular(
        &e,
        Path::new("/dev/zero"),
        "/buffers/0/uri",
        "a character device",
    );
    // The same as an image.
    let mut d = base();
    d.json["images"] = json!([{"uri": "zero"}]);
    let bytes = to_gltf(&d);
    let e = within_deadline(move || {
        import_slice(
            &bytes,
            Some(Path::new("/dev")),
            Path::new("dev-model.gltf"),
            &ImportOptions::default(),
        )
    })
    .expect_err("/dev/zero as an image imported");
    expect_not_regular(
        &e,
        Path::new("/dev/zero"),
        "/images/0/uri",
        "a character device",
    );
}

#[test]
fn a_link_to_a_device_is_refused_as_outside_the_folder() {
    let dir = folder("link-zero");
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.bin")).expect("symlink");
    let mut d = base();
    d.json["buffers"][0]["uri"] = json!("zero.bin");
    let model = dir.join("model.gltf");
    std::fs::write(&model, to_gltf(&d)).expect("write");
    let e = import_file(&model).expect_err("a link to /dev/zero imported");
    let msg = e.to_string();
    assert_eq!(e.pointer, "/buffers/0/uri", "{msg}");
    assert!(
        msg.contains("zero.bin resolves to /dev/zero, outside the model's folder"),
        "{msg}"
    );
}

#[test]
fn a_buffer_file_longer_than_its_byte_length_warns() {
    let dir = folder("long-buffer");
    let mut d = base();
    let mut long = d.bin.clone();
    long.extend_from_slice(&[0xAB; 10]);
    std::fs::write(dir.join("long.bin"), &long).expect("write");
    d.json["buffers"][0]["uri"] = json!("long.bin");
    let model = dir.join("model.gltf");
    std::fs::write(&model, to_gltf(&d)).expect("write");
    let a = import_file(&model).unwrap_or_else(|e| panic!("{e}"));
    let w = a
        .warnings
        .iter()
        .find(|w| w.code == WarningCode::BufferLongerThanByteLength)
        .unwrap_or_else(|| panic!("{:?}", a.warnings));
    assert_eq!(w.pointer, "/buffers/0/byteLength");
    assert!(
        w.message.contains(&format!(
            "byteLength {} but {} has {} bytes",
            d.bin.len(),
            dir.canonicalize().expect("real").join("long.bin").display(),
            long.len()
        )),
        "{w}"
    );
    assert_eq!(a.meshes[0].primitives[0].positions.len(), 3);
}

#[test]
fn a_buffer_file_longer_than_the_budget_is_refused_before_reading() {
    let dir = folder("big-buffer");
    let mut d = base();
    let mut long = d.bin.clone();
    long.resize(long.len() + (1 << 20), 0);
    std::fs::write(dir.join("long.bin"), &long).expect("write");
    d.json["buffers"][0]["uri"] = json!("long.bin");
    let model = dir.join("model.gltf");
    let json = to_gltf(&d);
    std::fs::write(&model, &json).expect("write");
    let limit = json.len() as u64 + d.bin.len() as u64;
    let options = ImportOptions {
        max_decoded_bytes: limit,
        ..ImportOptions::default()
    };
    let e = import(&model, &options).expect_err("over budget");
    let msg = e.to_string();
    assert_eq!(e.pointer, "/buffers/0/uri", "{msg}");
    assert!(
        msg.contains(&format!(
            "decoding needs {} bytes in all, more than the limit of {limit} bytes",
            long.len()
        )),
        "{msg}"
    );
}
