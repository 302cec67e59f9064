//! How a run feeds its reference forward, and what a planned move must fit before it runs.
//!
//! - [`Feedforward::Static`]: the equilibrium map alone (x_ref = x0 + n_x·(r − r0)); the
//!   feedback and the integrator do the rest (the law of format version 4).
//! - [`Feedforward::Model`]: the planned reference's derivatives through the model's inverse
//!   ([`crate::verify::feedforward`]): on the design model the tips follow the plan exactly.
//! - [`Feedforward::Zv`], [`Feedforward::Zvd`]: the static map on a reference convolved with a
//!   zero-vibration (ZV, two impulses) or ZV-and-derivative (ZVD, three) input shaper per
//!   lightly damped mode of the closed loop, the classic alternative that needs no model inverse
//!   but delays the move by half (ZV) or one (ZVD) period of each mode.

use std::f64::consts::PI;
use std::str::FromStr;

use crate::Controller;
use crate::error::CtlError;

/// The feedforward a [`crate::Runner`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feedforward {
    Static,
    Model,
    Zv,
    Zvd,
}

impl Feedforward {
    pub const ALL: [Feedforward; 4] = [
        Feedforward::Static,
        Feedforward::Model,
        Feedforward::Zv,
        Feedforward::Zvd,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Feedforward::Static => "static",
            Feedforward::Model => "model",
            Feedforward::Zv => "zv",
            Feedforward::Zvd => "zvd",
        }
    }
}

impl std::fmt::Display for Feedforward {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Feedforward {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Feedforward::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown feedforward {:?} (expected static, model, zv or zvd)",
                    model::files::cut(s, model::files::QUOTE_CHARS)
                )
            })
    }
}

/// Modes an input shaper cancels: complex closed-loop poles with ζ below this.
pub const SHAPED_DAMPING_MAX: f64 = 0.2;
/// At most this many modes (the lowest) are shaped: 4 impulses for ZV, 9 for ZVD.
pub const SHAPED_MODES_MAX: usize = 2;

/// A lightly damped mode: natural frequency ω_n (rad/s) and damping ratio ζ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub omega: f64,
    pub zeta: f64,
}

/// The lightly damped modes of the state-feedback loop a_d − b_d·k_c at the controller's
/// current scheduling point, lowest first (at most [`SHAPED_MODES_MAX`]).
pub fn closed_loop_modes(ctl: &Controller) -> Vec<Mode> {
    let d = ctl.dims();
    let (Some(a), Some(b), Some(k)) = (ctl.current("a_d"), ctl.current("b_d"), ctl.current("k_c"))
    else {
        return Vec::new();
    };
    let a = nalgebra::DMatrix::from_row_slice(d.n, d.n, a);
    let b = nalgebra::DMatrix::from_row_slice(d.n, d.m, b);
    let k = nalgebra::DMatrix::from_row_slice(d.m, d.n, k);
    let Some(eig) = crate::verify::closed_loop::eigenvalues(&(a - b * k)) else {
        return Vec::new();
    };
    let nyquist = PI / ctl.ts();
    let mut modes: Vec<Mode> = eig
        .iter()
        .filter(|z| z.im > 0.0 && z.norm() > 0.0)
        .map(|z| {
            let s = z.ln() / ctl.ts();
            Mode {
                omega: s.norm(),
                zeta: -s.re / s.norm(),
            }
        })
        .filter(|m| m.zeta < SHAPED_DAMPING_MAX && m.omega < 0.5 * nyquist)
        .collect();
    modes.sort_by(|x, y| x.omega.total_cmp(&y.omega));
    modes.truncate(SHAPED_MODES_MAX);
    modes
}

/// Impulses (delay s, amplitude) whose convolution with a reference cancels `modes`: ZV
/// (A = 1/(1+K), K/(1+K) at 0, T_d/2) or ZVD (1, 2K, K² over (1+K)² at 0, T_d/2, T_d) per
/// mode, K = exp(−ζπ/√(1−ζ²)), T_d = 2π/ω_d; several modes convolved. Amplitudes sum to 1.
pub fn shaper_impulses(modes: &[Mode], zvd: bool) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 1.0)];
    for m in modes {
        let wd = m.omega * (1.0 - m.zeta * m.zeta).sqrt();
        let k = (-m.zeta * PI / (1.0 - m.zeta * m.zeta).sqrt()).exp();
        let half = PI / wd;
        let one: Vec<(f64, f64)> = if zvd {
            let s = (1.0 + k) * (1.0 + k);
            vec![(0.0, 1.0 / s), (half, 2.0 * k / s), (2.0 * half, k * k / s)]
        } else {
            vec![(0.0, 1.0 / (1.0 + k)), (half, k / (1.0 + k))]
        };
        out = out
            .iter()
            .flat_map(|&(t, a)| one.iter().map(move |&(t1, a1)| (t + t1, a * a1)))
            .collect();
    }
    out
}

