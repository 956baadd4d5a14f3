//! Colours, line widths and text styles shared by all figures.

use crate::model::{Dash, LineStyle};
use plotters::style::{FontStyle, RGBColor, ShapeStyle, TextStyle};

/// The Okabe–Ito colour-blind-safe palette, ordered for contrast on white
/// (blue, vermillion, bluish green, reddish purple, orange, sky blue, black, yellow).
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0x00, 0x72, 0xB2),
    (0xD5, 0x5E, 0x00),
    (0x00, 0x9E, 0x73),
    (0xCC, 0x79, 0xA7),
    (0xE6, 0x9F, 0x00),
    (0x56, 0xB4, 0xE9),
    (0x00, 0x00, 0x00),
    (0xF0, 0xE4, 0x42),
];

/// The RGB colour of palette index `index` (wrapping around the 8 colours).
pub fn palette_colour(index: usize) -> (u8, u8, u8) {
    PALETTE[index % PALETTE.len()]
}

/// The font family written into the SVG and registered with plotters: `DejaVu Sans` first (the
/// embedded font), the generic family as a fallback for SVG viewers.
pub(crate) const FONT_FAMILY: &str = "DejaVu Sans, sans-serif";

/// Text colour (near-black).
pub(crate) const INK: RGBColor = RGBColor(0x1A, 0x1A, 0x1A);
/// Major grid lines.
pub(crate) const GRID_BOLD: RGBColor = RGBColor(0xD0, 0xD0, 0xD0);
/// Minor grid lines.
pub(crate) const GRID_LIGHT: RGBColor = RGBColor(0xEC, 0xEC, 0xEC);
/// Reference lines.
pub(crate) const REFERENCE: RGBColor = RGBColor(0x55, 0x55, 0x55);

/// Supersampling factor: plotters works in integer pixels, so figures are laid out at this
/// multiple of their output size and the SVG's `width`/`height` are divided back down (its
/// `viewBox` keeps the fine grid). Curves are then placed to 1/`SS` of an output pixel.
pub(crate) const SS: u32 = 2;
/// [`SS`] as an `i32`, for backend coordinates.
const SS_I32: i32 = 2;
const _: () = assert!(SS_I32 as u32 == SS);

/// `v` output pixels in layout pixels.
pub(crate) const fn px(v: i32) -> i32 {
    v * SS_I32
}

/// Stroke width of data lines, in output pixels.
pub(crate) const LINE_WIDTH: u32 = 2;

/// `(on, off)` dash lengths in layout pixels, or `None` for a solid line.
pub(crate) fn dash_pattern(dash: Dash) -> Option<(i32, i32)> {
    match dash {
        Dash::Solid => None,
        Dash::Dashed => Some((px(12), px(7))),
        Dash::Dotted => Some((px(3), px(5))),
    }
}

/// The plotters colour of a line style.
pub(crate) fn colour(style: LineStyle) -> RGBColor {
    let (r, g, b) = palette_colour(style.colour);
    RGBColor(r, g, b)
}

/// The stroke of a data line.
pub(crate) fn stroke(style: LineStyle) -> ShapeStyle {
    ShapeStyle {
        color: plotters::style::Color::to_rgba(&colour(style)),
        filled: false,
        stroke_width: LINE_WIDTH * SS,
    }
}

/// Text in the embedded font at plotters size `size` in output pixels (the SVG font size is
/// `size / 1.24`).
pub(crate) fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size * f64::from(SS))).color(&INK)
}

/// Bold text in the embedded font.
pub(crate) fn bold_text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size * f64::from(SS), FontStyle::Bold)).color(&INK)
}
