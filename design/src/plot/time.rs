//! Time responses of runs: angles (tip, hub, reference), strain or modal coordinates, inputs.
//!
//! One panel per kind of signal, time on a shared axis. Every run has one colour
//! ([`style::colour`]); within a panel each signal of a run has its own line pattern, in the same
//! order for every run, so that the same signal of a simulation and an experiment differs only in
//! colour. References are dotted.

use super::axes::{draw_line, padded, ticks};
use super::render::{Figure, de, render};
use super::style::{self, Pattern};
use super::{PlotError, PlotSummary};
use crate::eval::is_strain;
use crate::run::{Role, Run};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A group of signals selectable with `--signals`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// Tip angles: the controlled outputs in rad.
    Tip,
    /// Hub angles: the measurements in rad (potentiometers).
    Hub,
    /// References `ref_<joint>`.
    Ref,
    /// Strain gauges (see [`is_strain`]).
    Strain,
    /// Estimated modal coordinates: the states whose name starts with `q`.
    Modal,
    /// Inputs `u_<name>`.
    Input,
}

/// One item of a `--signals` list: a group or a column by its full name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Select {
    Group(Group),
    Column(String),
}

/// Parse `tip,hub,strain,u_motor1`: group names or column names; empty means the default
/// `tip,hub,ref,strain,input` (with `modal` instead of `strain` when no run has strain gauges).
pub fn parse_signals(spec: &str) -> Result<Vec<Select>, PlotError> {
    spec.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            Ok(match s {
                "tip" => Select::Group(Group::Tip),
                "hub" => Select::Group(Group::Hub),
                "ref" => Select::Group(Group::Ref),
                "strain" => Select::Group(Group::Strain),
                "modal" => Select::Group(Group::Modal),
                "input" | "u" => Select::Group(Group::Input),
                c if c.contains(char::is_whitespace) => {
                    return Err(PlotError::UnknownSignal(c.into()));
                }
                c => Select::Column(c.into()),
            })
        })
        .collect()
}

/// One line: run `run`, the `signal`-th of its panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub label: String,
    pub run: usize,
    pub pattern: Pattern,
    pub points: Vec<(f64, f64)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub unit: String,
    pub traces: Vec<Trace>,
}

fn group_of(run: &Run, c: usize) -> Option<Group> {
    let col = &run.columns[c];
    match col.role {
        Role::Ref(_) => Some(Group::Ref),
        Role::Controlled(_) if col.unit == "rad" => Some(Group::Tip),
        Role::Measurement(_) if col.unit == "rad" => Some(Group::Hub),
        Role::Measurement(_) if is_strain(&col.name, &col.unit) => Some(Group::Strain),
        Role::State(_) if col.name.trim_start_matches("xhat_").starts_with('q') => {
            Some(Group::Modal)
        }
        Role::Input(_) => Some(Group::Input),
        _ => None,
    }
}

/// The panel a group is drawn in: (title, unit).
fn panel_of(g: Group, unit: &str) -> (String, String) {
    match g {
        Group::Tip | Group::Hub | Group::Ref => ("angles".into(), "rad".into()),
        Group::Strain => ("strain".into(), unit.into()),
        Group::Modal => ("modal coordinates".into(), unit.into()),
        Group::Input => ("inputs".into(), "V".into()),
    }
}

/// At most this many points per trace: longer records keep each bucket's min and max.
const MAX_POINTS: usize = 4000;

