//! Shared by the eval_* and plot_* tests (included with `#[path]`): synthetic runs with
//! analytic responses, written through `RunWriter`.
#![allow(dead_code)]

use ctl::Signal;
use design::run::{RunRow, RunSchema, RunWriter};

pub fn sig(n: &str, u: &str) -> Signal {
    Signal {
        name: n.into(),
        unit: u.into(),
    }
}

/// One joint, a pot, a strain gauge, one input, two states, tip angle and rate, payload axis.
pub fn schema_1dof() -> RunSchema {
    RunSchema {
        joints: vec!["theta1".into()],
        measurements: vec![sig("pot1", "rad"), sig("tacho1", "rad/s"), sig("sg1", "1")],
        inputs: vec![sig("motor1", "V")],
        states: vec![sig("theta_b1", "rad"), sig("q1", "1")],
        controlled: vec![sig("tip1", "rad"), sig("tipv1", "rad/s")],
        sched: vec![sig("payload", "kg")],
        unshaped: vec![],
        truth: vec![],
    }
}

/// Unit step response of ω²/(s² + 2ζωs + ω²).
pub fn second_order(t: f64, zeta: f64, omega: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let phi = zeta.acos();
    1.0 - (-zeta * omega * t).exp() / (1.0 - zeta * zeta).sqrt() * (wd * t + phi).sin()
}

/// A 1DOF run of `n` samples at `dt`: reference `amp` from t = 0, tip = amp·second_order,
/// strain = `strain_amp`·e^{−t}·sin(20 t) + `strain_bias`, u = 5·e^{−t}·cos(3t).
pub struct Synth {
    pub n: usize,
    pub dt: f64,
    pub amp: f64,
    pub zeta: f64,
    pub omega: f64,
    pub strain_amp: f64,
    pub strain_bias: f64,
}

impl Default for Synth {
    fn default() -> Self {
        Synth {
            n: 3000,
            dt: 1e-3,
            amp: 0.5,
            zeta: 0.5,
            omega: 10.0,
            strain_amp: 1e-4,
            strain_bias: 0.0,
        }
    }
}

impl Synth {
    pub fn u(&self, t: f64) -> f64 {
        5.0 * (-t).exp() * (3.0 * t).cos()
    }
    pub fn tip(&self, t: f64) -> f64 {
        self.amp * second_order(t, self.zeta, self.omega)
    }
    pub fn strain(&self, t: f64) -> f64 {
        self.strain_amp * (-t).exp() * (20.0 * t).sin() + self.strain_bias
    }
    pub fn csv(&self) -> String {
        csv_with(
            self.n,
            self.dt,
            self.amp,
            |t| self.tip(t),
            |t| self.strain(t),
            |t| self.u(t),
        )
    }
}

/// A 1DOF run (schema [`schema_1dof`]) with the reference `amp` from t = 0 and the given tip
/// angle, strain and input; the pot reads 0.98·tip.
pub fn csv_with(
    n: usize,
    dt: f64,
    amp: f64,
    tip: impl Fn(f64) -> f64,
    strain: impl Fn(f64) -> f64,
    u: impl Fn(f64) -> f64,
) -> String {
    let mut w = RunWriter::new(Vec::new(), schema_1dof()).unwrap();
    for k in 0..n {
        let t = k as f64 * dt;
        let y = tip(t);
        w.write_row(&RunRow {
            t,
            refs: &[amp],
            unshaped: &[],
            y: &[0.98 * y, 0.0, strain(t)],
            u: &[u(t)],
            xhat: &[y, 0.1 * y],
            yc: &[y, 0.0],
            truth: &[],
            sched: &[0.2],
            fault: 0,
            payload_est: 0.2,
            payload_conf: 1.0,
        })
        .unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

/// A fresh directory under the test target dir.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
