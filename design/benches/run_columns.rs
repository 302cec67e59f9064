//! `cargo bench -p design --bench run_columns`: what the simulated run's own columns (the true
//! tips and flexible coordinates, the unshaped reference: `design::simulate::run_schema`) cost
//! `simulate_to_run`, the in-memory run that evaluation, robustness and tuning simulate: the
//! same simulation written with the artifact's columns only and with them, side by side, then
//! read back as a `Run` (best of 5 each, 2 s of closed loop; the 2DOF rig on 3 modes a link).

use ctl::{Reference, ReferenceContext};
use design::run::{Run, RunSchema, RunWriter};
use design::simulate::{SimSpec, run_schema, simulate};
use design::synth::{Design, synth_rig};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

fn main() {
    let design = Design::load(&cfg("design-2dof.toml")).unwrap();
    let art = synth_rig(&cfg("rig2dof-horizontal.toml"), &design)
        .unwrap()
        .artifact;
    let rig = model::load_rig(&cfg("rig2dof-horizontal.toml"))
        .unwrap()
        .with_modes(3);
    let ctx = ReferenceContext::from_artifact(&art);
    let duration = 2.0;
    let in_memory = |schema: &RunSchema| {
        let r = Reference::parse("move:0.5@0.5|hold", &ctx).unwrap();
        let mut w = RunWriter::new(Vec::new(), schema.clone()).unwrap();
        simulate(&rig, &art, r, &SimSpec::new(duration, 1), &mut w).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        Run::parse(&text, "bench").unwrap().columns.len()
    };
    let best = |schema: &RunSchema| {
        (0..5)
            .map(|_| {
                let s = Instant::now();
                std::hint::black_box(in_memory(schema));
                s.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let plain = RunSchema::from_artifact(&art);
    let full = run_schema(&rig, &art).unwrap();
    let (a, b) = (best(&plain), best(&full));
    println!(
        "simulate_to_run 2DOF, 3 modes: artifact columns ({}) {:.1}× real time, with truth and unshaped ({}) {:.1}× real time: {:.2}× the time",
        plain.columns().len(),
        duration / a,
        full.columns().len(),
        duration / b,
        b / a
    );
}
