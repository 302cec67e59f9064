//! The frames as an animated GIF (plotters' bitmap backend with its GIF encoder).

use super::{AnimateError, Animation};
use crate::plot::{font, style};
use plotters::prelude::*;
use std::path::Path;

fn err(e: impl std::fmt::Display) -> AnimateError {
    AnimateError::Draw(e.to_string())
}

/// Write `anim` to `path` as a GIF of `size` pixels, one image per frame at its frame rate.
pub fn draw_gif(anim: &Animation, path: &Path, size: (u32, u32)) -> Result<(), AnimateError> {
    font::ensure().map_err(err)?;
    let delay_ms = (1000.0 / anim.fps).round().max(10.0) as u32;
    let root = BitMapBackend::gif(path, size, delay_ms)
        .map_err(|e| AnimateError::Draw(format!("{}: {e}", path.display())))?
        .into_drawing_area();
    let r = 1.1 * anim.reach_m;
    // The payload's disc grows with its mass, visible even when small.
    let disc = (3.0 + 20.0 * anim.payload_kg.sqrt()).round() as i32;
    for f in &anim.frames {
        root.fill(&WHITE).map_err(err)?;
        let caption = format!(
            "{}  t = {:.2} s  ({}, bending ×{})",
            anim.rig, f.t, anim.source, anim.exaggerate
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", style::FONT_SIZE - 4))
            .margin(8)
            .build_cartesian_2d(-r..r, -r..r)
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Circle::new((0.0, 0.0), 5, BLACK.filled())))
            .map_err(err)?;
        for (j, line) in f.links.iter().enumerate() {
            let pts = line.iter().map(|p| (p[0], p[1]));
            chart
                .draw_series(LineSeries::new(pts, style::colour(j).stroke_width(4)))
                .map_err(err)?;
        }
        let p = (f.payload[0], f.payload[1]);
        chart
            .draw_series(std::iter::once(Circle::new(p, disc, BLACK.filled())))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(())
}
