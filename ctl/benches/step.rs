//! Time of `Controller::step` for 1DOF with 2 modes (n = 6, p = 4, m = 1, one payload axis) and
//! 2DOF with 3 modes per link (n = 16, p = 8, m = 2, θ_b2 × payload), with the flop count per
//! step and its ratio to the flop-bound time at this machine's scalar rate, measured in the same
//! process with a scalar matrix-vector kernel.
//!
//! Each case is also timed with the online payload estimator (`+est`), side by side.
//!
//! `cargo bench -p ctl --bench step` (criterion; the summary table is printed at the end).

use std::hint::black_box;
use std::time::Instant;

use criterion::Criterion;
use ctl::testing::ArtifactBuilder;
use ctl::{Artifact, AxisVar, Controller, Dims, GridPoint, Mat};

struct Case {
    name: &'static str,
    artifact: Artifact,
    /// Measurement vectors cycled through (the scheduling angle moves every sample).
    ys: Vec<Vec<f64>>,
}

/// SplitMix64.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn fill(pt: &mut GridPoint, seed: u64) {
    let mut rng = Rng(seed);
    let mut rand = |m: &mut Mat, s: f64| m.data.iter_mut().for_each(|v| *v = rng.uniform(-s, s));
    rand(&mut pt.a_d, 0.02);
    let n = pt.a_d.rows;
    for i in 0..n {
        pt.a_d.data[i * n + i] += 0.9;
    }
    rand(&mut pt.b_d, 0.1);
    rand(&mut pt.c_m, 1.0);
    rand(&mut pt.k_est, 0.02);
    rand(&mut pt.k_c, 0.1);
    rand(&mut pt.k_z, 0.1);
    rand(&mut pt.n_x, 1.0);
    rand(&mut pt.n_u, 0.1);
}

fn case(name: &'static str, d: (usize, usize, usize, usize), axes: &[(AxisVar, &[f64])]) -> Case {
    let (n, m, p, c) = d;
    let mut b = ArtifactBuilder::new(n, m, p, c);
    for (v, g) in axes {
        b = b.axis(*v, g);
    }
    let artifact = b
        .point(|at, pt| fill(pt, 1 + at.iter().map(|x| x.to_bits()).fold(0, |a, b| a ^ b)))
        .build();
    let mut rng = Rng(9);
    let ys = (0..1024)
        .map(|_| (0..p).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    Case { name, artifact, ys }
}

/// Flops of one step with re-interpolation: every corner of the 2^k cell is reduced with a lerp
/// (3 flops per value), plus the matrix-vector products of the step.
fn flops(d: Dims, axes: usize, pack_len: usize) -> usize {
    let Dims { n, m, p, c, cz, .. } = d;
    let interp = ((1 << axes) - 1) * 3 * pack_len;
    let data_update = n + p + 2 * p * n + 2 * n * p;
    let feed_forward = 2 * c * n + 2 * n * c + 2 * m * c;
    let control = n + 2 * m * n + 2 * m * cz + 2 * m;
    let outputs = 2 * 2 * c * n;
    let integral = 2 * cz;
    let time_update = n + m + 2 * n * n + 2 * n * m;
    interp + data_update + feed_forward + control + outputs + integral + time_update
}

fn pack_len(d: Dims) -> usize {
    let Dims { n, m, p, c, cz, k } = d;
    n * n
        + n * m
        + p * n
        + 2 * c * n
        + n * p
        + m * n
        + m * cz
        + n * c
        + m * c
        + (n + m) * k * c
        + n
        + m
        + p
}

/// Median time per call of `f` over several batches, ns.
fn time_ns(mut f: impl FnMut(), iters: usize) -> f64 {
    for _ in 0..iters / 10 {
        f();
    }
    let mut batches: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_nanos() as f64 / iters as f64
        })
        .collect();
    batches.sort_by(f64::total_cmp);
    batches[batches.len() / 2]
}

/// CPU time of this thread, s, from /proc/thread-self/stat (utime + stime at 100 ticks/s).
/// On this shared 2-core machine wall time includes time spent descheduled; CPU time does not.
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// CPU time per call of `f`, ns, over at least 2 s of CPU time (1 % tick resolution).
fn cpu_ns(mut f: impl FnMut()) -> Option<f64> {
    let start = thread_cpu_s()?;
    let mut calls = 0u64;
    loop {
        for _ in 0..10_000 {
            f();
        }
        calls += 10_000;
        let used = thread_cpu_s()? - start;
        if used >= 2.0 {
            return Some(used * 1e9 / calls as f64);
        }
    }
}

