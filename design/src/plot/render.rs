//! Choosing the backend from the file name and drawing a figure on it.

use super::{PlotError, PlotSummary, font};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The file formats figures are written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
}

impl Format {
    /// The format named by a file's extension (`.svg` or `.png`, any case).
    pub fn of(path: &Path) -> Result<Format, PlotError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            _ => Err(PlotError::Format {
                path: path.display().to_string(),
            }),
        }
    }
}

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Figure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PlotSummary, String>;
}

/// Errors of drawing, as text (the backend's error type differs per backend).
pub(crate) fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Draw `fig` into `path` (SVG or PNG by extension) at `size` pixels.
pub(crate) fn render<F: Figure>(
    fig: &F,
    path: &Path,
    size: (u32, u32),
) -> Result<PlotSummary, PlotError> {
    let format = Format::of(path)?;
    font::ensure()?;
    let p = path.display().to_string();
    let err = |message: String| PlotError::Draw {
        path: p.clone(),
        message,
    };
    match format {
        Format::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(de).map_err(err)?;
            let s = fig.draw(&root).map_err(err)?;
            root.present().map_err(de).map_err(err)?;
            Ok(s)
        }
        Format::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(de).map_err(err)?;
            let s = fig.draw(&root).map_err(err)?;
            root.present().map_err(de).map_err(err)?;
            Ok(s)
        }
    }
}
