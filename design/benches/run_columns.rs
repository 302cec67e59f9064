//! `cargo bench -p design --bench run_columns`: the in-memory run that evaluation, robustness
//! and tuning simulate (`simulate_to_run`), side by side in one process (best of 5 each, 2 s of
//! closed loop, the 2DOF rig on 3 modes a link): as it was (the artifact's columns written as
//! CSV text and parsed back), the same text with the simulated run's own columns (true tips and
//! flexible coordinates, unshaped reference: `design::simulate::run_schema`), and as it is now
//! (those columns collected without text, `RunCollector`).

use ctl::{Reference, ReferenceContext};
use design::run::{Run, RunSchema, RunWriter};
use design::simulate::{SimSpec, run_schema, simulate, simulate_to_run};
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
    let reference = || Reference::parse("move:0.5@0.5|hold", &ctx).unwrap();
    let spec = SimSpec::new(duration, 1);
    let text = |schema: &RunSchema| {
        let mut w = RunWriter::new(Vec::new(), schema.clone()).unwrap();
        simulate(&rig, &art, reference(), &spec, &mut w).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        Run::parse(&text, "bench").unwrap().columns.len()
    };
    let best = |f: &dyn Fn() -> usize| {
        (0..5)
            .map(|_| {
                let s = Instant::now();
                std::hint::black_box(f());
                s.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let plain = RunSchema::from_artifact(&art);
    let full = run_schema(&rig, &art).unwrap();
    let before = best(&|| text(&plain));
    let with_text = best(&|| text(&full));
    let now = best(&|| {
        simulate_to_run(&rig, &art, reference(), &spec)
            .unwrap()
            .0
            .columns
            .len()
    });
    let x = |s: f64| duration / s;
    println!(
        "simulate_to_run, 2DOF on 3 modes, 2 s: before (text, {} columns) {:.1}× real time; \
         text with truth and unshaped ({} columns) {:.1}× ({:.2}× the time); \
         now (collected, {} columns) {:.1}× ({:.2}× the time)",
        plain.columns().len(),
        x(before),
        full.columns().len(),
        x(with_text),
        with_text / before,
        full.columns().len(),
        x(now),
        now / before
    );
}
