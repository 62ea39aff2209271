//! Shared helpers of the glTF tests.
#![allow(dead_code)]

use puppetry_gltf::{Asset, ImportOptions, import};
use std::path::PathBuf;

/// `../shared/models` beside the checkout.
pub fn models_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/models"))
}

/// Imports `models/<rel>` with default options, panicking with the error text.
pub fn load(rel: &str) -> Asset {
    let path = models_dir().join(rel);
    import(&path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Asserts two floats agree to `tol`, printing both.
#[track_caller]
pub fn close(a: f32, b: f32, tol: f32) {
    assert!((a - b).abs() <= tol, "{a} vs {b} differ by {} > {tol}", (a - b).abs());
}
