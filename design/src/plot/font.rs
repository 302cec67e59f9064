//! The font of figure text, registered once with plotters' `ab_glyph` renderer.
//!
//! Looked up: `$FLEXARM_FONT` if set (and only it), else DejaVu Sans where Debian (`fonts-dejavu-core`),
//! Fedora and Arch install it, then Liberation Sans. SVG files name the family `sans-serif` and
//! the viewer picks its own font; the file here only sizes the text for layout.

use super::PlotError;
use plotters::style::{FontStyle, register_font};
use std::sync::OnceLock;

const CANDIDATES: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

static FONT: OnceLock<Result<String, String>> = OnceLock::new();

/// Register the font once; returns the file used.
pub fn ensure() -> Result<String, PlotError> {
    FONT.get_or_init(load).clone().map_err(|tried| {
        if let Some(path) = tried.strip_prefix("bad:") {
            PlotError::BadFont { path: path.into() }
        } else {
            PlotError::NoFont { tried }
        }
    })
}

fn load() -> Result<String, String> {
    // An explicit choice must work: no silent fallback when it does not.
    let paths: Vec<String> = match std::env::var("FLEXARM_FONT") {
        Ok(p) => vec![p],
        Err(_) => CANDIDATES.iter().map(|s| s.to_string()).collect(),
    };
    for path in &paths {
        let Ok(bytes) = std::fs::read(path) else {
            continue;
        };
        // plotters keeps a `'static` reference: the font lives as long as the process.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            for family in ["sans-serif", "serif", "monospace"] {
                if register_font(family, style, bytes).is_err() {
                    return Err(format!("bad:{path}"));
                }
            }
        }
        return Ok(path.clone());
    }
    Err(paths.join(", "))
}
