//! `cargo bench -p design --bench load`: what the daemon's start-up verification costs on the
//! largest shipped schedule (2DOF vertical: 5 × 9 × 3 = 135 grid points, 630 midpoints), side by
//! side with what loading alone cost before it (decode + validate): `load` = `ctl::from_bytes`,
//! `load_and_verify` = that plus `ctl::verify::verify` against the rig (recertification of every
//! grid point and midpoint, binding, envelope).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::{Path, PathBuf};

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

fn bench_load(c: &mut Criterion) {
    let rig_path = config("rig2dof-vertical.toml");
    let design = design::synth::Design::load(&config("design-2dof-vertical.toml")).unwrap();
    let art = design::synth::synth_rig(&rig_path, &design)
        .unwrap()
        .artifact;
    let bytes = ctl::to_bytes(&art).unwrap();
    let rig = model::load_rig(&rig_path).unwrap();
    let mut g = c.benchmark_group("load_2dof_vertical");
    g.sample_size(10);
    g.bench_function("load", |b| {
        b.iter(|| ctl::from_bytes(black_box(&bytes)).unwrap())
    });
    g.bench_function("load_and_verify", |b| {
        b.iter(|| {
            let a = ctl::from_bytes(black_box(&bytes)).unwrap();
            ctl::verify::verify(&a, Some(&rig), ctl::verify::Override::default()).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench_load);
criterion_main!(benches);
