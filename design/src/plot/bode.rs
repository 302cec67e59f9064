//! The Bode plot of a discrete loop, with its gain and phase margins marked, or of one or
//! several open-loop responses overlaid (a legend names each), with the coherence of a
//! measured one in a panel of its own.

use super::axes::{draw_line, padded, ticks};
use super::freq::BodeData;
use super::margins::Margins;
use super::render::{Figure, de, render};
use super::style;
use super::{PlotError, PlotSummary};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One response of an overlay and its legend entry.
#[derive(Debug, Clone, Copy)]
pub struct BodeCurve<'a> {
    pub label: &'a str,
    pub data: &'a BodeData,
}

/// The coherence γ² of a measured response at its frequencies (rad/s), drawn under the Bode
/// plot with the threshold above which the estimate is trusted.
#[derive(Debug, Clone, Copy)]
pub struct Coherence<'a> {
    pub omega: &'a [f64],
    pub value: &'a [f64],
    pub threshold: f64,
}

struct BodeFigure<'a> {
    title: &'a str,
    /// The first is the loop whose margins are marked (when there are margins).
    curves: &'a [BodeCurve<'a>],
    /// `None` for open-loop plants: no margins, no 0 dB / −180° lines.
    margins: Option<&'a Margins>,
    coherence: Option<Coherence<'a>>,
}

impl Figure for BodeFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PlotSummary, String> {
        let d = self.curves[0].data;
        let none = Margins::default();
        let m = self.margins.unwrap_or(&none);
        let plant = self.margins.is_none();
        let all = |f: fn(&BodeData) -> &[f64]| {
            self.curves
                .iter()
                .flat_map(|c| f(c.data).iter().copied())
                .filter(|x| x.is_finite())
                .collect::<Vec<_>>()
        };
        let omegas = all(|d| &d.omega);
        let w0 = omegas.iter().copied().fold(f64::INFINITY, f64::min);
        let w1 = omegas.iter().copied().fold(0.0, f64::max);
        let areas = root.split_evenly((if self.coherence.is_some() { 3 } else { 2 }, 1));
        let mags = all(|d| &d.mag_db);
        let phases = all(|d| &d.phase_deg);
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
        for (k, area) in areas.iter().take(2).enumerate() {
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
            let level = if k == 0 { 0.0 } else { -180.0 };
            for (i, c) in self.curves.iter().enumerate() {
                let ys = if k == 0 {
                    &c.data.mag_db
                } else {
                    &c.data.phase_deg
                };
                let pts: Vec<(f64, f64)> = c
                    .data
                    .omega
                    .iter()
                    .zip(ys.iter())
                    .filter(|(_, y)| y.is_finite())
                    .map(|(w, y)| (*w, *y))
                    .collect();
                let label = if k == 0 {
                    c.label.to_string()
                } else {
                    format!("∠{}", c.label)
                };
                draw_line(
                    &mut chart,
                    pts,
                    style::colour(i),
                    2,
                    style::pattern(i),
                    &label,
                )?;
                series += 1;
            }
            if self.curves.len() > 1 {
                legend(&mut chart)?;
            }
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
        if let (Some(c), Some(area)) = (&self.coherence, areas.get(2)) {
            series += draw_coherence(area, c, (w0, w1))?;
        }
        Ok(PlotSummary {
            series,
            panels: areas.len(),
        })
    }
}

fn legend<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
) -> Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font(("sans-serif", style::FONT_SIZE - 2))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(de)
}

/// The coherence panel: γ² on [0, 1] and its threshold dashed. Returns the series drawn (1).
fn draw_coherence<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Coherence,
    (w0, w1): (f64, f64),
) -> Result<usize, String> {
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "coherence (the measurement is trusted where γ² ≥ {})",
                c.threshold
            ),
            ("sans-serif", style::CAPTION_SIZE),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d((w0..w1).log_scale(), 0.0..1.05)
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc("ω [rad/s]")
        .y_desc("γ²")
        .label_style(("sans-serif", style::FONT_SIZE))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(de)?;
    let pts = c
        .omega
        .iter()
        .copied()
        .zip(c.value.iter().copied())
        .collect();
    draw_line(&mut chart, pts, style::colour(0), 2, None, "γ²")?;
    chart
        .draw_series(DashedLineSeries::new(
            vec![(w0, c.threshold), (w1, c.threshold)],
            6,
            4,
            RGBColor(110, 110, 110).stroke_width(1),
        ))
        .map_err(de)?;
    Ok(1)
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
            curves: &[BodeCurve {
                label: "L(e^jωT)",
                data,
            }],
            margins: Some(margins),
            coherence: None,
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
    draw_bode_overlay(
        title,
        &[BodeCurve {
            label: "G(jω)",
            data,
        }],
        None,
        path,
    )
}

/// Draw several open-loop responses overlaid, one colour and pattern each, named in a legend;
/// with `coherence`, a third panel shows it (the first curve is then the measured one).
pub fn draw_bode_overlay(
    title: &str,
    curves: &[BodeCurve],
    coherence: Option<Coherence>,
    path: &Path,
) -> Result<PlotSummary, PlotError> {
    if curves.is_empty()
        || curves
            .iter()
            .any(|c| c.data.omega.len() < 2 || !c.data.mag_db.iter().any(|v| v.is_finite()))
    {
        return Err(PlotError::Loop(
            "Bode plot needs at least two frequencies with a finite response".into(),
        ));
    }
    let panels = if coherence.is_some() { 3 } else { 2 };
    render(
        &BodeFigure {
            title,
            curves,
            margins: None,
            coherence,
        },
        path,
        (style::WIDTH, panels * style::PANEL_HEIGHT),
    )
}