/// Whether `pt` is a corner of the schedule's cell that contains the joint angles `pos` (every
/// payload counts): the linearisation the runtime uses there.
fn brackets(a: &crate::Artifact, pt: &crate::GridPoint, pos: &[f64]) -> bool {
    a.axes.iter().zip(&pt.at).all(|(ax, &at)| {
        let Some(j) = crate::validate::axis_joint(ax.var) else {
            return true;
        };
        let s = pos.get(j).copied().unwrap_or(0.0);
        let g = &ax.grid;
        let i = g.partition_point(|&x| x <= s).clamp(1, g.len().max(1)) - 1;
        let hi = g.get(i + 1).copied().unwrap_or(g[i]);
        at == g[i] || at == hi
    })
}

/// The largest share of the input range a planned move's feedforward may use: the feedback
/// keeps the rest to correct the model's errors without saturating.
pub const PLAN_INPUT_SHARE: f64 = 0.8;

/// Samples per planned move at which [`check_planned_input`] evaluates the feedforward.
const PLAN_CHECK_SAMPLES: usize = 400;

/// Whether the input that the model needs along the planned moves of `r` stays within
/// [`PLAN_INPUT_SHARE`] of every input's range at every grid point of `a`: the planner refuses a
/// move that the motors cannot make, before it runs, naming the input and its limit.
pub fn check_planned_input(
    a: &crate::Artifact,
    r: &crate::Reference,
    k: usize,
) -> Result<(), CtlError> {
    let Some(joints) = r.joint_refs() else {
        return Ok(());
    };
    let planned = |s: &crate::reference::Segment| {
        matches!(
            s.shape,
            crate::reference::Shape::Move { .. } | crate::reference::Shape::R2r { .. }
        )
    };
    let (t_first, t_last) = joints
        .iter()
        .flat_map(|j| j.segments.iter().filter(|s| planned(s)))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.t0), hi.max(s.t0 + s.duration))
        });
    if t_first > t_last {
        return Ok(());
    }
    let c = joints.len();
    let (m, n) = (a.inputs.len(), a.states.len());
    let steps = PLAN_CHECK_SAMPLES * joints.iter().map(|j| j.segments.len()).sum::<usize>();
    let dt = ((t_last - t_first) / steps as f64).max(1e-6);
    let (mut pos, mut der) = (vec![0.0; c], vec![0.0; k * c]);
    let mut t = t_first;
    while t <= t_last + dt {
        r.sample_plan(t, &mut pos, &mut der);
        for pt in a.points.iter().filter(|pt| brackets(a, pt, &pos)) {
            for i in 0..m {
                let mut u = pt.u0[i];
                for (j, p) in pos.iter().enumerate() {
                    let r0: f64 = (0..n).map(|s| pt.c_c.get(j, s) * pt.x0[s]).sum();
                    u += pt.n_u.get(i, j) * (p - r0);
                }
                if pt.ff_u.cols == k * c {
                    u += (0..k * c).map(|q| pt.ff_u.get(i, q) * der[q]).sum::<f64>();
                }
                let (lo, hi) = (a.limits.u_min[i], a.limits.u_max[i]);
                let (lo_ok, hi_ok) = (PLAN_INPUT_SHARE * lo, PLAN_INPUT_SHARE * hi);
                if !(lo_ok..=hi_ok).contains(&u) {
                    let name = a.inputs.get(i).map_or("?", |s| s.name.as_str());
                    return Err(CtlError::Invalid(format!(
                        "the planned move needs {u:.2} V on input {name} at t = {t:.3} s (point \
                         {:?}), beyond {:.0} % of its range [{lo}, {hi}] V (limits.u_min/u_max): \
                         plan it slower",
                        pt.at,
                        100.0 * PLAN_INPUT_SHARE
                    )));
                }
            }
        }
        t += dt;
    }
    Ok(())
}