fn decimate(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    if t.len() <= MAX_POINTS {
        return t.iter().copied().zip(y.iter().copied()).collect();
    }
    let bucket = t.len().div_ceil(MAX_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for start in (0..t.len()).step_by(bucket) {
        let end = (start + bucket).min(t.len());
        let (mut lo, mut hi) = (start, start);
        for k in start..end {
            if y[k] < y[lo] {
                lo = k;
            }
            if y[k] > y[hi] {
                hi = k;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
    }
    out
}

/// Sort the selected columns of every run into panels. `labels[i]` names run i in legends.
pub fn time_panels(
    runs: &[&Run],
    labels: &[String],
    select: &[Select],
) -> Result<Vec<Panel>, PlotError> {
    let mut select = select.to_vec();
    if select.is_empty() {
        let has_strain = runs
            .iter()
            .any(|r| (0..r.columns.len()).any(|c| group_of(r, c) == Some(Group::Strain)));
        select = [Group::Tip, Group::Hub, Group::Ref]
            .into_iter()
            .chain([
                if has_strain {
                    Group::Strain
                } else {
                    Group::Modal
                },
                Group::Input,
            ])
            .map(Select::Group)
            .collect();
    }
    let mut panels: Vec<Panel> = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        let mut per_panel: Vec<usize> = Vec::new();
        for sel in &select {
            let cols: Vec<(usize, Option<Group>)> = match sel {
                Select::Group(g) => (0..run.columns.len())
                    .filter(|&c| group_of(run, c) == Some(*g))
                    .map(|c| (c, Some(*g)))
                    .collect(),
                Select::Column(name) => {
                    let c = run
                        .columns
                        .iter()
                        .position(|c| &c.name == name)
                        .ok_or_else(|| PlotError::Nothing {
                            path: run.path.clone(),
                            what: format!("`{name}`"),
                        })?;
                    vec![(c, group_of(run, c))]
                }
            };
            for (c, g) in cols {
                let col = &run.columns[c];
                // Columns outside every group share a panel per unit.
                let (title, unit) = match g {
                    Some(g) => panel_of(g, &col.unit),
                    None => ("signals".into(), col.unit.clone()),
                };
                let p = match panels
                    .iter()
                    .position(|p| p.title == title && p.unit == unit)
                {
                    Some(p) => p,
                    None => {
                        panels.push(Panel {
                            title,
                            unit,
                            traces: Vec::new(),
                        });
                        panels.len() - 1
                    }
                };
                if per_panel.len() <= p {
                    per_panel.resize(p + 1, 0);
                }
                let pattern = if g == Some(Group::Ref) {
                    style::REF_PATTERN
                } else {
                    per_panel[p] += 1;
                    style::pattern(per_panel[p] - 1)
                };
                panels[p].traces.push(Trace {
                    label: format!("{}: {}", labels[i], col.name),
                    run: i,
                    pattern,
                    points: decimate(run.time(), &run.data[c]),
                });
            }
        }
    }
    if panels.is_empty() {
        return Err(PlotError::Nothing {
            path: runs.first().map_or(String::new(), |r| r.path.clone()),
            what: "the selected signals".into(),
        });
    }
    Ok(panels)
}

struct TimeFigure<'a> {
    panels: &'a [Panel],
}

impl Figure for TimeFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PlotSummary, String> {
        let all = || {
            self.panels
                .iter()
                .flat_map(|p| &p.traces)
                .flat_map(|t| &t.points)
        };
        let t0 = all().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let t1 = all().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        let areas = root.split_evenly((self.panels.len(), 1));
        let mut series = 0;
        for (panel, area) in self.panels.iter().zip(&areas) {
            let pts = || panel.traces.iter().flat_map(|t| &t.points).map(|p| p.1);
            let (lo, hi) = padded(
                pts().fold(f64::INFINITY, f64::min),
                pts().fold(f64::NEG_INFINITY, f64::max),
            );
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", style::CAPTION_SIZE))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(80)
                .build_cartesian_2d(t0..t1.max(t0 + 1e-9), lo..hi)
                .map_err(de)?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_desc(format!("{} [{}]", panel.title, panel.unit))
                .y_label_formatter(&ticks(lo, hi))
                .x_label_formatter(&ticks(t0, t1))
                .label_style(("sans-serif", style::FONT_SIZE))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(de)?;
            for tr in &panel.traces {
                let width = if tr.pattern == style::REF_PATTERN {
                    1
                } else {
                    2
                };
                draw_line(
                    &mut chart,
                    tr.points.clone(),
                    style::colour(tr.run),
                    width,
                    tr.pattern,
                    &tr.label,
                )?;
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
        }
        Ok(PlotSummary {
            series,
            panels: self.panels.len(),
        })
    }
}

/// Draw the panels, stacked, into `path` (`.svg` or `.png`).
pub fn draw_time(panels: &[Panel], path: &Path) -> Result<PlotSummary, PlotError> {
    let size = (
        style::WIDTH,
        style::PANEL_HEIGHT * panels.len().max(1) as u32,
    );
    render(&TimeFigure { panels }, path, size)
}
