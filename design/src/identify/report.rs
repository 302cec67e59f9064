//! What a fit reports: the estimates with their intervals, the modal frequencies that follow
//! (with intervals by the delta method), the residual per channel, and the problems.

use super::{Derived, Fit, IdentifyError, Param, rig_at};
use model::Rig;
use nalgebra::DMatrix;

/// The clamped-free modal frequencies of every link (Hz) of `rig` at its payload.
fn link_hz(rig: &Rig) -> Result<Vec<(String, f64)>, IdentifyError> {
    let nj = rig.n_joints();
    let r = model::modes::mode_report(rig, &vec![0.0; nj], rig.payload, 10)?;
    Ok(r.links
        .iter()
        .enumerate()
        .flat_map(|(l, f)| {
            f.modal_hz
                .iter()
                .enumerate()
                .map(move |(i, &hz)| (format!("links[{l}].mode[{i}] Hz"), hz))
        })
        .collect())
}

/// The modal frequencies at the start and at θ, their 95 % half widths from the covariance
/// `cov` of θ by the delta method (gradient by forward differences).
pub fn modal_frequencies(
    start: &Rig,
    params: &[Param],
    theta: &[f64],
    cov: &DMatrix<f64>,
) -> Result<Vec<Derived>, IdentifyError> {
    let f0 = link_hz(start)?;
    let f = link_hz(&rig_at(start, params, theta))?;
    let p = params.len();
    let mut grad = DMatrix::zeros(f.len(), p);
    for i in 0..p {
        let mut t = theta.to_vec();
        let h = if params[i].logarithmic() { 1e-6 } else { 1e-4 };
        t[i] += h;
        let fi = link_hz(&rig_at(start, params, &t))?;
        for (k, ((_, a), (_, b))) in fi.iter().zip(&f).enumerate() {
            grad[(k, i)] = (a - b) / h;
        }
    }
    Ok(f.iter()
        .zip(&f0)
        .enumerate()
        .map(|(k, ((name, v), (_, s)))| {
            // Σ g_i g_j C_ij over the terms that count: a parameter the frequency does not
            // depend on adds nothing, even when its variance is unbounded.
            let mut var = 0.0;
            for i in 0..p {
                for j in 0..p {
                    let gg = grad[(k, i)] * grad[(k, j)];
                    if gg != 0.0 {
                        var += gg * cov[(i, j)];
                    }
                }
            }
            Derived {
                name: name.clone(),
                start: *s,
                value: *v,
                half_width: 1.96 * var.max(0.0).sqrt(),
            }
        })
        .collect())
}

impl Fit {
    /// The human report.
    pub fn report(&self) -> String {
        let mut s = format!(
            "fit: {} parameters, {} iterations, weighted cost {:.4e} → {:.4e}, s² = {:.3} \
             (1 = down to the sensor noise)\n\n",
            self.params.len(),
            self.iterations,
            self.cost[0],
            self.cost[1],
            self.s2
        );
        s += &format!(
            "{:<40} {:>12} {:>12} {:>10} {:>26}\n",
            "parameter", "catalogue", "fitted", "change", "95 % interval"
        );
        for e in &self.estimates {
            let change = if e.relative {
                format!("{:+.2} %", 100.0 * (e.value / e.start - 1.0))
            } else {
                format!("{:+.3}", e.value - e.start)
            };
            let unit = if e.relative { "%" } else { "" };
            s += &format!(
                "{:<40} {:>12.5e} {:>12.5e} {:>10} ±{:>9.3}{unit:<2} [{:.4e}, {:.4e}]\n",
                e.name, e.start, e.value, change, e.half_width, e.ci95[0], e.ci95[1]
            );
        }
        s += "\nmodal frequencies (clamped-free, at the fitted payload):\n";
        for d in &self.derived {
            s += &format!(
                "{:<40} {:>12.4} {:>12.4} {:>+9.2} % ±{:.4} Hz\n",
                d.name,
                d.start,
                d.value,
                100.0 * (d.value / d.start - 1.0),
                d.half_width
            );
        }
        s += "\nresidual per channel:\n";
        for c in &self.channels {
            s += &format!(
                "{:<24} {:<10} rms {:>10.4e} = {:>6.2} σ   fit {:>7.2} %\n",
                c.run, c.channel, c.rms, c.rms_sigma, c.fit_pct
            );
        }
        if self.untrusted.is_empty() {
            s += "\ntrusted: every parameter determined within its bound\n";
        } else {
            s += "\nNOT TRUSTED:\n";
            for u in &self.untrusted {
                s += &format!("- {u}\n");
            }
        }
        s
    }

    /// The machine-readable report.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "estimates": self.estimates,
            "modal_hz": self.derived,
            "channels": self.channels,
            "s2": self.s2,
            "cost": self.cost,
            "iterations": self.iterations,
            "trusted": self.untrusted.is_empty(),
            "problems": self.untrusted,
        })
    }
}

/// `run` with its measurement columns replaced by what `rig` predicts for its inputs: the other
/// half of the validation overlay.
pub fn predicted_run(
    run: &crate::run::Run,
    rig: &Rig,
    e: &super::Experiment,
) -> Result<crate::run::Run, IdentifyError> {
    let h = super::predict::substep(rig)?;
    let y = super::predict(rig, e, h)?;
    let mut out = run.clone();
    for (s, yc) in model::sensors::measurement_signals(rig).iter().zip(y) {
        if let Some(c) = out.columns.iter().position(|c| c.name == s.name) {
            out.data[c] = yc;
        }
    }
    out.path = format!("{} (fitted model)", run.path);
    Ok(out)
}
