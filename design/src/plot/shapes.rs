//! Mode shapes along the links (the seed's Fig. 19.17): per link, its clamped basis functions
//! (left) and its part of the arm's coupled modes (right), labelled with their frequencies.

use super::axes::draw_line;
use super::render::{Figure, de, render};
use super::style;
use super::{PlotError, PlotSummary};
use crate::analysis::shapes::Shapes;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

struct ShapeFigure<'a> {
    title: &'a str,
    shapes: &'a Shapes,
}

impl Figure for ShapeFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PlotSummary, String> {
        let s = self.shapes;
        let nl = s.x.len();
        let (top, body) = root.split_vertically(30);
        top.draw(&Text::new(
            self.title.to_string(),
            (10, 5),
            ("sans-serif", style::CAPTION_SIZE),
        ))
        .map_err(de)?;
        let areas = body.split_evenly((nl, 2));
        let mut series = 0;
        for j in 0..nl {
            let xs = &s.x[j];
            let l = xs.last().copied().unwrap_or(1.0);
            for (col, area) in areas[2 * j..2 * j + 2].iter().enumerate() {
                let (caption, curves): (String, Vec<(f64, &Vec<f64>)>) = if col == 0 {
                    (
                        format!("link {} clamped, with its tip body", j + 1),
                        s.clamped[j].iter().map(|m| (m.hz, &m.w[0])).collect(),
                    )
                } else {
                    (
                        format!("link {} in the arm's coupled modes", j + 1),
                        s.coupled.iter().map(|m| (m.hz, &m.w[j])).collect(),
                    )
                };
                let mut chart = ChartBuilder::on(area)
                    .caption(caption, ("sans-serif", style::FONT_SIZE))
                    .margin(10)
                    .x_label_area_size(35)
                    .y_label_area_size(50)
                    .build_cartesian_2d(0.0..l, -1.1..1.1)
                    .map_err(de)?;
                chart
                    .configure_mesh()
                    .x_desc("x [m]")
                    .y_desc("W / max|W|")
                    .label_style(("sans-serif", style::FONT_SIZE - 2))
                    .light_line_style(RGBColor(235, 235, 235))
                    .draw()
                    .map_err(de)?;
                for (i, (hz, w)) in curves.iter().enumerate() {
                    let pts: Vec<(f64, f64)> = xs.iter().copied().zip(w.iter().copied()).collect();
                    draw_line(
                        &mut chart,
                        pts,
                        style::colour(i),
                        2,
                        style::pattern(i),
                        &format!("mode {}: {hz:.2} Hz", i + 1),
                    )?;
                    series += 1;
                }
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerLeft)
                    .label_font(("sans-serif", style::FONT_SIZE - 4))
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .draw()
                    .map_err(de)?;
            }
        }
        Ok(PlotSummary {
            series,
            panels: 2 * nl,
        })
    }
}

/// Draw the mode shapes into `path` (SVG or PNG).
pub fn draw_shapes(title: &str, shapes: &Shapes, path: &Path) -> Result<PlotSummary, PlotError> {
    let nl = shapes.x.len().max(1) as u32;
    render(
        &ShapeFigure { title, shapes },
        path,
        (style::WIDTH, 30 + nl * 380),
    )
}
