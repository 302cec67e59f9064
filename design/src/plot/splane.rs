//! The pole–zero map in the s-plane on a log-polar scale: a point s = ωₙ·e^{j(π/2 + asin ζ)}
//! is drawn at its own angle (so the lines of constant damping ζ stay rays) and at the radius
//! log₁₀(ωₙ/ω₀), so poles from 0.1 rad/s to 10⁵ rad/s are all readable — on a linear plane the
//! fast ones squeeze the slow ones into the origin (as a 1 kHz design's z-plane map squeezes
//! them all to z ≈ 1). Discrete poles enter as s = ln(z)/T ([`z_to_s`]).

use super::poles::{PoleSet, draw_marks};
use super::render::{Figure, de, render};
use super::style;
use super::{PlotError, PlotSummary};
use nalgebra::Complex;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// s = ln(z)/T; `None` for z = 0 (a deadbeat pole, infinitely fast).
pub fn z_to_s(z: Complex<f64>, ts: f64) -> Option<Complex<f64>> {
    (z.norm() > 0.0).then(|| z.ln() / ts)
}

/// Natural frequency ωₙ = |s| and damping ζ = −Re s/|s| (1 for s = 0).
pub fn wn_zeta(s: Complex<f64>) -> (f64, f64) {
    let wn = s.norm();
    (wn, if wn > 0.0 { -s.re / wn } else { 1.0 })
}

struct SPlane<'a> {
    title: &'a str,
    sets: &'a [PoleSet],
    /// ω₀ (the centre) and the outermost decade, rad/s.
    w0: f64,
    decades: f64,
}

impl SPlane<'_> {
    fn map(&self, s: Complex<f64>) -> (f64, f64) {
        let (wn, _) = wn_zeta(s);
        if wn <= self.w0 {
            return (0.0, 0.0);
        }
        let r = (wn / self.w0).log10();
        (r * s.re / wn, r * s.im / wn)
    }
}

impl Figure for SPlane<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PlotSummary, String> {
        let r = self.decades * 1.05;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", style::CAPTION_SIZE))
            .margin(15)
            .build_cartesian_2d(-r..r, -r..r)
            .map_err(de)?;
        let grey = RGBColor(200, 200, 200);
        let label_style = ("sans-serif", style::FONT_SIZE - 4)
            .into_font()
            .color(&RGBColor(90, 90, 90));
        // ωₙ circles at each decade, labelled on the positive imaginary axis.
        for d in 1..=(self.decades.floor() as i32) {
            let rr = d as f64;
            let circle: Vec<(f64, f64)> = (0..=360)
                .map(|k| {
                    let a = (k as f64).to_radians();
                    (rr * a.cos(), rr * a.sin())
                })
                .collect();
            chart
                .draw_series(LineSeries::new(circle, grey.stroke_width(1)))
                .map_err(de)?;
            let w = self.w0 * 10f64.powi(d);
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("ωₙ = {w:.0e} rad/s"),
                    (0.05, rr + 0.03),
                    label_style.clone(),
                )))
                .map_err(de)?;
        }
        // ζ rays in the left half plane, both signs of Im s, and the imaginary axis (ζ = 0).
        for zeta in [0.0, 0.01, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0] {
            let wd = (1.0f64 - zeta * zeta).max(0.0).sqrt();
            for sign in [1.0, -1.0] {
                let end = (-zeta * self.decades, sign * wd * self.decades);
                chart
                    .draw_series(LineSeries::new(vec![(0.0, 0.0), end], grey.stroke_width(1)))
                    .map_err(de)?;
            }
            // The lightest rays crowd the axis: label from ζ = 0.1 on.
            if zeta >= 0.1 {
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("ζ={zeta}"),
                        (-zeta * self.decades * 1.02, wd * self.decades * 1.02),
                        label_style.clone(),
                    )))
                    .map_err(de)?;
            }
        }
        chart
            .draw_series(LineSeries::new(
                vec![(-r, 0.0), (r, 0.0)],
                grey.stroke_width(1),
            ))
            .map_err(de)?;
        let mut series = 0;
        for (i, set) in self.sets.iter().enumerate() {
            let c = style::colour(i);
            let pts: Vec<(f64, f64)> = set
                .poles
                .iter()
                .filter(|p| p.re.is_finite() && p.im.is_finite())
                .map(|&p| self.map(p))
                .collect();
            draw_marks(&mut chart, set.closed, &set.label, pts, c)?;
            series += 1;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", style::FONT_SIZE - 2))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(de)?;
        Ok(PlotSummary { series, panels: 1 })
    }
}

/// Draw continuous poles/zeros (rad/s) on the log-polar s-plane: the centre is a decade below
/// the slowest non-zero point (points slower than that, e.g. integrators, sit at the centre),
/// the rim at the fastest.
pub fn draw_s_plane(title: &str, sets: &[PoleSet], path: &Path) -> Result<PlotSummary, PlotError> {
    let wns: Vec<f64> = sets
        .iter()
        .flat_map(|s| &s.poles)
        .map(|p| p.norm())
        .filter(|w| w.is_finite() && *w > 1e-6)
        .collect();
    let lo = wns.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = wns.iter().copied().fold(0.0, f64::max);
    let (w0, decades) = if lo.is_finite() && hi > 0.0 {
        let w0 = 10f64.powf((lo.log10() - 1.0).floor());
        (w0, (hi / w0).log10().ceil().max(1.0))
    } else {
        (1.0, 1.0)
    };
    render(
        &SPlane {
            title,
            sets,
            w0,
            decades,
        },
        path,
        (800, 800),
    )
}
