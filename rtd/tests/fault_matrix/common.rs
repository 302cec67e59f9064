//! What the matrix cases share: the recording, fault-injecting backend over the simulated rig,
//! a controller for it, the in-process daemon run, and isolation of a case in a child process.

use crate::loop_common::{Log, Op, RecTel, new_log};
use rtd::daemon::{self, RtOptions, RunSummary};
use rtd::io::sim::SimBackend;
use rtd::io::{Backend, IoFault};
use rtd::telemetry::{Event, EventKind};
use std::path::{Path, PathBuf};

/// The 1DOF rig's file: 4 measurements (pot, tacho, two strain gauges), 1 output.
/// The `name` of [`rig_file`]: what its latch and lock are keyed by (tests keep them apart
/// with state and lock directories of their own).
pub const RIG_NAME: &str = "rig1dof-horizontal";

pub fn rig_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/rig1dof-horizontal.toml")
}

/// Changes this cycle's measurements (cycle, y).
pub type Corrupt = Box<dyn FnMut(u64, &mut [f64]) + Send>;

/// An I/O fault injected from a cycle on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IoAt {
    Read(u64),
    Write(u64),
    /// From this cycle every call fails with `Vanished`, the safe output included.
    Vanish(u64),
}

/// The simulated rig behind a recorder of every output and an injector of sensor and I/O
/// faults.
pub struct Rec {
    pub inner: SimBackend,
    pub log: Log,
    pub cycle: u64,
    pub corrupt: Option<Corrupt>,
    pub io: Option<IoAt>,
}

impl Rec {
    pub fn new(log: Log) -> Self {
        let inner = SimBackend::open(&rig_file(), 7, 1e-3).expect("rig");
        Rec {
            inner,
            log,
            cycle: 0,
            corrupt: None,
            io: None,
        }
    }

    fn vanished(&self) -> bool {
        matches!(self.io, Some(IoAt::Vanish(k)) if self.cycle >= k)
    }
}

impl Backend for Rec {
    fn n_measurements(&self) -> usize {
        self.inner.n_measurements()
    }
    fn n_outputs(&self) -> usize {
        self.inner.n_outputs()
    }
    fn read(&mut self, y: &mut [f64]) -> Result<(), IoFault> {
        self.log.lock().unwrap().push(Op::Read);
        if self.vanished() {
            return Err(IoFault::Vanished);
        }
        if self.io == Some(IoAt::Read(self.cycle)) {
            return Err(IoFault::Read);
        }
        self.inner.read(y)?;
        if let Some(f) = &mut self.corrupt {
            f(self.cycle, y);
        }
        Ok(())
    }
    fn write(&mut self, u: &[f64]) -> Result<(), IoFault> {
        if self.vanished() {
            return Err(IoFault::Vanished);
        }
        if self.io == Some(IoAt::Write(self.cycle)) {
            return Err(IoFault::Write);
        }
        self.log.lock().unwrap().push(Op::Write(u.to_vec()));
        self.cycle += 1;
        self.inner.write(u)
    }
    fn write_safe(&mut self) -> Result<(), IoFault> {
        self.log.lock().unwrap().push(Op::WriteSafe);
        if self.vanished() {
            return Err(IoFault::Vanished);
        }
        self.inner.write_safe()
    }
}

/// A controller for the 1DOF rig: u = u0 − k·(x̂₀ + x̂₁) (pot and tacho) with x̂ following the
/// measurements
/// (k_est = ½·I), no reference feed-forward; wide measurement ranges, joint range ±π.
pub fn artifact(u0: f64, k: f64) -> ctl::Artifact {
    let b = ctl::testing::ArtifactBuilder::new(4, 1, 4, 1)
        .ts(1e-3)
        .integral(false)
        .point(move |_, p| {
            p.u0 = vec![u0];
            p.k_c = ctl::Mat::from_rows(&[&[k, k, 0.0, 0.0]]);
            p.k_est = ctl::Mat::scaled_identity(4, 0.5);
        });
    let mut l = b.default_limits();
    l.y_min = vec![-1e4; 4];
    l.y_max = vec![1e4; 4];
    b.limits(l).build()
}

/// [`artifact`] as `rtd` runs it on [`rig_file`]: bound to that rig, its limits narrowed into
/// the rig's envelope (for runs of the binary; in-process runs skip the verification of step 1).
pub fn bound_artifact(u0: f64, k: f64) -> ctl::Artifact {
    let mut a = artifact(u0, k);
    ctl::testing::fit_to_rig(&mut a, &model::load_rig(&rig_file()).unwrap());
    ctl::testing::declare_true_rho(&mut a);
    a
}

