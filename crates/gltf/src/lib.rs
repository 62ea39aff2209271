//! glTF 2.0 import (and export) between files and puppetry's plain data.
#![warn(missing_docs)]

mod asset;

pub use asset::*;
