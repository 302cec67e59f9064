//! Building blocks of `design report`: a document of headings, paragraphs, tables and figures,
//! rendered as Markdown or as a standalone HTML page, and the tables of the evaluation
//! (metrics, goals, robustness statistics, stability margins).

use super::{GoalRow, MetricStats, Metrics};
use crate::plot::Margins;

/// One block of a report.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// Level 1–6 and text.
    Heading(u8, String),
    Paragraph(String),
    Table {
        header: Vec<String>,
        rows: Vec<Vec<String>>,
    },
    /// A figure file, relative to the report, and its caption.
    Figure {
        path: String,
        caption: String,
    },
    /// Preformatted text.
    Code(String),
}

/// A report: a title and its blocks.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Document {
    pub title: String,
    pub blocks: Vec<Block>,
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Document {
    pub fn new(title: &str) -> Self {
        Document {
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    pub fn push(&mut self, b: Block) -> &mut Self {
        self.blocks.push(b);
        self
    }

    /// GitHub-flavoured Markdown.
    pub fn to_markdown(&self) -> String {
        let mut s = format!("# {}\n", self.title);
        for b in &self.blocks {
            s.push('\n');
            match b {
                Block::Heading(level, text) => {
                    s += &format!("{} {text}\n", "#".repeat((*level).clamp(1, 6) as usize));
                }
                Block::Paragraph(text) => s += &format!("{text}\n"),
                Block::Table { header, rows } => {
                    let line = |cells: &[String]| {
                        format!(
                            "| {} |\n",
                            cells
                                .iter()
                                .map(|c| md_cell(c))
                                .collect::<Vec<_>>()
                                .join(" | ")
                        )
                    };
                    s += &line(header);
                    s += &format!("|{}\n", "---|".repeat(header.len()));
                    for r in rows {
                        s += &line(r);
                    }
                }
                Block::Figure { path, caption } => {
                    s += &format!("![{caption}]({path})\n\n*{caption}*\n")
                }
                Block::Code(text) => s += &format!("```\n{}\n```\n", text.trim_end()),
            }
        }
        s
    }

    /// A standalone HTML page (inline style, no scripts): the Markdown of [`Self::to_markdown`]
    /// rendered by pulldown-cmark (tables, emphasis and code as a reader expects), with any HTML
    /// in the text shown as text, never passed through.
    pub fn to_html(&self) -> String {
        use pulldown_cmark::{Event, Options, Parser, html};
        let md = self.to_markdown();
        let events = Parser::new_ext(&md, Options::ENABLE_TABLES).map(|e| match e {
            Event::Html(t) | Event::InlineHtml(t) => Event::Text(t),
            e => e,
        });
        let mut body = String::new();
        html::push_html(&mut body, events);
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n\
             <style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}}\
             table{{border-collapse:collapse;margin:0.8em 0 1.6em}}\
             td,th{{border:1px solid #999;padding:0.2em 0.6em;text-align:left}}\
             th{{background:#eee}}code{{background:#f4f4f4;padding:0 0.2em}}\
             img{{max-width:100%}}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
            html_escape(&self.title)
        )
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{v:.4}"))
}

fn sci(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{v:.3e}"))
}

fn table(header: &[&str], rows: Vec<Vec<String>>) -> Block {
    Block::Table {
        header: header.iter().map(|h| h.to_string()).collect(),
        rows,
    }
}

/// The moves and holds of a run: one row per planned move or held joint.
fn moves_block(m: &Metrics) -> Block {
    let mut rows = Vec::new();
    for j in &m.joints {
        let tip = format!("{} ({:?})", j.tip, j.tip_source).to_lowercase();
        if let Some(h) = &j.hold {
            let mut row = vec![j.joint.clone(), tip.clone(), "hold".into()];
            row.extend(std::iter::repeat_n("–".to_string(), 6));
            row.push(sci(Some(h.excursion_rad)));
            rows.push(row);
        }
        for (i, mv) in j.moves.iter().enumerate() {
            rows.push(vec![
                j.joint.clone(),
                tip.clone(),
                format!("{} of {}", i + 1, j.moves.len()),
                num(Some(mv.t_arrival)),
                sci(Some(mv.tracking.peak_tracking_error_rad)),
                sci(Some(mv.tracking.rms_tracking_error_rad)),
                sci(Some(mv.tracking.arrival_error_rad)),
                num(Some(mv.tracking.overshoot_pct)),
                num(mv.tracking.settle_1pct_after_arrival_s),
                "–".into(),
            ]);
        }
    }
    table(
        &[
            "joint",
            "tip",
            "move",
            "planned arrival [s]",
            "peak tracking error [rad]",
            "RMS tracking error [rad]",
            "arrival error [rad]",
            "overshoot [%]",
            "inside ±1 % after [s]",
            "hold excursion [rad]",
        ],
        rows,
    )
}

/// The metrics of a run: one table per moves, steps, strain gauges and inputs (empty ones left
/// out).
pub fn metrics_blocks(m: &Metrics) -> Vec<Block> {
    let mut rows = Vec::new();
    for j in m.joints.iter().filter(|j| j.hold.is_none()) {
        // Which step: the unshaped one when the run has it, and how far the limits shaped it.
        let against = match (j.shaped, j.shaped_by_rad) {
            (true, Some(by)) => format!("{} (shaped by {by:.4} rad)", j.step_reference),
            _ => j.step_reference.clone(),
        };
        if j.steps.is_empty() {
            let mut row = vec![j.joint.clone(), against.clone(), "no step".into()];
            row.extend(std::iter::repeat_n("–".to_string(), 5));
            row.push(sci(Some(j.rms_tip_error_rad)));
            rows.push(row);
        }
        for (i, s) in j.steps.iter().enumerate() {
            rows.push(vec![
                j.joint.clone(),
                against.clone(),
                format!("{} of {}", i + 1, j.steps.len()),
                num(Some(s.t_step)),
                num(s.rise_time),
                num(Some(s.overshoot_pct)),
                num(s.peak_time),
                num(s.settling_time),
                sci(Some(j.rms_tip_error_rad)),
            ]);
        }
    }
    let mut out = vec![moves_block(m)];
    out.push(table(
        &[
            "joint",
            "against",
            "step",
            "at [s]",
            "rise time [s]",
            "overshoot [%]",
            "peak time [s]",
            "settling time [s]",
            "RMS tip error [rad]",
        ],
        rows,
    ));
    if !m.strains.is_empty() {
        out.push(table(
            &[
                "strain gauge",
                "window from [s]",
                "residual RMS",
                "residual peak",
                "after arrival from [s]",
                "after arrival RMS",
                "noise σ",
                "RMS / σ",
            ],
            m.strains
                .iter()
                .map(|s| {
                    vec![
                        s.name.clone(),
                        num(s.from_s),
                        sci(s.rms),
                        sci(s.peak),
                        num(s.after_arrival_from_s),
                        sci(s.after_arrival_rms),
                        sci(s.noise_sigma),
                        num(s.residual_sigma),
                    ]
                })
                .collect(),
        ));
    }
    if !m.inputs.is_empty() {
        out.push(table(
            &["input", "effort Σu²Δt [V²s]", "peak |u| [V]"],
            m.inputs
                .iter()
                .map(|u| {
                    vec![
                        u.name.clone(),
                        sci(Some(u.effort_v2s)),
                        num(Some(u.peak_abs_v)),
                    ]
                })
                .collect(),
        ));
    }
    out
}

/// The pass/fail table.
pub fn goals_block(rows: &[GoalRow]) -> Block {
    table(
        &["goal", "channel", "value", "bound", "result"],
        rows.iter()
            .map(|r| {
                vec![
                    r.goal.into(),
                    r.channel.clone(),
                    sci(r.value),
                    sci(Some(r.bound)),
                    if r.pass { "pass" } else { "**FAIL**" }.into(),
                ]
            })
            .collect(),
    )
}

/// Robustness statistics over trials.
pub fn stats_block(stats: &[MetricStats]) -> Block {
    table(
        &[
            "metric",
            "undefined",
            "worst",
            "mean",
            "p50",
            "p90",
            "p95",
            "p99",
        ],
        stats
            .iter()
            .map(|s| {
                vec![
                    s.metric.clone(),
                    s.undefined.to_string(),
                    sci(s.worst),
                    sci(s.mean),
                    sci(s.p50),
                    sci(s.p90),
                    sci(s.p95),
                    sci(s.p99),
                ]
            })
            .collect(),
    )
}

/// Stability margins of named loops (e.g. one per input and grid point); see
/// [`crate::plot::margins`] for their definitions.
pub fn margins_block(loops: &[(String, Margins)]) -> Block {
    table(
        &[
            "loop",
            "closed loop",
            "gain crossover [rad/s]",
            "phase margin [°]",
            "gain margin [dB] (at rad/s)",
            "lower gain margin [dB] (at rad/s)",
            "disk margin α",
            "disk: ±gain [dB], ±phase [°]",
        ],
        loops
            .iter()
            .map(|(name, m)| {
                let at = |v: Option<f64>, w: Option<f64>| match (v, w) {
                    (Some(v), Some(w)) => format!("{v:.2} ({w:.1})"),
                    _ => "–".into(),
                };
                vec![
                    name.clone(),
                    if m.closed_loop_stable {
                        "stable"
                    } else {
                        "**UNSTABLE**"
                    }
                    .into(),
                    num(m.gain_crossover_rad_s),
                    num(m.phase_margin_deg),
                    at(m.gain_margin_db, m.phase_crossover_rad_s),
                    at(m.lower_gain_margin_db, m.lower_phase_crossover_rad_s),
                    num(m.disk_margin),
                    match m.disk_margin {
                        None => "–".into(),
                        Some(_) => format!(
                            "{}, {}",
                            m.disk_gain_margin_db
                                .map_or("∞".into(), |g| format!("{g:.2}")),
                            num(m.disk_phase_margin_deg)
                        ),
                    },
                ]
            })
            .collect(),
    )
}
