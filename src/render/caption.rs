//! The caption drawn into a frame (scenario, μ, f, ζ, wavelength): text
//! rasterised on the CPU into a small panel that the renderer composites as
//! its overlay, so window and PNG show the same pixels.

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use image::{Rgba, RgbaImage};

use super::RenderError;
use crate::solver::analysis::stability::ComplexEigenvalue;

/// The caption of a mode, the same in exported frames and in the viewer:
/// what was solved, the mode's frequency, damping ratio and wavelength, and
/// how fast it grows (σ = Re λ, and the amplitude's factor per cycle,
/// e^(2πσ/ω) = e^(−πζ)).
pub fn mode_caption(name: &str, mu: f64, mode: &ComplexEigenvalue) -> [String; 2] {
    [
        format!("{name} · μ = {mu:.3}"),
        format!(
            "f = {:.2} Hz · ζ = {:.4} · wavelength {:.1} mm · σ = {:+.2} 1/s, ×{:.3} per cycle",
            mode.frequency_hz,
            mode.damping_ratio,
            1e3 * mode.wavelength,
            mode.real,
            (-std::f64::consts::PI * mode.damping_ratio).exp()
        ),
    ]
}

/// Dark text on a translucent light panel, lines `px` pixels high.
pub fn caption_panel(lines: &[String], px: f32) -> Result<RgbaImage, RenderError> {
    let font = FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT)
        .map_err(|e| RenderError::Settings(format!("caption font: {e}")))?;
    let scaled = font.as_scaled(PxScale::from(px));
    let (pad, line_height) = ((0.5 * px).ceil(), (scaled.height() + scaled.line_gap()).ceil());
    let advance = |line: &str| line.chars().map(|c| scaled.h_advance(font.glyph_id(c))).sum::<f32>();
    let text_width = lines.iter().map(|l| advance(l)).fold(0.0, f32::max);
    let (w, h) = ((text_width + 2.0 * pad).ceil() as u32, (lines.len() as f32 * line_height + 2.0 * pad) as u32);
    let mut panel = RgbaImage::from_pixel(w, h, Rgba([255, 255, 255, 210]));
    for (row, line) in lines.iter().enumerate() {
        let baseline = pad + row as f32 * line_height + scaled.ascent();
        let mut x = pad;
        for c in line.chars() {
            let id = font.glyph_id(c);
            let glyph = id.with_scale_and_position(scaled.scale(), point(x, baseline));
            x += scaled.h_advance(id);
            let Some(outline) = font.outline_glyph(glyph) else { continue };
            let bounds = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                let (px_x, px_y) = (bounds.min.x as i32 + gx as i32, bounds.min.y as i32 + gy as i32);
                if px_x >= 0 && px_y >= 0 && (px_x as u32) < w && (px_y as u32) < h {
                    let p = panel.get_pixel_mut(px_x as u32, px_y as u32);
                    let k = coverage.clamp(0.0, 1.0);
                    for channel in 0..3 {
                        p[channel] = (p[channel] as f32 * (1.0 - k) + 20.0 * k).round() as u8;
                    }
                    p[3] = (p[3] as f32 + (255.0 - p[3] as f32) * k).round() as u8;
                }
            });
        }
    }
    Ok(panel)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A longer line makes a wider panel, and the Greek letters the caption
    /// needs are drawn (dark pixels appear), not skipped.
    #[test]
    fn caption_draws_greek_text() {
        let short = caption_panel(&["f".into()], 20.0).unwrap();
        let long = caption_panel(&["μ = 0.40 · ζ = −0.034 · λ = 43.2 mm".into()], 20.0).unwrap();
        assert!(long.width() > 4 * short.width());
        let dark = |img: &RgbaImage| img.pixels().filter(|p| p[0] < 100).count();
        let greek = caption_panel(&["μζλ".into()], 20.0).unwrap();
        assert!(dark(&greek) > 30, "{} dark pixels", dark(&greek));
    }
}
