//! `design robustness` (Monte Carlo reproducibility) and `design report` (the files it writes).

#[path = "support/shipped.rs"]
mod shipped;

use shipped::{art_1dof, cfg};

use design::report::{ReportSpec, report};
use design::robust::{Perturbation, RobustSpec, robustness};

fn spec(seed: u64) -> RobustSpec {
    RobustSpec {
        trials: 6,
        seed,
        reference: "step:0.5@0.2".into(),
        duration: 1.5,
        perturbation: Perturbation::default(),
    }
}

#[test]
fn robustness_is_reproducible_and_independent_of_threads() {
    let rig = model::load_rig(&cfg("rig1dof-horizontal.toml")).unwrap();
    let a = robustness(&rig, art_1dof(), &spec(5)).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = one.install(|| robustness(&rig, art_1dof(), &spec(5)).unwrap());
    assert_eq!(a.stats, b.stats);
    let c = robustness(&rig, art_1dof(), &spec(6)).unwrap();
    assert_ne!(a.stats, c.stats);
    // The draws cover what they claim: payload in the schedule's range, factors within ±10 %.
    let (lo, hi) = design::robust::payload_range(art_1dof(), &rig);
    for t in &a.trials {
        assert!((lo..=hi).contains(&t.payload));
        for f in t
            .ei_scale
            .iter()
            .chain(&t.mass_scale)
            .chain(&t.kt_scale)
            .chain(&t.amp_scale)
        {
            assert!((0.9..=1.1).contains(f), "factor {f}");
        }
        assert!(t.initial_offset.iter().any(|v| *v != 0.0));
    }
    assert!(a.trials.windows(2).any(|w| w[0].payload != w[1].payload));
    // Every trial's metrics are in the statistics: the worst is the maximum over trials.
    let worst_peak = a
        .trials
        .iter()
        .map(|t| t.metrics.inputs[0].peak_abs_v)
        .fold(0.0, f64::max);
    let s = a
        .stats
        .iter()
        .find(|s| s.metric.starts_with("peak_u_v"))
        .unwrap();
    assert_eq!(s.worst, Some(worst_peak));
}

#[test]
fn robustness_refuses_a_bad_reference() {
    let rig = model::load_rig(&cfg("rig1dof-horizontal.toml")).unwrap();
    let mut s = spec(1);
    s.reference = "stp:1".into();
    assert!(robustness(&rig, art_1dof(), &s).is_err());
    s.reference = "step:0.5".into();
    s.trials = 0;
    assert!(robustness(&rig, art_1dof(), &s).is_err());
}

#[test]
fn report_writes_markdown_html_and_figures() {
    let dir = std::env::temp_dir().join(format!("flexarm-report-test-{}", std::process::id()));
    let spec = ReportSpec {
        trials: 2,
        seed: 1,
        reference: "step:0.5@0.2".into(),
        duration: 2.0,
    };
    let files = report(
        &cfg("rig1dof-horizontal.toml"),
        &cfg("design-1dof.toml"),
        &dir,
        &spec,
    )
    .unwrap();
    let md = std::fs::read_to_string(&files.markdown).unwrap();
    for section in [
        "## Model",
        "## Schedule and stability certificate",
        "## Step response",
        "## Loop transfer function",
        "## Poles",
        "## Evaluation",
        "## Robustness",
    ] {
        assert!(md.contains(section), "report.md lacks {section}");
    }
    assert!(md.contains("phase margin"));
    let html = std::fs::read_to_string(&files.html).unwrap();
    assert!(html.contains("<img") && html.contains("step.png"));
    for stem in ["step", "poles", "bode_u1"] {
        for ext in ["png", "svg"] {
            let p = dir.join(format!("{stem}.{ext}"));
            let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} is missing or empty", p.display());
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