/// A drive below the 1DOF rig's breakaway (stiction 0.15 N·m at 3.6 N·m/V): the arm creeps at
/// ~0.015 rad/s, so that a constant-drive controller in a run of a few seconds stays within the
/// following-error bound of its held reference (the guards are tested in `guards.rs`).
pub const CREEP_V: f64 = 0.05;

/// The real controller step (`ctl::Runner`, as `design simulate` runs it) holding its start,
/// with the default guards.
pub fn law(a: &ctl::Artifact) -> rtd::looping::CtlLaw {
    let ctx = ctl::ReferenceContext::from_artifact(a);
    rtd::looping::CtlLaw::new(a, ctl::Reference::parse("hold", &ctx).unwrap()).unwrap()
}

/// [`law`] without the following-error and divergence guards: for a constant drive that is
/// meant to reach something else first (the joint limit), which they would trip before.
pub fn law_unguarded(a: &ctl::Artifact) -> rtd::looping::CtlLaw {
    let mut l = law(a);
    let mut g = ctl::GuardLimits::defaults_for(a);
    g.following_error_max.fill(f64::INFINITY);
    g.divergence_time = f64::INFINITY;
    l.set_guards(&g).unwrap();
    l
}

/// Options of an in-process run: as fast as the machine goes (controller time still advances a
/// period per cycle), no overrun policy, stop after `cycles`.
pub fn fast(cycles: u64) -> RtOptions {
    RtOptions {
        duration: Some(cycles as f64 * 1e-3),
        fast: true,
        allow_non_rt: true,
        overrun: rtd::looping::OverrunPolicy {
            max_consecutive: 0,
            max_per_second: 0,
        },
        ..RtOptions::default()
    }
}

/// Runs the daemon in-process (steps 2–10, supervisor included) on `rec` with `a`'s controller.
pub fn run(a: &ctl::Artifact, rec: Rec, opts: &RtOptions) -> (RunSummary, RecTel) {
    run_law(a, law(a), rec, opts)
}

/// [`run`] with a given law (built from `a`).
pub fn run_law(
    a: &ctl::Artifact,
    law: rtd::looping::CtlLaw,
    rec: Rec,
    opts: &RtOptions,
) -> (RunSummary, RecTel) {
    let tel = RecTel::default();
    let s = daemon::run_with_port(
        a,
        law,
        rec,
        None,
        "sim+rec".into(),
        Vec::new(),
        opts,
        (),
        Some(Box::new(tel.clone())),
    )
    .expect("run");
    (s, tel)
}

/// A fresh recorder and its log.
pub fn rec() -> (Rec, Log) {
    let log = new_log();
    (Rec::new(log.clone()), log)
}

/// The single fault event of a run, with its reason.
pub fn fault_event(tel: &RecTel) -> (Event, String) {
    let ev = tel.events_of(EventKind::Fault);
    assert_eq!(ev.len(), 1, "exactly one fault event: {ev:?}");
    let r = ev[0].reason_str().into_owned();
    (ev[0], r)
}

/// The run wrote the safe output last, and had been driving the actuator (a non-zero output)
/// before, so the safe output is a visible change.
pub fn assert_ends_safe(log: &Log) {
    let ops = log.lock().unwrap().clone();
    let last = ops
        .iter()
        .rposition(|o| !matches!(o, Op::Read))
        .expect("an output");
    assert_eq!(ops[last], Op::WriteSafe, "last output: {:?}", ops[last]);
    let drove = ops[..last]
        .iter()
        .any(|o| matches!(o, Op::Write(u) if u.iter().any(|v| v.abs() > 1e-3)));
    assert!(
        drove,
        "the actuator was never driven before the safe output"
    );
}

/// The final sample shows the end state and a zero output.
pub fn assert_final_sample(tel: &RecTel, state: rtd::state::State) {
    let s = tel.samples.lock().unwrap();
    let last = s.last().expect("samples");
    assert_eq!(last.state, state as u8);
    assert!(last.u[..last.n_u as usize].iter().all(|&u| u == 0.0));
}

const CHILD: &str = "FAULT_MATRIX_CHILD";

/// In the child: `true`, run the case. In the parent: re-runs this test binary for case `name`
/// alone (a signal reaches the whole process; the other cases must not see it), asserts it
/// passed and returns `false`.
pub fn isolated(name: &str) -> bool {
    if std::env::var(CHILD).as_deref() == Ok(name) {
        return true;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, name)
        .output()
        .expect("spawn the child case");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "child case {name} failed:\n{text}");
    assert!(
        text.contains("1 passed"),
        "child did not run {name}:\n{text}"
    );
    false
}
