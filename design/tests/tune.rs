//! `design tune`: the tuner never returns worse than its start, improves a
//! deliberately bad start, writes a design file that `design synth` reads with only the weights
//! changed, is deterministic (same seed, same result, whatever the thread count), and refuses bad
//! input with a clear error.
//!
//! The small problem: the shipped 1DOF design on a 3-point payload grid (0, 0.1, 0.2 kg: it
//! covers the scenarios 0.08–0.12 kg), judged on the 3-mode plant over the three payload
//! scenarios, with a budget of one or two search iterations.

#[path = "support/shipped.rs"]
mod shipped;

use design::synth::{Design, synth_rig};
use design::tune::judge::EFFORT_WEIGHT;
use design::tune::{TuneSpec, Tuned, Verdict, judge, tune};
use shipped::cfg;
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// A test's own copy of a design file, in a fresh temporary directory.
fn write_design(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flexarm-tune-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("design.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The shipped 1DOF design on the small grid, with `q_p` as given.
/// The shipped 1DOF design on a coarser grid, with the weights of the static-law design it had
/// before the model feedforward (q_v 1, q_i 1e-3, r 1, q_w 1e-4) and the given q_p.
fn small_design(q_p: &str) -> String {
    let text = std::fs::read_to_string(cfg("design-1dof.toml")).unwrap();
    let grid = "grid = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25]";
    assert!(text.contains(grid));
    let weights = [
        ("q_p", q_p.to_string()),
        ("q_v", "1.0".into()),
        ("q_i", "1.0e-3".into()),
        ("r", "1.0".into()),
        ("q_w", "1.0e-4".into()),
    ];
    text.replace(grid, "grid = [0.0, 0.1, 0.2]")
        .lines()
        .map(|line| {
            match weights
                .iter()
                .find(|(k, _)| line.starts_with(&format!("{k} = ")))
            {
                Some((k, v)) => format!("{k} = {v}"),
                None => line.to_string(),
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

fn spec(design: &PathBuf, budget: usize, threads: usize) -> TuneSpec {
    let mut s = TuneSpec::new(cfg("rig1dof-horizontal.toml"), design);
    s.search.budget = budget;
    s.search.threads = threads;
    s
}

/// q_p 1000× too low: under the static law (where the feedback alone tracks) a sluggish tip
/// that lags the move and settles late.
fn bad_start() -> &'static Tuned {
    static T: OnceLock<Tuned> = OnceLock::new();
    T.get_or_init(|| {
        let p = write_design("bad", &small_design("0.4"));
        let mut s = spec(&p, 21, 2);
        s.rig = lossless_rig();
        s.feedforward = Some(ctl::Feedforward::Static);
        tune(&s).unwrap()
    })
}

#[test]
fn a_deliberately_bad_start_is_improved_strictly_by_raising_a_tracking_weight() {
    let t = bad_start();
    let (start, best) = (t.start(), t.best());
    assert!(start.judgement.complete(), "{:?}", start.judgement.verdict);
    assert!(
        best.judgement.complete(),
        "the best is judged on every scenario: {:?}",
        best.judgement.verdict
    );
    assert!(
        best.judgement.score < 0.9 * start.judgement.score,
        "best {} vs start {}",
        best.judgement.score,
        start.judgement.score
    );
    // Not a fit to one noise realisation: on fresh sensor noise the best is still better.
    let v = &t.validation;
    assert_ne!(v.seed, t.problem.seed);
    assert!(v.start.complete() && v.best.complete());
    assert!(
        v.best.score < 0.9 * v.start.score,
        "fresh noise: best {} vs start {}",
        v.best.score,
        v.start.score
    );
    // The remedy is the physical one: more weight on the tracking error, the tip error's own
    // (q_p) or its integral's (q_i). Under the static law the integral's is the stronger lever:
    // raising q_p alone takes the score from 33.31 to 33.08 only, and the best raises q_i 1000×
    // with q_p at 40 or at 0.4 within 0.1 % of each other's score (a near tie that the physics of
    // the drive's efficiency tipped toward keeping q_p).
    let raised = |name: &str| {
        let k = t
            .space
            .params
            .iter()
            .position(|p| p.name() == name)
            .unwrap();
        best.values[k] / start.values[k]
    };
    assert!(
        raised("q_p").max(raised("q_i")) >= 10.0,
        "q_p ×{}, q_i ×{}",
        raised("q_p"),
        raised("q_i")
    );
    // The best's score is its worst scenario's violation plus the effort term: no scenario is
    // hidden from it.
    let sc = &best.judgement.scenarios;
    assert_eq!(sc.len(), 3);
    let worst = sc.iter().map(|s| s.violation).fold(0.0, f64::max);
    let effort = sc.iter().map(|s| s.effort).fold(0.0, f64::max);
    assert!(effort > 0.0 && effort < 1.0, "{effort}");
    assert_eq!(best.judgement.score, worst + EFFORT_WEIGHT * effort);
    // Each violation is the worst value / bound of its run.
    for s in sc {
        let v = s
            .goals
            .iter()
            .map(|g| g.value.unwrap() / g.bound)
            .fold(0.0, f64::max);
        assert_eq!(s.violation, v, "{s:?}");
    }
}

#[test]
fn the_shipped_start_is_never_made_worse() {
    let p = write_design("shipped", &small_design("400.0"));
    let t = tune(&spec(&p, 11, 2)).unwrap();
    assert!(t.start().judgement.complete());
    assert!(t.best().judgement.score <= t.start().judgement.score);
    // Every complete candidate's score is exact; none that is complete beats the best.
    for c in &t.result.candidates {
        if c.judgement.complete() {
            assert!(
                c.judgement.score >= t.best().judgement.score,
                "#{}",
                c.index
            );
        }
    }
    // A cut candidate is one that cannot beat the incumbent it was polled around: here, the
    // start (a single iteration) — its lower bound reached the start's score.
    let cut: Vec<_> = t.result.candidates[1..]
        .iter()
        .filter(|c| c.judgement.verdict == Verdict::Cut)
        .collect();
    assert!(!cut.is_empty(), "some of the polls are cut short");
    for c in &cut {
        assert!(
            c.judgement.score >= t.start().judgement.score,
            "#{}",
            c.index
        );
    }
    // And the cut was right: judged in full, none of them is better than the start.
    let all: Vec<usize> = (0..t.problem.scenarios.len()).collect();
    for c in cut.iter().take(3) {
        let (_, d) = t.space.text(&c.x).unwrap();
        let full = judge(&t.problem, &d, f64::INFINITY, &all).unwrap();
        assert!(
            full.score >= c.judgement.score,
            "#{}: full score {} below its cut bound {}",
            c.index,
            full.score,
            c.judgement.score
        );
    }
}

#[test]
fn the_written_file_parses_synthesises_and_keeps_everything_else() {
    let t = bad_start();
    let input = small_design("0.4");
    let d = Design::parse(&t.text, "tuned.toml").unwrap();
    synth_rig(&cfg("rig1dof-horizontal.toml"), &d).unwrap();
    // The weights are the best candidate's, as judged.
    let best = t.best();
    let got = [
        ("q_p", d.q_p.resolve(1, "", "", "").unwrap()[0]),
        ("q_v", d.q_v.resolve(1, "", "", "").unwrap()[0]),
        ("q_i", d.q_i.resolve(1, "", "", "").unwrap()[0]),
        ("r", d.r.resolve(1, "", "", "").unwrap()[0]),
    ];
    for (k, v) in got {
        let i = t.space.params.iter().position(|p| p.key == k).unwrap();
        assert_eq!(v, best.values[i], "{k}");
    }
    // Only weight lines differ; comments, goals and the schedule are the input's.
    let changed: Vec<(&str, &str)> = input
        .lines()
        .zip(t.text.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(input.lines().count(), t.text.lines().count());
    for (a, b) in &changed {
        let key = a.split('=').next().unwrap().trim();
        assert!(
            ["q_p", "q_v", "q_i", "r", "q_w"].contains(&key),
            "{a:?} -> {b:?}"
        );
        assert_eq!(key, b.split('=').next().unwrap().trim());
    }
    assert!(!changed.is_empty());
}

#[test]
fn same_seed_same_result_whatever_the_thread_count() {
    let p = write_design("determinism", &small_design("0.4"));
    let mut s = spec(&p, 21, 1);
    s.rig = lossless_rig();
    s.feedforward = Some(ctl::Feedforward::Static);
    let again = tune(&s).unwrap();
    let first = bad_start();
    assert_eq!(first.text, again.text);
    assert_eq!(first.validation.best, again.validation.best);
    assert_eq!(first.result.candidates.len(), again.result.candidates.len());
    for (a, b) in first.result.candidates.iter().zip(&again.result.candidates) {
        assert_eq!(a.values, b.values, "#{}", a.index);
        assert_eq!(a.judgement, b.judgement, "#{}", a.index);
    }
}

fn design_cli(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_input_is_a_clear_error() {
    let good = write_design("input", &small_design("400.0"));
    let out = good.with_file_name("out.toml");
    let (g, o) = (good.to_str().unwrap(), out.to_str().unwrap());
    let rig = cfg("rig1dof-horizontal.toml");
    let rig = rig.to_str().unwrap();

    let (code, err) = design_cli(&["tune", "no/such/rig.toml", "--design", g, "-o", o]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no/such/rig.toml"), "{err}");

    let text = small_design("400.0");
    let at = text.find("[goals]").unwrap();
    let no_goals = write_design("nogoals", &text[..at]);
    let (code, err) = design_cli(&["tune", rig, "--design", no_goals.to_str().unwrap(), "-o", o]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no [goals] table"), "{err}");
    assert!(err.contains(no_goals.to_str().unwrap()), "{err}");

    let empty_goals = write_design("emptygoals", &format!("{}[goals]\n", &text[..at]));
    let (code, err) = design_cli(&[
        "tune",
        rig,
        "--design",
        empty_goals.to_str().unwrap(),
        "-o",
        o,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("states no goal"), "{err}");

    let (code, err) = design_cli(&["tune", rig, "--design", g, "-o", o, "--budget", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--budget 0"), "{err}");

    let (code, err) = design_cli(&["tune", rig, "--design", g, "-o", o, "--reference", "jump:1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--reference"), "{err}");
    assert!(!out.exists(), "nothing is written on bad input");
}

#[test]
fn the_start_point_writes_the_input_file_unchanged() {
    let text = small_design("400.0");
    let d = Design::parse(&text, "d.toml").unwrap();
    let space = design::tune::Space::of(&d).unwrap();
    let names: Vec<String> = space.params.iter().map(|p| p.name()).collect();
    assert_eq!(names, ["q_p", "q_v", "q_i", "r", "q_w"]);
    assert_eq!(space.text(&space.start()).unwrap().0, text);
    // Per-joint lists are tuned entry by entry, and written back as lists.
    let two = std::fs::read_to_string(cfg("design-2dof.toml")).unwrap();
    let d2 = Design::parse(&two, "d2.toml").unwrap();
    let s2 = design::tune::Space::of(&d2).unwrap();
    let names: Vec<String> = s2.params.iter().map(|p| p.name()).collect();
    assert_eq!(
        names,
        [
            "q_p[0]", "q_p[1]", "q_v[0]", "q_v[1]", "q_i[0]", "q_i[1]", "r[0]", "r[1]", "q_w"
        ]
    );
    let mut x = s2.start();
    x[1] += 1.0; // q_p[1] × 10
    let (t2, d2b) = s2.text(&x).unwrap();
    assert!(t2.contains("q_p = [4.000e2, 4.000e3]"), "{t2}");
    assert_eq!(d2b.q_p, design::synth::PerItem::List(vec![400.0, 4000.0]));
}

/// rig1dof-horizontal.toml with the shoulder gear lossless (η = 1), the rig the bad start's search
/// path was recorded on. With the shipped η = 0.75 the 21 candidates find q_i × 1000 first (score
/// 32.2 → 12.9, as good a remedy by the score as q_p × 100 was, 33.3 → 14.5), and this test pins
/// the q_p path.
fn lossless_rig() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(write_lossless_rig).clone()
}

fn write_lossless_rig() -> PathBuf {
    let text = std::fs::read_to_string(cfg("rig1dof-horizontal.toml")).unwrap();
    let params = cfg("params.toml");
    let text = text
        .replace(
            "params = \"params.toml\"",
            &format!("params = {:?}", params.display().to_string()),
        )
        .replace(
            "motor = \"gm60\"",
            "motor = { name = \"gm60\", gear_efficiency = 1.0 }",
        );
    let p = write_design("lossless-rig", &text);
    assert_eq!(
        model::load_rig(&p).unwrap().joints[0].motor.gear_efficiency,
        1.0
    );
    p
}
