//! What the model says a run should have measured: the logged inputs u (what the controller
//! wrote to the DAC) drive `model`'s nonlinear plant ([`model::SimRig`], the same simulation as
//! `design simulate` and `rtd --sim`) from the run's initial joint angles, and its noiseless
//! measurements C_m·x + offset are compared with the logged ones (output error).
//!
//! Driving the plant by the logged u, not by the controller, makes the fit that of the plant
//! alone (the controller's gains do not enter, so a controller designed on a wrong model does
//! not bias it) and exact on the simulated rig: with the true parameters the residual is the
//! sensor noise. The integrator and its substep are fixed for all candidates, so that the cost
//! is a smooth function of the parameters (the rule's substep count would jump with them).

use super::IdentifyError;
use model::Rig;
use model::sim::Integrator;

/// A run prepared for the fit: inputs per sample and measurements per channel.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// The run file (for messages).
    pub path: String,
    /// Sampling period, s.
    pub ts: f64,
    /// u[k][j]: the input of joint j at sample k, V.
    pub u: Vec<Vec<f64>>,
    /// y[c][k]: measurement c (the rig's order: pots, tachos, gauges) at sample k.
    pub y: Vec<Vec<f64>>,
    /// The joint angles it starts from (the pots' mean over the first samples), rad.
    pub theta0: Vec<f64>,
}

/// Samples over which the starting joint angles are averaged (the run starts at rest).
const REST_SAMPLES: usize = 50;

impl Experiment {
    /// The inputs and measurements of `run`, by the rig's signal names (`u_u1`, `pot1`, …).
    pub fn from_run(run: &crate::run::Run, rig: &Rig) -> Result<Experiment, IdentifyError> {
        let col = |name: &str| -> Result<&[f64], IdentifyError> {
            run.column(name).ok_or_else(|| IdentifyError::RunData {
                path: run.path.clone(),
                message: format!("no column {name:?} (a run of another rig?)"),
            })
        };
        let t = run.time();
        if t.len() < 2 * REST_SAMPLES {
            return Err(IdentifyError::RunData {
                path: run.path.clone(),
                message: format!("{} samples: too short to fit", t.len()),
            });
        }
        let ts = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        if !(ts.is_finite() && ts > 0.0) {
            return Err(IdentifyError::RunData {
                path: run.path.clone(),
                message: "its time column does not increase".into(),
            });
        }
        let inputs: Vec<&[f64]> = model::sensors::input_signals(rig)
            .iter()
            .map(|s| col(&format!("u_{}", s.name)))
            .collect::<Result<_, _>>()?;
        let y: Vec<Vec<f64>> = model::sensors::measurement_signals(rig)
            .iter()
            .map(|s| col(&s.name).map(<[f64]>::to_vec))
            .collect::<Result<_, _>>()?;
        let u = (0..t.len())
            .map(|k| inputs.iter().map(|c| c[k]).collect())
            .collect();
        let nj = rig.n_joints();
        let theta0 = (0..nj)
            .map(|j| y[j][..REST_SAMPLES].iter().sum::<f64>() / REST_SAMPLES as f64)
            .collect();
        if let Some((c, k)) = y
            .iter()
            .enumerate()
            .find_map(|(c, v)| v.iter().position(|x| !x.is_finite()).map(|k| (c, k)))
        {
            return Err(IdentifyError::RunData {
                path: run.path.clone(),
                message: format!("measurement {c} is not finite at sample {k}"),
            });
        }
        Ok(Experiment {
            path: run.path.clone(),
            ts,
            u,
            y,
            theta0,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.u.len()
    }

    /// Whether it has no samples.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }
}

/// The fixed substep of every prediction of `rig`'s neighbourhood: 70 % of the exponential
/// integrator's rule at the starting parameters (the fit moves the stiffest mode by a few per
/// cent; the margin keeps it resolved).
pub fn substep(rig: &Rig) -> Result<f64, IdentifyError> {
    let mut sim = model::SimRig::new(rig, 0)?;
    sim.set_integrator(Integrator::Exponential);
    Ok(0.7 * sim.max_substep())
}

/// The noiseless measurements y[c][k] of `rig` driven by the experiment's inputs from its
/// starting angles, integrated by the exponential RK4 at substeps of at most `h` s.
pub fn predict(rig: &Rig, e: &Experiment, h: f64) -> Result<Vec<Vec<f64>>, IdentifyError> {
    predict_from(rig, e, h, &e.theta0)
}

/// [`predict`] from the joint angles `theta0` (the fit estimates them too: the pots' mean over
/// the rest before the excitation is off by σ/√n, which over a long run weighs more than the
/// effect of a per cent of some parameters).
pub fn predict_from(
    rig: &Rig,
    e: &Experiment,
    h: f64,
    theta0: &[f64],
) -> Result<Vec<Vec<f64>>, IdentifyError> {
    let mut sim = model::SimRig::new(rig, 0)?;
    sim.set_integrator(Integrator::Exponential);
    sim.set_max_substep(h);
    let mut x0 = sim.state().to_vec();
    x0[..theta0.len()].copy_from_slice(theta0);
    sim.set_initial(&x0);
    let c = model::sensors::c_m(rig, sim.arm());
    let offset = model::sensors::measurement_offsets(rig);
    let (ny, ns) = (c.nrows(), c.ncols());
    let mut y = vec![Vec::with_capacity(e.len()); ny];
    for u in &e.u {
        let x = sim.state();
        for (i, yi) in y.iter_mut().enumerate() {
            let v: f64 = (0..ns).map(|s| c[(i, s)] * x[s]).sum();
            yi.push(v + offset[i]);
        }
        sim.write(u, e.ts);
        if !sim.state().iter().all(|v| v.is_finite()) {
            return Err(IdentifyError::Diverged);
        }
    }
    Ok(y)
}
