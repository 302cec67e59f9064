//! Sorting run columns into panels, decimation, and the font error.

#[path = "eval_support.rs"]
mod support;

use design::plot::{Select, parse_signals, style, time_panels};
use design::run::Run;
use support::{Synth, scratch};

fn run(s: &Synth, name: &str) -> Run {
    Run::parse(&s.csv(), name).unwrap()
}

#[test]
fn default_panels_and_patterns_are_the_same_for_every_run() {
    let (a, b) = (
        run(&Synth::default(), "a.csv"),
        run(
            &Synth {
                zeta: 0.3,
                ..Synth::default()
            },
            "b.csv",
        ),
    );
    let labels = vec!["sim".to_string(), "exp".to_string()];
    let panels = time_panels(&[&a, &b], &labels, &[]).unwrap();
    let titles: Vec<_> = panels
        .iter()
        .map(|p| (p.title.as_str(), p.unit.as_str()))
        .collect();
    assert_eq!(
        titles,
        [("angles", "rad"), ("strain", "1"), ("inputs", "V")]
    );
    let angles = &panels[0].traces;
    assert_eq!(angles.len(), 6);
    // The same signal has the same pattern in both runs, and differs only in run (colour).
    for k in 0..3 {
        assert_eq!(angles[k].pattern, angles[k + 3].pattern);
        assert_eq!((angles[k].run, angles[k + 3].run), (0, 1));
    }
    assert_eq!(angles[0].pattern, style::pattern(0));
    assert_eq!(angles[2].pattern, style::REF_PATTERN);
    assert_ne!(angles[0].pattern, angles[1].pattern);

    // Without strain gauges the default shows the modal coordinates instead.
    let text = Synth::default().csv().replace("sg1 [1]", "tacho2 [rad/s]");
    let no_sg = Run::parse(&text, "c.csv").unwrap();
    let panels = time_panels(&[&no_sg], &["c".into()], &[]).unwrap();
    assert_eq!(panels[1].title, "modal coordinates");
    assert_eq!(panels[1].traces[0].label, "c: xhat_q1");
}

#[test]
fn long_runs_are_decimated_keeping_the_extremes() {
    let s = Synth {
        n: 50_000,
        dt: 1e-4,
        ..Synth::default()
    };
    let r = run(&s, "long.csv");
    let sel = parse_signals("yc_tip1,sg1").unwrap();
    assert_eq!(
        sel,
        [
            Select::Column("yc_tip1".into()),
            Select::Column("sg1".into())
        ]
    );
    let panels = time_panels(&[&r], &["l".into()], &sel).unwrap();
    for (p, col) in panels.iter().zip(["yc_tip1", "sg1"]) {
        let tr = &p.traces[0];
        assert!(tr.points.len() <= 4002, "{} points", tr.points.len());
        let data = r.column(col).unwrap();
        let max = data.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = data.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(
            tr.points
                .iter()
                .map(|p| p.1)
                .fold(f64::NEG_INFINITY, f64::max),
            max
        );
        assert_eq!(
            tr.points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
            min
        );
        assert!(
            tr.points.windows(2).all(|w| w[1].0 > w[0].0),
            "time stays increasing"
        );
    }
    assert!(parse_signals("tip, bad name").is_err());
    // Explicit columns go to their group's panel; ungrouped ones share a panel per unit.
    let sel = parse_signals("sg1,tacho1,yc_tipv1,ref_theta1").unwrap();
    let panels = time_panels(&[&r], &["l".into()], &sel).unwrap();
    let titles: Vec<_> = panels
        .iter()
        .map(|p| (p.title.as_str(), p.unit.as_str(), p.traces.len()))
        .collect();
    assert_eq!(
        titles,
        [
            ("strain", "1", 1),
            ("signals", "rad/s", 2),
            ("angles", "rad", 1)
        ]
    );
}

#[test]
fn a_bad_font_file_is_reported() {
    let dir = scratch("plot_time_font");
    let csv = dir.join("r.csv");
    std::fs::write(
        &csv,
        Synth {
            n: 100,
            ..Synth::default()
        }
        .csv(),
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_design"))
        .args([
            "plot".as_ref(),
            csv.as_os_str(),
            "-o".as_ref(),
            dir.join("f.png").as_os_str(),
        ])
        .env("FLEXARM_FONT", &csv)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("r.csv is not a TrueType/OpenType font"),
        "{err}"
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_design"))
        .args([
            "plot".as_ref(),
            csv.as_os_str(),
            "-o".as_ref(),
            dir.join("f.svg").as_os_str(),
        ])
        .env("FLEXARM_FONT", dir.join("missing.ttf"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("missing.ttf") && err.contains("fonts-dejavu-core"),
        "{err}"
    );
}
