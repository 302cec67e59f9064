//! `cargo bench -p design --bench tune`: `design tune` of the shipped 1DOF design
//! (configs/rig1dof-horizontal.toml + configs/design-1dof.toml, default budget and reference),
//! whole, on 2 threads and on 1, beside its baseline in the same process: one candidate judged
//! in full (synthesis and the three scenario runs, never cut). The ratio tune / baseline is how
//! many full candidates the search cost; candidates / ratio is what the cuts and the threads
//! saved. Target: the tuning within 2 minutes on the 2-core machine.

use design::synth::Design;
use design::tune::{Problem, Space, TuneSpec, judge, tune};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

/// CPU time of the process (all threads, user + system), s: with the wall time it tells the
/// threads' overlap from time spent descheduled on a loaded machine.
fn cpu_s() -> f64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes the struct it is given and nothing else.
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

fn main() {
    let (rig, design_file) = (cfg("rig1dof-horizontal.toml"), cfg("design-1dof.toml"));
    let design = Design::load(&design_file).unwrap();
    let spec = TuneSpec::new(&rig, &design_file);
    let problem = Problem::new(
        &rig,
        &design,
        &design::tune::goal_move(&model::load_rig(&rig).unwrap().envelope().rate_max),
        spec.duration,
        spec.seed,
    )
    .unwrap();
    let order: Vec<usize> = (0..problem.scenarios.len()).collect();
    let start = Space::of(&design).unwrap().start();
    assert_eq!(start.len(), 5);
    // Baseline: best of 3 full judgements of the starting design.
    let baseline = (0..3)
        .map(|_| {
            let t = Instant::now();
            let j = judge(&problem, &design, f64::INFINITY, &order).unwrap();
            assert!(j.complete());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    println!("baseline: one candidate in full (synthesis + 3 runs of 4 s): {baseline:.3} s");
    for threads in [2, 1] {
        let mut s = spec.clone();
        s.search.threads = threads;
        let (t, c) = (Instant::now(), cpu_s());
        let tuned = tune(&s).unwrap();
        let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_s() - c);
        let n = tuned.result.candidates.len();
        let cut = tuned
            .result
            .candidates
            .iter()
            .filter(|c| !c.judgement.complete())
            .count();
        println!(
            "tune, {threads} thread(s): {wall:.2} s ({cpu:.2} s CPU) for {n} candidates ({cut} cut short or failed, \
             {} iterations); = {:.1} baseline candidates ({:.2}× fewer than judged); \
             score {:.4} -> {:.4}",
            tuned.result.iterations,
            wall / baseline,
            n as f64 / (wall / baseline),
            tuned.start().judgement.score,
            tuned.best().judgement.score,
        );
    }
}
