//! Report building blocks: Markdown and HTML renderings of the evaluation tables.

#[path = "eval_support.rs"]
mod support;

use design::eval::report::{
    Block, Document, goals_block, margins_block, metrics_blocks, stats_block,
};
use design::eval::{Goals, check, evaluate, summarize};
use design::plot::Margins;
use design::run::Run;

#[test]
fn report_renders_every_table_in_markdown_and_html() {
    let m = evaluate(&Run::parse(&support::Synth::default().csv(), "r.csv").unwrap()).unwrap();
    let rows = check(
        &m,
        &Goals::parse("[goals]\nsettling_time_s = 0.1\npeak_u_v = 10\n", "d").unwrap(),
    );
    let mut doc = Document::new("1DOF <horizontal> & co");
    doc.push(Block::Heading(2, "Evaluation".into()));
    for b in metrics_blocks(&m) {
        doc.push(b);
    }
    doc.push(goals_block(&rows));
    doc.push(stats_block(&summarize(&[m.clone(), m.clone()])));
    let margins = Margins {
        closed_loop_stable: true,
        gain_crossover_rad_s: Some(20.0),
        phase_margin_deg: Some(45.0),
        phase_crossover_rad_s: Some(300.0),
        gain_margin: Some(2.0),
        gain_margin_db: Some(6.0206),
        lower_phase_crossover_rad_s: None,
        lower_gain_margin: None,
        lower_gain_margin_db: None,
        disk_margin: Some(0.5),
        disk_margin_rad_s: Some(25.0),
        disk_gain_margin_db: Some(4.437),
        disk_phase_margin_deg: Some(28.07),
    };
    doc.push(margins_block(&[("u|motor1".into(), margins)]));
    doc.push(Block::Figure {
        path: "step.svg".into(),
        caption: "step response".into(),
    });
    doc.push(Block::Code("a < b".into()));

    let md = doc.to_markdown();
    assert!(md.starts_with("# 1DOF <horizontal> & co\n"));
    assert!(md.contains("\n## Evaluation\n"));
    // Tables: moves, steps, strain, inputs, goals, stats, margins → 7 separator rows.
    assert_eq!(md.matches("\n|---|").count(), 7, "{md}");
    assert!(
        md.contains("| theta1 | yc_tip1 (estimate) | 1 of 1 |"),
        "{md}"
    );
    assert!(md.contains("| settling_time_s | theta1 |") && md.contains("**FAIL**"));
    assert!(
        md.contains(
            "| u\\|motor1 | stable | 20.0000 | 45.0000 | 6.02 (300.0) | – | 0.5000 | 4.44, 28.0700 |"
        ),
        "{md}"
    );
    assert!(md.contains("![step response](step.svg)"));

    let html = doc.to_html();
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    assert!(html.contains("<h1>1DOF &lt;horizontal&gt; &amp; co</h1>"));
    assert_eq!(html.matches("<table>").count(), 7);
    assert_eq!(html.matches("<tr>").count(), html.matches("</tr>").count());
    // Header + one row per goal.
    let goals_html = html.split("<table>").nth(5).unwrap();
    assert_eq!(goals_html.matches("<tr>").count(), 1 + rows.len());
    assert!(html.contains("<pre><code>a &lt; b"), "{html}");
    assert!(html.contains("<img src=\"step.svg\""));
    // Rendered, not shown as Markdown: emphasis and code spans become elements.
    assert!(html.contains("<strong>FAIL</strong>") && !html.contains("**FAIL**"));
    assert!(!html.contains('`'), "a backtick left in the HTML");
}

/// The report's Bode plot and margins are at the grid point nearest the rig's nominal operating
/// point (its payload, the joints at 0), not at grid point 0.
#[test]
fn the_report_loop_is_at_the_nominal_point() {
    let configs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    for (rig_file, design_file) in [
        ("rig1dof-horizontal.toml", "design-1dof.toml"),
        ("rig2dof-horizontal.toml", "design-2dof.toml"),
    ] {
        let rig = model::load_rig(&configs.join(rig_file)).unwrap();
        let design = design::synth::Design::load(&configs.join(design_file)).unwrap();
        let art = design::synth::synth_rig(&configs.join(rig_file), &design)
            .unwrap()
            .artifact;
        let at = &art.points[design::report::nominal_point(&art, &rig)].at;
        for (ax, &v) in art.axes.iter().zip(at) {
            let want = match ax.var {
                ctl::AxisVar::Payload => rig.payload,
                _ => 0.0,
            };
            let nearest = ax
                .grid
                .iter()
                .copied()
                .min_by(|a, b| (a - want).abs().total_cmp(&(b - want).abs()))
                .unwrap();
            assert_eq!(v, nearest, "{rig_file}: {}", ax.var.name());
        }
        assert_ne!(
            at, &art.points[0].at,
            "{rig_file}: grid point 0 is not the nominal"
        );
    }
}
