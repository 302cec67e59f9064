//! Cost of one simulated millisecond for the shipped rigs and fidelities:
//! * `reference`: RK4 through the point-by-point assembly (`ArmModel::rk4_step_reference`) with the
//!   original substep rule h_max = 0.5/ρ;
//! * `fast`: RK4 through the floating-frame assembly (`ArmModel::rk4_step`) with the same substeps;
//! * `SimRig`: one `read` + `write(u, 1 ms)` as `rtd --sim` and `design simulate` run it (fast assembly,
//!   the simulator's own substep rule).
//!
//! The ratio column is reference / SimRig, measured back to back in the same run. Wall times are the
//! fastest of 10 batches; `SimRig CPU` is the thread's CPU time per call over ≥ 2 s of CPU (shipped
//! and 3-mode rows only), which does not count time spent descheduled on a loaded machine.
//!
//! `cargo bench -p model --bench sim_step`

use model::arm::{ArmModel, Workspace};
use model::config::BeamModel;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

/// h_max of the original rule, 0.5/ρ.
const H_REFERENCE_RHO: f64 = 0.5;

fn sim_ns(rig: &model::Rig, steps: usize) -> (f64, usize, f64) {
    let mut s = model::SimRig::new(rig, 1).unwrap();
    let u = vec![0.3; s.n_inputs()];
    let mut y = vec![0.0; s.measurements().len()];
    for _ in 0..steps / 10 {
        s.write(&u, 1e-3);
    }
    let ns = min_of_batches(steps, || {
        s.read(&mut y);
        s.write(black_box(&u), 1e-3);
    });
    black_box(&y);
    let rho = s.stiffest_rate();
    (ns, (1e-3 / s.max_substep()).ceil() as usize, rho)
}

/// An RK4 step with the contract of `ArmModel::rk4_step`.
type Rk4Step = fn(&ArmModel, &mut Workspace, &mut [f64], &[f64], &[f64], f64) -> bool;

/// ns per simulated 1 ms of plain RK4 through `step` with `nsub` substeps.
fn arm_ns(arm: &ArmModel, x0: &[f64], nsub: usize, steps: usize, step: Rk4Step) -> f64 {
    let mut ws = Workspace::new(arm);
    let mut x = x0.to_vec();
    let u = vec![0.3; arm.n_joints()];
    let h = 1e-3 / nsub as f64;
    let ns = min_of_batches(steps, || {
        for _ in 0..nsub {
            step(arm, &mut ws, &mut x, black_box(&u), &[], h);
        }
    });
    black_box(&x);
    ns
}

/// ns per call of `f`: `BATCHES` batches of steps/`BATCHES` calls, the fastest batch (on a loaded
/// machine the minimum is the least disturbed measurement).
fn min_of_batches(steps: usize, mut f: impl FnMut()) -> f64 {
    const BATCHES: usize = 10;
    let per = (steps / BATCHES).max(1);
    let mut best = f64::INFINITY;
    for _ in 0..BATCHES {
        let t = Instant::now();
        for _ in 0..per {
            f();
        }
        best = best.min(t.elapsed().as_nanos() as f64 / per as f64);
    }
    best
}

/// CPU time of this thread, s: utime + stime of /proc/thread-self/stat in clock ticks (USER_HZ = 100
/// on Linux). None if the file cannot be read (not Linux).
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let after = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = after.split_whitespace().collect();
    // Fields after the command: state is field 3, utime 14 and stime 15 (1-based over the whole line).
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// CPU ns per 1 ms `read` + `write` of `rig`, over at least `cpu_s` seconds of this thread's CPU time
/// (immune to the time spent descheduled on a loaded machine; ±10 ms tick resolution).
fn sim_cpu_ns(rig: &model::Rig, cpu_s: f64) -> Option<f64> {
    let mut s = model::SimRig::new(rig, 1).unwrap();
    let u = vec![0.3; s.n_inputs()];
    let mut y = vec![0.0; s.measurements().len()];
    let t0 = thread_cpu_s()?;
    let mut calls = 0usize;
    while thread_cpu_s()? - t0 < cpu_s {
        for _ in 0..1000 {
            s.read(&mut y);
            s.write(black_box(&u), 1e-3);
        }
        calls += 1000;
    }
    black_box(&y);
    Some((thread_cpu_s()? - t0) * 1e9 / calls as f64)
}

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let load = |n: &str| model::load_rig(&dir.join(format!("{n}.toml"))).unwrap();
    // `cargo bench -p model --bench sim_step -- 2dof` runs only the rows whose name contains "2dof".
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    println!(
        "{:<40} {:>12} {:>5} {:>12} {:>12} {:>5} {:>8} {:>12}",
        "rig / fidelity",
        "reference ns",
        "sub",
        "fast ns",
        "SimRig ns",
        "sub",
        "ratio",
        "SimRig CPU"
    );
    for name in [
        "rig1dof-horizontal",
        "rig1dof-vertical",
        "rig2dof-horizontal",
        "rig2dof-vertical",
    ] {
        let r = load(name);
        for (what, rig, steps) in [
            ("1 mode", r.with_modes(1), 4000),
            ("2 modes (shipped)", r.with_modes(2), 2000),
            ("3 modes", r.with_modes(3), 1000),
            ("5 modes", r.with_modes(5), 300),
            (
                "fem 6 elements",
                r.with_beam(BeamModel::Fem { elements: 6 }),
                20,
            ),
        ] {
            let label = format!("{name} {what}");
            if filter.as_ref().is_some_and(|f| !label.contains(f.as_str())) {
                continue;
            }
            let (sim, sub, rho) = sim_ns(&rig, steps);
            let sim_rig = model::SimRig::new(&rig, 1).unwrap();
            let arm = sim_rig.arm().clone();
            let x0 = sim_rig.state().to_vec();
            let nsub_ref = (1e-3 * rho / H_REFERENCE_RHO).ceil().max(1.0) as usize;
            let msteps = (steps / 2).max(10);
            let refr = arm_ns(&arm, &x0, nsub_ref, msteps, ArmModel::rk4_step_reference);
            let fast = arm_ns(&arm, &x0, nsub_ref, msteps * 4, ArmModel::rk4_step);
            let cpu = if what.contains("shipped") || what == "3 modes" {
                sim_cpu_ns(&rig, 2.0).map_or("-".into(), |v| format!("{v:.0}"))
            } else {
                "-".to_string()
            };
            println!(
                "{:<40} {:>12.0} {:>5} {:>12.0} {:>12.0} {:>5} {:>8.1} {:>12}",
                label,
                refr,
                nsub_ref,
                fast,
                sim,
                sub,
                refr / sim,
                cpu
            );
        }
    }
}
