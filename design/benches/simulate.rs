//! `cargo bench -p design --bench simulate`: closed-loop simulation speed as a multiple of real
//! time (simulated seconds per wall-clock second) for the default 1DOF and 2DOF rigs and designs,
//! and where the time goes: the plant alone (`SimRig` read + RK4 write), the controller alone
//! (`ctl::Runner::step`), and the whole `design::simulate::simulate` writing CSV to a sink.
//! Then the run writer alone, side by side with the `format!("{v}")` formatting it replaced,
//! on the rows of the same run (and checked to write the same numbers).

use ctl::{Reference, ReferenceContext, Runner};
use design::run::{RunSchema, RunWriter};
use design::simulate::{SimSpec, simulate};
use design::synth::{Design, synth_rig};
use model::SimRig;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

/// Best of `reps` wall times of `f`, s.
fn best(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn case(label: &str, rig_file: &str, design_file: &str, modes: Option<usize>, reference: &str) {
    let design = Design::load(&cfg(design_file)).unwrap();
    let art = synth_rig(&cfg(rig_file), &design).unwrap().artifact;
    let mut rig = model::load_rig(&cfg(rig_file)).unwrap();
    if let Some(n) = modes {
        rig = rig.with_modes(n);
    }
    let duration = 2.0;
    let ts = art.ts;
    let samples = (duration / ts).round() as usize;
    let ctx = ReferenceContext::from_artifact(&art);

    {
        let r = Reference::parse(reference, &ctx).unwrap();
        let mut w = RunWriter::new(Vec::new(), RunSchema::from_artifact(&art)).unwrap();
        simulate(&rig, &art, r, &SimSpec::new(duration, 1), &mut w).unwrap();
        let csv = String::from_utf8(w.into_inner().unwrap()).unwrap();
        writer_vs_std(label, &csv, RunSchema::from_artifact(&art));
    }
    let full = best(3, || {
        let r = Reference::parse(reference, &ctx).unwrap();
        let mut w = RunWriter::new(std::io::sink(), RunSchema::from_artifact(&art)).unwrap();
        simulate(&rig, &art, r, &SimSpec::new(duration, 1), &mut w).unwrap();
    });
    let sim0 = SimRig::new(&rig, 1).unwrap();
    let substeps = (ts / sim0.max_substep()).ceil() as usize;
    let (p, m) = (sim0.measurements().len(), sim0.n_inputs());
    let plant = best(3, || {
        let mut sim = sim0.clone();
        let mut y = vec![0.0; p];
        let u = vec![0.5; m];
        for _ in 0..samples {
            sim.read(&mut y);
            sim.write(&u, ts);
        }
        std::hint::black_box(&y);
    });
    let mut y = vec![0.0; p];
    sim0.clone().read(&mut y);
    let controller = best(3, || {
        let mut runner = Runner::new(&art, Reference::parse(reference, &ctx).unwrap()).unwrap();
        runner.start(&y);
        let mut u = vec![0.0; m];
        for k in 0..samples {
            let _ = runner.step(k as f64 * ts, &y, &mut u);
        }
        std::hint::black_box(&u);
    });
    println!(
        "{label:<34} plant {} modes/link, {substeps:>2} RK4 substeps/sample: simulate {:>7.0}× real time \
         ({:.2} µs/sample; plant {:.2} µs = {:.0} %, controller {:.2} µs = {:.0} %, rest (CSV, reference) {:.2} µs)",
        rig.fidelity.modes_per_link,
        duration / full,
        full / samples as f64 * 1e6,
        plant / samples as f64 * 1e6,
        100.0 * plant / full,
        controller / samples as f64 * 1e6,
        100.0 * controller / full,
        (full - plant - controller).max(0.0) / samples as f64 * 1e6,
    );
}

/// Every row of `csv` (a run file) written again, once through `RunWriter` and once with the
/// standard `{}` formatting it used before; µs per row of each, the outputs asserted equal.
fn writer_vs_std(label: &str, csv: &str, schema: RunSchema) {
    let lines: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    let (nj, ny, nu, nx, nc, ns) = (
        schema.joints.len(),
        schema.measurements.len(),
        schema.inputs.len(),
        schema.states.len(),
        schema.controlled.len(),
        schema.sched.len(),
    );
    let write_all = |out: &mut Vec<u8>| {
        let mut w = RunWriter::new(std::mem::take(out), schema.clone()).unwrap();
        for v in &lines {
            let mut k = 1;
            let mut take = |n: usize| {
                let s = &v[k..k + n];
                k += n;
                s
            };
            let (refs, y, u, xhat, yc, sched) =
                (take(nj), take(ny), take(nu), take(nx), take(nc), take(ns));
            w.write_row(&design::run::RunRow {
                t: v[0],
                refs,
                unshaped: &[],
                y,
                u,
                xhat,
                yc,
                truth: &[],
                sched,
                fault: v[k] as u32,
                payload_est: v[k + 1],
                payload_conf: v[k + 2],
            })
            .unwrap();
        }
        *out = w.into_inner().unwrap();
    };
    let std_all = |out: &mut Vec<u8>| {
        use std::fmt::Write as _;
        out.clear();
        out.extend_from_slice(schema.header().as_bytes());
        out.push(b'\n');
        let mut line = String::new();
        for v in &lines {
            line.clear();
            let n = v.len();
            for (i, x) in v.iter().enumerate() {
                let sep = if i == 0 { "" } else { "," };
                if i == n - 3 {
                    let _ = write!(line, "{sep}{}", *x as u32);
                } else {
                    let _ = write!(line, "{sep}{x}");
                }
            }
            line.push('\n');
            out.extend_from_slice(line.as_bytes());
        }
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    write_all(&mut a);
    std_all(&mut b);
    // The same numbers (the digits may differ at exact ties, see ctl::run::float).
    let read = |x: &[u8]| {
        design::run::Run::parse(std::str::from_utf8(x).unwrap(), label)
            .unwrap()
            .data
    };
    assert!(
        read(&a) == read(&b),
        "{label}: RunWriter and the std formatting differ"
    );
    let fast = best(5, || write_all(&mut a));
    let slow = best(5, || std_all(&mut b));
    let rows = lines.len() as f64;
    println!(
        "{label:<34} run writer {:.2} µs/row vs std `{{}}` formatting {:.2} µs/row ({:.1}× faster), {} columns",
        fast / rows * 1e6,
        slow / rows * 1e6,
        slow / fast,
        lines[0].len()
    );
}

fn main() {
    case(
        "1DOF horizontal, design-1dof",
        "rig1dof-horizontal.toml",
        "design-1dof.toml",
        None,
        "step:0.5@0.5",
    );
    case(
        "1DOF horizontal, 3-mode plant",
        "rig1dof-horizontal.toml",
        "design-1dof.toml",
        Some(3),
        "step:0.5@0.5",
    );
    case(
        "2DOF horizontal, design-2dof",
        "rig2dof-horizontal.toml",
        "design-2dof.toml",
        None,
        "step:0.5@0.5|step:0.5@0.5",
    );
    case(
        "2DOF horizontal, 3-mode plant",
        "rig2dof-horizontal.toml",
        "design-2dof.toml",
        Some(3),
        "step:0.5@0.5|step:0.5@0.5",
    );
}