/// The scalar rate: a 32×32 matrix-vector product written like the runtime's kernels.
fn scalar_rate_gflops() -> f64 {
    let n = 32;
    let a: Vec<f64> = (0..n * n).map(|k| (k as f64).sin()).collect();
    let mut x: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let mut y = vec![0.0; n];
    let ns = time_ns(
        || {
            for (o, row) in y.iter_mut().zip(a.chunks_exact(n)) {
                *o = row.iter().zip(black_box(&x)).map(|(p, q)| p * q).sum();
            }
            x[0] = black_box(y[n - 1]) * 1e-9;
        },
        20_000,
    );
    (2 * n * n) as f64 / ns
}

/// The same case with the online payload estimator (strain channel `strain`, joint rates
/// `rates`, and — as `design synth` makes it for 2DOF — a 17 × 17 table over θ_b2 (pot 2 is
/// measurement 1) and the payload when `theta_table`): the step then also runs the fit and the
/// table's row interpolation every sample.
fn with_estimator(
    name: &'static str,
    c: &Case,
    strain: usize,
    rates: &[usize],
    theta_table: bool,
) -> Case {
    let masses: Vec<f64> = (0..17).map(|k| 0.5 * k as f64 / 16.0).collect();
    let table: Vec<f64> = masses.iter().map(|m| 400.0 * 0.05 / (0.05 + m)).collect();
    let mut e = ctl::testing::payload_estimation(strain, rates, &masses, &table, c.artifact.ts);
    if theta_table {
        e.table_theta = (0..17).map(|k| -2.0 + 0.25 * k as f64).collect();
        e.theta_measurement = 1;
        e.table_omega2 = e
            .table_theta
            .iter()
            .flat_map(|th| table.iter().map(move |w| w * (1.0 + 0.2 * th.cos())))
            .collect();
    }
    let mut artifact = c.artifact.clone();
    artifact.payload_estimator = Some(e);
    Case {
        name,
        artifact,
        ys: c.ys.clone(),
    }
}

