//! `cargo bench -p design --bench dare`: one DARE (structure-preserving doubling) at n = 6, 12,
//! 18, 30, 40 on the rig-like scipy fixtures, and the full default 2DOF schedule.
//! The side-by-side comparison with scipy is `python3 design/benches/dare_vs_scipy.py`.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench_dare(c: &mut Criterion) {
    let mut g = c.benchmark_group("dare");
    for case in common::rig_cases() {
        g.bench_function(&case.name, |b| {
            b.iter(|| {
                design::lti::dare(black_box(&case.a), black_box(&case.b), &case.q, &case.r).unwrap()
            })
        });
    }
    g.finish();
}

fn bench_schedule(c: &mut Criterion) {
    let design = design::synth::Design::load(&common::config("design-2dof.toml")).unwrap();
    let rig = common::config("rig2dof-horizontal.toml");
    let mut g = c.benchmark_group("schedule");
    g.sample_size(10);
    g.bench_function("2dof_horizontal_default", |b| {
        b.iter(|| design::synth::synth_rig(&rig, &design).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench_dare, bench_schedule);
criterion_main!(benches);
