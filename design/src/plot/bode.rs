//! The Bode plot of a discrete loop, with its gain and phase margins marked.

use super::axes::{draw_line, padded, ticks};
use super::freq::BodeData;
use super::margins::Margins;
use super::render::{Figure, de, render};
use super::style;
use super::{PlotError, PlotSummary};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

struct BodeFigure<'a> {
    title: &'a str,
    data: &'a BodeData,
    /// `None` for an open-loop plant: no margins, no 0 dB / −180° lines.
    margins: Option<&'a Margins>,
}

impl Figure for BodeFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PlotSummary, String> {
        let d = self.data;
        let none = Margins::default();
        let m = self.margins.unwrap_or(&none);
        let plant = self.margins.is_none();
        let (w0, w1) = (d.omega[0], d.omega[d.omega.len() - 1]);
        let areas = root.split_evenly((2, 1));
        let finite = |v: &[f64]| {
            v.iter()
                .copied()
                .filter(|x| x.is_finite())
                .collect::<Vec<_>>()
        };
        let mags = finite(&d.mag_db);
        let phases = finite(&d.phase_deg);
        let range = |v: &[f64], extra: f64| {
            let lo = v.iter().copied().fold(extra, f64::min);
            let hi = v.iter().copied().fold(extra, f64::max);
            padded(lo, hi)
        };
        let (mlo, mhi) = range(&mags, if plant { mags[0] } else { 0.0 });
        let (plo, phi) = range(&phases, if plant { phases[0] } else { -180.0 });
        let pm_text = match (m.phase_margin_deg, m.gain_crossover_rad_s) {
            (Some(pm), Some(w)) => format!("PM = {pm:.1}° at {w:.3} rad/s"),
            _ => "PM: no gain crossover".into(),
        };
        let mut gm_text = match (m.gain_margin_db, m.phase_crossover_rad_s) {
            (Some(gm), Some(w)) => format!("GM = {gm:.1} dB at {w:.3} rad/s"),
            _ => "GM: no phase crossover".into(),
        };
        if let Some(low) = m.lower_gain_margin_db {
            gm_text += &format!(", lower {low:.1} dB");
        }
        if let Some(a) = m.disk_margin {
            gm_text += &format!(", disk α = {a:.2}");
        }
        if !m.closed_loop_stable && !plant {
            gm_text += " (closed loop UNSTABLE)";
        }
        if plant {
            gm_text = String::new();
        }
        let mut series = 0;
        for (k, area) in areas.iter().enumerate() {
            let (caption, ylab, lo, hi) = if k == 0 {
                let t = if plant {
                    self.title.to_string()
                } else {
                    format!("{} — {gm_text}", self.title)
                };
                (t, if plant { "|G| [dB]" } else { "|L| [dB]" }, mlo, mhi)
            } else if plant {
                (String::new(), "∠G [deg]", plo, phi)
            } else {
                (pm_text.clone(), "∠L [deg]", plo, phi)
            };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", style::CAPTION_SIZE))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(80)
                .build_cartesian_2d((w0..w1).log_scale(), lo..hi)
                .map_err(de)?;
            chart
                .configure_mesh()
                .x_desc("ω [rad/s]")
                .y_desc(ylab)
                .y_label_formatter(&ticks(lo, hi))
                .label_style(("sans-serif", style::FONT_SIZE))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(de)?;
            let (ys, level, label) = match (k, plant) {
                (0, false) => (&d.mag_db, 0.0, "L(e^jωT)"),
                (_, false) => (&d.phase_deg, -180.0, "∠L(e^jωT)"),
                (0, true) => (&d.mag_db, 0.0, "G(jω)"),
                (_, true) => (&d.phase_deg, -180.0, "∠G(jω)"),
            };
            let pts: Vec<(f64, f64)> = d
                .omega
                .iter()
                .zip(ys.iter())
                .filter(|(_, y)| y.is_finite())
                .map(|(w, y)| (*w, *y))
                .collect();
            draw_line(&mut chart, pts, style::colour(0), 2, None, label)?;
            series += 1;
            if plant {
                continue;
            }
            let grey = RGBColor(110, 110, 110);
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(w0, level), (w1, level)],
                    6,
                    4,
                    grey.stroke_width(1),
                ))
                .map_err(de)?;
            // Mark the crossovers: a vertical line at each, the margin as a bar.
            let marks = [
                (m.gain_crossover_rad_s, style::colour(1)),
                (m.phase_crossover_rad_s, style::colour(2)),
            ];
            for (w, c) in marks.iter().filter_map(|(w, c)| w.map(|w| (w, *c))) {
                chart
                    .draw_series(LineSeries::new(vec![(w, lo), (w, hi)], c.stroke_width(1)))
                    .map_err(de)?;
            }
            if let (0, Some(w), Some(gm)) = (k, m.phase_crossover_rad_s, m.gain_margin_db) {
                chart
                    .draw_series(LineSeries::new(
                        vec![(w, 0.0), (w, -gm)],
                        style::colour(2).stroke_width(4),
                    ))
                    .map_err(de)?;
            }
            if let (1, Some(w), Some(pm)) = (k, m.gain_crossover_rad_s, m.phase_margin_deg) {
                // From the −180° + 360°·j line nearest the (unwrapped) curve to the curve.
                let at = phase_at(d, w);
                chart
                    .draw_series(LineSeries::new(
                        vec![(w, at - pm), (w, at)],
                        style::colour(1).stroke_width(4),
                    ))
                    .map_err(de)?;
            }
        }
        Ok(PlotSummary { series, panels: 2 })
    }
}

/// The unwrapped phase at ω, interpolated linearly in log ω.
fn phase_at(d: &BodeData, w: f64) -> f64 {
    let k = d
        .omega
        .partition_point(|&o| o < w)
        .clamp(1, d.omega.len() - 1);
    let (w0, w1) = (d.omega[k - 1].ln(), d.omega[k].ln());
    let f = if w1 > w0 {
        ((w.ln() - w0) / (w1 - w0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    d.phase_deg[k - 1] + f * (d.phase_deg[k] - d.phase_deg[k - 1])
}

/// Draw magnitude and phase of `data` with the margins marked: a vertical line at the gain
/// crossover (orange) and at the phase crossover (green), the margins as thick bars from the
/// 0 dB / −180° lines, their values in the panel captions.
pub fn draw_bode(
    title: &str,
    data: &BodeData,
    margins: &Margins,
    path: &Path,
) -> Result<PlotSummary, PlotError> {
    if data.omega.len() < 2 {
        return Err(PlotError::Loop(
            "Bode plot needs at least two frequencies".into(),
        ));
    }
    render(
        &BodeFigure {
            title,
            data,
            margins: Some(margins),
        },
        path,
        (style::WIDTH, 2 * style::PANEL_HEIGHT),
    )
}

/// Draw magnitude and phase of an open-loop plant's response G(jω) (no margins).
pub fn draw_plant_bode(
    title: &str,
    data: &BodeData,
    path: &Path,
) -> Result<PlotSummary, PlotError> {
    if data.omega.len() < 2 || !data.mag_db.iter().any(|v| v.is_finite()) {
        return Err(PlotError::Loop(
            "Bode plot needs at least two frequencies with a finite response".into(),
        ));
    }
    render(
        &BodeFigure {
            title,
            data,
            margins: None,
        },
        path,
        (style::WIDTH, 2 * style::PANEL_HEIGHT),
    )
}
