//! Simulated runs carry the plant's truth and the unshaped reference, and `design evaluate`
//! judges the true tip: end to end through `design synth`, `design simulate` and
//! `design evaluate --json`.

#[path = "support/shipped.rs"]
mod shipped;

use ctl::{Reference, ReferenceContext};
use design::run::Run;
use design::simulate::{SimSpec, simulate_to_run};
use shipped::{art_1dof, cfg};
use std::process::Command;

/// The truth columns are the plant's: the true tip is the summary's, sample for sample, and
/// a plant with a mode more than the design model has that many flexible coordinates.
#[test]
fn a_simulated_run_carries_the_true_tip_the_modes_and_the_unshaped_reference() {
    let base = model::load_rig(&cfg("rig1dof-horizontal.toml")).unwrap();
    let plant = base.with_modes(base.fidelity.modes_per_link + 1);
    let art = art_1dof();
    let ctx = ReferenceContext::for_rig(art, &plant.envelope());
    let r = Reference::parse("step:0.5@0.2", &ctx).unwrap();
    let (run, summary) = simulate_to_run(&plant, art, r, &SimSpec::new(1.0, 3)).unwrap();
    let tip = run.column("true_tip1").expect("a true tip column");
    let expected: Vec<f64> = summary.true_tip(0).collect();
    assert_eq!(tip, expected.as_slice());
    let modes: Vec<&str> = run
        .schema
        .truth
        .iter()
        .skip(1)
        .map(|s| s.name.as_str())
        .collect();
    let want: Vec<String> = (1..=plant.fidelity.modes_per_link)
        .map(|i| format!("q1_{i}"))
        .collect();
    assert_eq!(modes, want);
    // The true tip differs from the estimate (the run would not need it otherwise) and from
    // the pot by the tip's bending: the first mode moves during the step.
    let q1 = run.column("true_q1_1").unwrap();
    assert!(q1.iter().any(|q| q.abs() > 1e-6));
    let est = run.column("yc_tip1").unwrap();
    assert!(tip.iter().zip(est).any(|(a, b)| (a - b).abs() > 1e-5));
    // step:0.5 asked for a step; the shaper made a ramp of it.
    let raw = run.column("unshaped_tip1").unwrap();
    let shaped = run.column("ref_tip1").unwrap();
    let t = run.time();
    let k = t.iter().position(|&t| t > 0.25).unwrap();
    assert_eq!(raw[k], 0.5);
    assert!(shaped[k] < 0.4, "{}", shaped[k]);
}

fn design(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .output()
        .unwrap()
}

/// 2DOF: the shoulder moves, the elbow holds. The evaluation uses the true tips, judges the
/// elbow on its excursion (the same number computed here from the run file) and never as a
/// step, and every new goal gets a defined value.
#[test]
fn simulate_then_evaluate_judges_the_true_tip_and_the_held_joint() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("eval_simulated_truth");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (art, run_csv, goals) = (dir.join("ctl.bin"), dir.join("run.csv"), dir.join("g.toml"));
    let rig = s(&cfg("rig2dof-horizontal.toml"));
    let out = design(&[
        "synth",
        &rig,
        "--design",
        &s(&cfg("design-2dof.toml")),
        "-o",
        &s(&art),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = design(&[
        "simulate",
        &rig,
        "--controller",
        &s(&art),
        "--reference",
        "move:0.5@0.5|hold",
        "--duration",
        "4.5",
        "-o",
        &s(&run_csv),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let names = design::eval::GOAL_NAMES
        .iter()
        .map(|g| format!("{g} = 1e6\n"))
        .collect::<String>();
    std::fs::write(&goals, format!("[goals]\n{names}")).unwrap();
    let out = design(&[
        "evaluate",
        &s(&run_csv),
        "--rig",
        &rig,
        "--goals",
        &s(&goals),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let joints = v["metrics"]["joints"].as_array().unwrap();
    assert_eq!(joints[0]["tip"], "true_tip1");
    assert_eq!(joints[0]["tip_source"], "true");
    assert_eq!(joints[0]["moves"].as_array().unwrap().len(), 1);
    assert!(joints[0]["hold"].is_null());
    assert!(joints[1]["steps"].as_array().unwrap().is_empty());

    // The elbow's excursion from the shoulder's first move on, from the file itself.
    let run = Run::read(&run_csv).unwrap();
    let (t, r1, tip2) = (
        run.time(),
        run.column("ref_tip1").unwrap(),
        run.column("true_tip2").unwrap(),
    );
    let ka = r1.iter().position(|&r| r != r1[0]).unwrap() - 1;
    let excursion = tip2[ka..]
        .iter()
        .map(|y| (y - tip2[ka]).abs())
        .fold(0.0, f64::max);
    let hold = &joints[1]["hold"];
    assert_eq!(hold["from_s"].as_f64().unwrap(), t[ka]);
    assert_eq!(hold["excursion_rad"].as_f64().unwrap(), excursion);
    assert!(
        excursion > 1e-3,
        "the elbow did not feel the shoulder: {excursion}"
    );

    let rows = v["goals"].as_array().unwrap();
    for row in rows {
        assert!(row["value"].is_number(), "undefined: {row}");
    }
    let on = |ch: &str| -> Vec<&str> {
        rows.iter()
            .filter(|r| r["channel"] == ch)
            .map(|r| r["goal"].as_str().unwrap())
            .collect()
    };
    assert_eq!(on("tip2"), ["hold_excursion_rad", "rms_tip_error_rad"]);
    assert!(on("tip1").contains(&"overshoot_pct") && !on("tip1").contains(&"hold_excursion_rad"));
    assert_eq!(
        rows.iter()
            .filter(|r| r["goal"] == "residual_strain_sigma")
            .count(),
        4
    );
}

/// The in-memory run (`RunCollector`, no text) is the file's run read back, bit for bit.
#[test]
fn the_in_memory_run_is_the_written_file_read_back() {
    let rig = model::load_rig(&cfg("rig1dof-horizontal.toml")).unwrap();
    let art = art_1dof();
    let ctx = ReferenceContext::for_rig(art, &rig.envelope());
    let spec = SimSpec::new(0.5, 5);
    let reference = || Reference::parse("step:0.5@0.1", &ctx).unwrap();
    let (run, _) = simulate_to_run(&rig, art, reference(), &spec).unwrap();
    let schema = design::simulate::run_schema(&rig, art).unwrap();
    let mut w = design::run::RunWriter::new(Vec::new(), schema).unwrap();
    design::simulate::simulate(&rig, art, reference(), &spec, &mut w).unwrap();
    let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
    let file = Run::parse(&text, "file").unwrap();
    assert_eq!(run.columns, file.columns);
    assert_eq!(run.schema, file.schema);
    assert_eq!(run.len(), 500);
    let bits = |r: &Run| -> Vec<Vec<u64>> {
        r.data
            .iter()
            .map(|c| c.iter().map(|v| v.to_bits()).collect())
            .collect()
    };
    assert!(bits(&run) == bits(&file));
    assert_eq!(run.column("true_tip1"), file.column("true_tip1"));
}