fn main() {
    let plain = [
        case(
            "1dof_2modes",
            (6, 1, 4, 1),
            &[(AxisVar::Payload, &[0.0, 0.1, 0.25, 0.5])],
        ),
        case(
            "2dof_3modes",
            (16, 2, 8, 2),
            &[
                (AxisVar::Theta2, &[-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5]),
                (AxisVar::Payload, &[0.0, 0.25, 0.5]),
            ],
        ),
    ];
    // With the estimator: random measurements excite the fit in every sample (its worst case).
    let est = [
        with_estimator("1dof_2modes+est", &plain[0], 2, &[1], false),
        with_estimator("2dof_3modes+est", &plain[1], 5, &[2, 3], true),
    ];
    let [a, b] = plain;
    let [c, d] = est;
    let cases = [a, c, b, d];
    // The benchmark must time the good path: every sample is accepted and the state stays bounded.
    for cs in &cases {
        let mut ctl = Controller::new(&cs.artifact).unwrap();
        let mut u = vec![0.0; ctl.dims().m];
        let r = vec![0.1; ctl.dims().c];
        for k in 0..200_000 {
            ctl.set_payload(0.0004 * (k & 1023) as f64).unwrap();
            ctl.step(&cs.ys[k & 1023], &r, &mut u)
                .expect("bench samples are valid");
        }
        assert!(
            ctl.estimate().iter().all(|x| x.abs() < 1e3),
            "{}: bounded",
            cs.name
        );
        for _ in 0..200_000 {
            ctl.step(&cs.ys[0], &r, &mut u)
                .expect("bench samples are valid");
        }
        assert!(
            ctl.estimate().iter().all(|x| x.abs() < 1e3),
            "{}: bounded",
            cs.name
        );
    }
    let mut crit = Criterion::default().configure_from_args();
    for cs in &cases {
        let mut ctl = Controller::new(&cs.artifact).unwrap();
        let c = ctl.dims().c;
        let m = ctl.dims().m;
        let r = vec![0.1; c];
        let mut u = vec![0.0; m];
        let mut k = 0usize;
        crit.bench_function(&format!("ctl_step/{}/moving", cs.name), |b| {
            b.iter(|| {
                k = (k + 1) & 1023;
                ctl.set_payload(0.0004 * k as f64).unwrap();
                ctl.step(black_box(&cs.ys[k]), black_box(&r), &mut u)
                    .unwrap();
                black_box(&u);
            })
        });
        let y0 = cs.ys[0].clone();
        crit.bench_function(&format!("ctl_step/{}/fixed_point", cs.name), |b| {
            b.iter(|| {
                ctl.step(black_box(&y0), black_box(&r), &mut u).unwrap();
                black_box(&u);
            })
        });
    }
    crit.final_summary();

    let rate = scalar_rate_gflops();
    println!("\nscalar rate (32×32 matvec, same kernel style): {rate:.2} GFLOP/s (wall)");
    let (n32, a32) = (
        32,
        (0..32 * 32).map(|k| (k as f64).sin()).collect::<Vec<f64>>(),
    );
    let (mut x32, mut y32) = (vec![0.01; n32], vec![0.0; n32]);
    let rate_cpu = cpu_ns(|| {
        for (o, row) in y32.iter_mut().zip(a32.chunks_exact(n32)) {
            *o = row.iter().zip(black_box(&x32)).map(|(p, q)| p * q).sum();
        }
        x32[0] = black_box(y32[n32 - 1]) * 1e-9;
    })
    .map(|ns| (2 * n32 * n32) as f64 / ns);
    if let Some(r) = rate_cpu {
        println!("scalar rate (same kernel, thread CPU time): {r:.2} GFLOP/s");
    }
    println!(
        "{:<14} {:>6} {:>6} {:>10} {:>12} {:>10} {:>12} {:>8}",
        "case", "axes", "pack", "flops", "moving ns", "fixed ns", "flop-bound ns", "ratio"
    );
    for cs in &cases {
        let mut ctl = Controller::new(&cs.artifact).unwrap();
        let d = ctl.dims();
        let axes = cs.artifact.axes.len();
        let r = vec![0.1; d.c];
        let mut u = vec![0.0; d.m];
        let mut k = 0usize;
        let moving = time_ns(
            || {
                k = (k + 1) & 1023;
                ctl.set_payload(0.0004 * k as f64).unwrap();
                ctl.step(black_box(&cs.ys[k]), &r, &mut u).unwrap();
            },
            20_000,
        );
        let y0 = cs.ys[0].clone();
        let fixed = time_ns(|| ctl.step(black_box(&y0), &r, &mut u).unwrap(), 20_000);
        let f = flops(d, axes, pack_len(d));
        let bound = f as f64 / rate;
        let mut k2 = 0usize;
        let moving_cpu = cpu_ns(|| {
            k2 = (k2 + 1) & 1023;
            ctl.set_payload(0.0004 * k2 as f64).unwrap();
            ctl.step(black_box(&cs.ys[k2]), &r, &mut u).unwrap();
        });
        if let (Some(t), Some(rc)) = (moving_cpu, rate_cpu) {
            let b = f as f64 / rc;
            println!(
                "{:<14} CPU time: moving {t:.0} ns, flop-bound {b:.0} ns, ratio {:.2}",
                cs.name,
                t / b
            );
        }
        println!(
            "{:<14} {:>6} {:>6} {:>10} {:>12.0} {:>10.0} {:>12.0} {:>8.2}",
            cs.name,
            axes,
            pack_len(d),
            f,
            moving,
            fixed,
            bound,
            moving / bound
        );
    }
    // The estimator's own step, alone, against the plain step it is added to (CPU time; the
    // `+est` rows above include it but differ from the plain rows by more than its cost on a
    // loaded machine).
    for (plain, with) in [(&cases[0], &cases[1]), (&cases[2], &cases[3])] {
        let Some(p) = with.artifact.payload_estimator.as_ref() else {
            continue;
        };
        let mut est = ctl::payload::PayloadEstimator::new(p, with.artifact.ts);
        let mut k = 0usize;
        let alone = cpu_ns(|| {
            k = (k + 1) & 1023;
            black_box(est.step(black_box(&with.ys[k]), None));
        });
        // Vertical mounting: the same with gravity's regressors (cos of each link's absolute
        // angle from the pots, measurements 0..joints).
        let pots: Vec<usize> = (0..plain.artifact.joint_angle_measurement.len()).collect();
        let mut est_g =
            ctl::payload::PayloadEstimator::new(p, with.artifact.ts).with_gravity(&pots);
        let mut kg = 0usize;
        let alone_g = cpu_ns(|| {
            kg = (kg + 1) & 1023;
            black_box(est_g.step(black_box(&with.ys[kg]), None));
        });
        let mut ctl = Controller::new(&plain.artifact).unwrap();
        let d = ctl.dims();
        let (r, mut u) = (vec![0.1; d.c], vec![0.0; d.m]);
        let mut k2 = 0usize;
        let step = cpu_ns(|| {
            k2 = (k2 + 1) & 1023;
            ctl.set_payload(0.0004 * k2 as f64).unwrap();
            ctl.step(black_box(&plain.ys[k2]), &r, &mut u).unwrap();
        });
        if let (Some(a), Some(ag), Some(s)) = (alone, alone_g, step) {
            println!(
                "{:<14} estimator alone: {a:.0} ns CPU (with gravity regressors {ag:.0} ns), plain step moving {s:.0} ns: +{:.0} % (+{:.0} %)",
                with.name,
                100.0 * a / s,
                100.0 * ag / s
            );
        }
    }
}
