//! The PNG encoder: a figure is drawn into an in-memory RGB bitmap and encoded with the `png` crate
//! (8-bit RGB, default compression, adaptive filtering), so the same drawing gives the same bytes.

use plotters::prelude::*;

use super::raster::Area;
use super::PlotError;

/// Draws with `draw` into a white bitmap of `size` pixels and returns the PNG bytes.
///
/// Errors: [`PlotError::InvalidInput`] for a zero side (checked before drawing),
/// [`PlotError::Backend`] when drawing or encoding fails.
pub(super) fn png(
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), String>,
) -> Result<Vec<u8>, PlotError> {
    let (w, h) = size;
    if w == 0 || h == 0 {
        return Err(PlotError::InvalidInput(format!(
            "image size {w}x{h} has a zero side"
        )));
    }
    let len = (w as usize)
        .checked_mul(h as usize)
        .and_then(|n| n.checked_mul(3))
        .ok_or_else(|| PlotError::InvalidInput(format!("image size {w}x{h} is too large")))?;
    let mut rgb = vec![255u8; len];
    {
        // The backend borrows the buffer until the end of this block.
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root).map_err(PlotError::Backend)?;
        root.present()
            .map_err(|e| PlotError::Backend(e.to_string()))?;
    }
    let backend = |e: ::png::EncodingError| PlotError::Backend(format!("PNG encoding: {e}"));
    let mut out = Vec::new();
    let mut encoder = ::png::Encoder::new(&mut out, w, h);
    encoder.set_color(::png::ColorType::Rgb);
    encoder.set_depth(::png::BitDepth::Eight);
    encoder.set_compression(::png::Compression::Default);
    encoder.set_adaptive_filter(::png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header().map_err(backend)?;
    writer.write_image_data(&rgb).map_err(backend)?;
    writer.finish().map_err(backend)?;
    Ok(out)
}
