//! The one style every figure shares: colour by run (or set), line pattern by signal.

use plotters::style::RGBColor;

/// Okabe–Ito colours (distinguishable with colour-blindness), then two more.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(120, 60, 20),   // brown
    RGBColor(90, 90, 90),    // grey
];

/// Colour of run (or set) `i`.
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A line pattern: `None` solid, `Some((dash, gap))` in pixels.
pub type Pattern = Option<(u32, u32)>;

/// Pattern of the i-th signal of a run within a panel.
pub fn pattern(i: usize) -> Pattern {
    [
        None,
        Some((10, 5)),
        Some((3, 3)),
        Some((16, 4)),
        Some((6, 2)),
    ][i % 5]
}

/// References are always dotted.
pub const REF_PATTERN: Pattern = Some((2, 4));

/// Figure geometry in pixels.
pub const WIDTH: u32 = 1000;
pub const PANEL_HEIGHT: u32 = 300;
pub const FONT_SIZE: u32 = 18;
pub const CAPTION_SIZE: u32 = 20;
