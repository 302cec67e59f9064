//! The pole map: eigenvalues in the z-plane with the unit circle, open and closed loop.

use super::lqg::{artifact_loop, disturbance_states};
use super::render::{Figure, de, render};
use super::style;
use super::{PlotError, PlotSummary};
use nalgebra::{Complex, DMatrix};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// The eigenvalues of A (the poles of x⁺ = A x).
pub fn poles(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    a.clone().complex_eigenvalues().iter().copied().collect()
}

/// A set of poles drawn with one colour: × for open loop, ○ for closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct PoleSet {
    pub label: String,
    pub poles: Vec<Complex<f64>>,
    pub closed: bool,
}

/// The poles of a schedule at every grid point, as up to three sets:
/// - open loop: the plant, the eigenvalues of `a_d` without the controller's input-disturbance
///   states (see [`disturbance_states`]);
/// - the disturbance model: the eigenvalues of the `d_*` block (z = 1, a random walk), shown
///   apart because they are states of the estimator, uncontrollable from the input — not plant
///   poles (absent when the design has no disturbance model);
/// - closed loop: plant, estimator (with its disturbance states), state feedback and integral
///   action, see [`super::lqg::lqg_loop`].
pub fn schedule_pole_sets(artifact: &ctl::Artifact) -> Result<Vec<PoleSet>, PlotError> {
    let n_d = disturbance_states(artifact);
    let mut open = Vec::new();
    let mut dist = Vec::new();
    let mut closed = Vec::new();
    for (k, p) in artifact.points.iter().enumerate() {
        let a = DMatrix::from_row_slice(p.a_d.rows, p.a_d.cols, &p.a_d.data);
        let np = a.nrows().saturating_sub(n_d);
        open.extend(poles(&a.view((0, 0), (np, np)).into_owned()));
        if n_d > 0 {
            dist.extend(poles(&a.view((np, np), (n_d, n_d)).into_owned()));
        }
        // Closing the broken input too gives the full closed loop: A_cl = A_L − b c (L = −c…b).
        let l = artifact_loop(artifact, k, 0)?;
        closed.extend(poles(&(&l.a - &l.b * &l.c)));
    }
    let n = artifact.points.len();
    let mut sets = vec![PoleSet {
        label: format!("open loop, plant ({n} grid points)"),
        poles: open,
        closed: false,
    }];
    if n_d > 0 {
        sets.push(PoleSet {
            label: format!("disturbance model d_* (estimator, {n_d} states)"),
            poles: dist,
            closed: false,
        });
    }
    sets.push(PoleSet {
        label: format!("closed loop ({n} grid points)"),
        poles: closed,
        closed: true,
    });
    Ok(sets)
}

struct PoleFigure<'a> {
    title: &'a str,
    sets: &'a [PoleSet],
}

impl Figure for PoleFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PlotSummary, String> {
        let r = self
            .sets
            .iter()
            .flat_map(|s| &s.poles)
            .map(|p| p.re.abs().max(p.im.abs()))
            .filter(|v| v.is_finite())
            .fold(1.0_f64, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", style::CAPTION_SIZE))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-r..r, -r..r)
            .map_err(de)?;
        chart
            .configure_mesh()
            .x_desc("Re z")
            .y_desc("Im z")
            .x_label_formatter(&super::axes::ticks(-r, r))
            .y_label_formatter(&super::axes::ticks(-r, r))
            .label_style(("sans-serif", style::FONT_SIZE))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(de)?;
        let circle: Vec<(f64, f64)> = (0..=360)
            .map(|k| {
                let a = (k as f64).to_radians();
                (a.cos(), a.sin())
            })
            .collect();
        chart
            .draw_series(LineSeries::new(circle, BLACK.stroke_width(1)))
            .map_err(de)?
            .label("unit circle")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        let mut series = 0;
        for (i, set) in self.sets.iter().enumerate() {
            let c = style::colour(i);
            let pts: Vec<(f64, f64)> = set
                .poles
                .iter()
                .filter(|p| p.re.is_finite() && p.im.is_finite())
                .map(|p| (p.re, p.im))
                .collect();
            draw_marks(&mut chart, set.closed, &set.label, pts, c)?;
            series += 1;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", style::FONT_SIZE - 2))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(de)?;
        Ok(PlotSummary { series, panels: 1 })
    }
}

/// Draw the pole sets with the unit circle into a square figure.
pub fn draw_pole_map(title: &str, sets: &[PoleSet], path: &Path) -> Result<PlotSummary, PlotError> {
    render(&PoleFigure { title, sets }, path, (700, 700))
}

/// Draws one pole set's points, circles for a closed loop and crosses for an open one, with its
/// legend entry (the z-plane map and the s-plane map).
pub(super) fn draw_marks<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    closed: bool,
    label: &str,
    pts: Vec<(f64, f64)>,
    c: RGBColor,
) -> Result<(), String> {
    let ann = if closed {
        chart
            .draw_series(
                pts.into_iter()
                    .map(|p| Circle::new(p, 5, c.stroke_width(2))),
            )
            .map_err(de)?
    } else {
        chart
            .draw_series(pts.into_iter().map(|p| Cross::new(p, 5, c.stroke_width(2))))
            .map_err(de)?
    };
    ann.label(label).legend(move |(x, y)| {
        let centre = (x + 10, y);
        let e: DynElement<'static, DB, (i32, i32)> = if closed {
            Circle::new(centre, 5, c.stroke_width(2)).into_dyn()
        } else {
            Cross::new(centre, 5, c.stroke_width(2)).into_dyn()
        };
        e
    });
    Ok(())
}
