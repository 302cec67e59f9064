//! The real control law: [`ctl::Runner`] (reference, shaper, controller step), the very code
//! that `design simulate` runs, behind the loop's [`Law`] with the telemetry and the operator
//! commands around it.

use super::ports::Law;
use crate::telemetry::{Command, CommandKind, Event, MAX_J, MAX_S, MAX_X, Sample};
use ctl::{Controller, Fault, Reference, Runner};

/// `ctl::Runner` behind the loop's [`Law`].
#[derive(Debug, Clone)]
pub struct CtlLaw {
    runner: Runner,
    last_fault: Option<Fault>,
}

impl CtlLaw {
    /// Builds the law; allocates everything here.
    pub fn new(a: &ctl::Artifact, reference: Reference) -> Result<Self, ctl::CtlError> {
        let runner = Runner::new(a, reference)?;
        Ok(CtlLaw {
            runner,
            last_fault: None,
        })
    }

    /// Replaces the guards' parameters (see [`Runner::set_guards`]); before the loop starts.
    pub fn set_guards(&mut self, g: &ctl::GuardLimits) -> Result<(), ctl::CtlError> {
        self.runner.set_guards(g)
    }

    /// Chooses the feedforward (see [`Runner::set_feedforward`]); before the loop starts.
    pub fn set_feedforward(&mut self, f: ctl::Feedforward) -> Result<(), ctl::CtlError> {
        self.runner.set_feedforward(f)
    }

    pub fn controller(&self) -> &Controller {
        self.runner.controller()
    }

    /// The shaped reference of the latest step.
    pub fn reference(&self) -> &[f64] {
        self.runner.reference()
    }
}

impl Law for CtlLaw {
    fn step(&mut self, t: f64, y: &[f64], u: &mut [f64]) -> Result<(), u32> {
        self.runner.step(t, y, u).map_err(|f| {
            self.last_fault = Some(f);
            f.bit()
        })
    }

    fn start(&mut self, y: &[f64]) {
        self.runner.start(y);
    }

    fn command(&mut self, c: &Command) -> Result<(), &'static str> {
        match c.kind() {
            Some(CommandKind::Reference) => {
                let n = self.runner.reference().len().min(MAX_J);
                self.runner
                    .set_target(&c.args[..n])
                    .map_err(|_| "reference: not finite")
            }
            Some(CommandKind::PayloadOverride) => self
                .runner
                .controller_mut()
                .set_payload(c.args[0])
                .map_err(|_| "payload override: not finite"),
            Some(CommandKind::PayloadRelease) => {
                // Back to the online estimator (rate-limited from the fixed value).
                self.runner.controller_mut().release_payload();
                Ok(())
            }
            _ => Err("not a controller command"),
        }
    }

    fn fill(&self, s: &mut Sample) {
        let r = self.runner.reference();
        let ctl = self.runner.controller();
        let nj = r.len().min(MAX_J);
        s.n_j = nj as u8;
        s.reference[..nj].copy_from_slice(&r[..nj]);
        let x = ctl.estimate();
        let nx = x.len().min(MAX_X);
        s.n_x = nx as u8;
        s.x_hat[..nx].copy_from_slice(&x[..nx]);
        let yc = ctl.controlled();
        let nc = yc.len().min(2 * MAX_J);
        s.y_c[..nc].copy_from_slice(&yc[..nc]);
        let sp = ctl.scheduling_point();
        let ns = sp.len().min(MAX_S);
        s.n_s = ns as u8;
        s.sched[..ns].copy_from_slice(&sp[..ns]);
        s.payload_est = ctl.payload_estimate();
        s.payload_conf = ctl.payload_confidence();
    }

    fn fault_reason(&self, e: &mut Event) {
        match self.last_fault {
            Some(f) => e.set_reason_fmt(format_args!("{f}")),
            None => e.set_reason("controller fault"),
        }
    }
}
