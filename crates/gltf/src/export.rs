//! GLB export (placeholder until written).
use crate::{Asset, ExportError};
use puppetry_anim::Clip;

/// Writes the asset and clips as GLB.
///
/// # Errors
/// Inconsistent asset data.
pub fn export_glb(_asset: &Asset, _clips: &[Clip]) -> Result<Vec<u8>, ExportError> {
    Err(ExportError::TooLarge { bytes: 0 })
}
