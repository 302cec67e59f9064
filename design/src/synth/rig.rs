//! The rig path: the plant at each point is `model::linearize` of the rig, sampled.
//!
//! Default schedules (when the design file has no `[schedule]`): 1DOF over the payload;
//! 2DOF over θ_b2 and the payload; vertical mounting adds θ_b1 (gravity).

use super::{Design, Meta, PlantPoint, SynthError, Synthesis, digest, synthesize};
use ctl::{Axis, AxisVar, Limits};
use model::config::{Mounting, Rig};
use model::linear::{OperatingPoint, linearize};
use std::path::Path;

/// Default reference rate limit, rad/s.
pub const DEFAULT_RATE_MAX: f64 = 2.0;
/// Measurement range used when neither the rig nor the design file gives one.
pub const NO_Y_LIMIT: f64 = 1e6;
/// Default DAC range of a user's model, V.
pub const DEFAULT_U_MAX: f64 = 10.0;

fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

/// The default axes for a rig.
pub fn default_axes(rig: &Rig) -> Vec<Axis> {
    let mut axes = Vec::new();
    if rig.mounting == Mounting::Vertical {
        let r = rig.joints[0].range;
        axes.push(Axis {
            var: AxisVar::Theta1,
            grid: linspace(r[0], r[1], 9),
        });
    }
    if rig.n_joints() >= 2 {
        let r = rig.joints[1].range;
        axes.push(Axis {
            var: AxisVar::Theta2,
            grid: linspace(r[0], r[1], 9),
        });
    }
    axes.push(Axis {
        var: AxisVar::Payload,
        grid: linspace(0.0, rig.payload_max, 4),
    });
    axes
}

/// Measurement noise variances of the rig's sensors: noise std² plus ADC quantisation
/// (LSB²/12), both in the measurement's unit.
pub fn sensor_variances(rig: &Rig) -> Vec<f64> {
    model::sensors::measurement_sensors(rig)
        .iter()
        .map(|s| {
            let lsb =
                (s.adc_range[1] - s.adc_range[0]) / 2f64.powi(s.adc_bits as i32) / s.gain.abs();
            s.noise_std * s.noise_std + lsb * lsb / 12.0
        })
        .collect()
}

/// The limits: the design file's where given, else the rig's envelope (DAC range ∩ safety,
/// joint range, `[safety]` rate, what each sensor measures), else defaults for a user's model.
/// Refused up front, naming the design file's field: a range without 0 V (the safe output), and
/// with a rig any limit outside the rig's envelope (a controller may only narrow it).
pub fn limits(
    design: &Design,
    m: usize,
    c: usize,
    p: usize,
    rig: Option<&Rig>,
) -> Result<Limits, SynthError> {
    let path = design.path.as_str();
    let l = &design.limits;
    let env = rig.map(|r| r.envelope());
    let u_max = match (&l.u_max, &env) {
        (Some(v), _) => v.resolve(m, path, "limits.u_max", "input")?,
        (None, Some(e)) => e.u_max.clone(),
        (None, None) => vec![DEFAULT_U_MAX; m],
    };
    let u_min = match (&l.u_min, &l.u_max, &env) {
        (Some(v), _, _) => v.resolve(m, path, "limits.u_min", "input")?,
        (None, None, Some(e)) => e.u_min.clone(),
        _ => u_max.iter().map(|v| -v).collect(),
    };
    let joint_min = match (&l.joint_min, &env) {
        (Some(v), _) => v.resolve(c, path, "limits.joint_min", "joint")?,
        (None, Some(e)) => e.joint_min.clone(),
        (None, None) => vec![-std::f64::consts::PI; c],
    };
    let joint_max = match (&l.joint_max, &env) {
        (Some(v), _) => v.resolve(c, path, "limits.joint_max", "joint")?,
        (None, Some(e)) => e.joint_max.clone(),
        (None, None) => vec![std::f64::consts::PI; c],
    };
    let rate_max = match (&l.rate_max, &env) {
        (Some(v), _) => v.resolve(c, path, "limits.rate_max", "joint")?,
        (None, Some(e)) => e.rate_max.clone(),
        (None, None) => vec![DEFAULT_RATE_MAX; c],
    };
    let y = |v: &Option<Vec<f64>>, field: &str, hi: bool| -> Result<Vec<f64>, SynthError> {
        match (v, &env) {
            (Some(v), _) if v.len() == p => Ok(v.clone()),
            (Some(v), _) => Err(SynthError::field(
                path,
                field,
                format!("{v:?}"),
                format!("{p} values (one per measurement)"),
            )),
            (None, Some(e)) => Ok(if hi { e.y_max.clone() } else { e.y_min.clone() }),
            (None, None) => Ok(vec![if hi { NO_Y_LIMIT } else { -NO_Y_LIMIT }; p]),
        }
    };
    let limits = Limits {
        y_min: y(&l.y_min, "limits.y_min", false)?,
        y_max: y(&l.y_max, "limits.y_max", true)?,
        u_min,
        u_max,
        joint_min,
        joint_max,
        rate_max,
    };
    for (k, (lo, hi)) in limits.u_min.iter().zip(&limits.u_max).enumerate() {
        if !(*lo <= 0.0 && 0.0 <= *hi && lo < hi) {
            return Err(SynthError::field(
                path,
                format!("limits.u_min[{k}] .. limits.u_max[{k}]"),
                format!("[{lo}, {hi}]"),
                "u_min < u_max with 0 V (the safe output) inside",
            ));
        }
    }
    for (k, (lo, hi)) in limits.joint_min.iter().zip(&limits.joint_max).enumerate() {
        if lo >= hi {
            return Err(SynthError::field(
                path,
                format!("limits.joint_min[{k}]"),
                lo,
                format!("below joint_max[{k}] = {hi}"),
            ));
        }
    }
    if let (Some(e), Some(r)) = (&env, rig) {
        inside_envelope(path, &limits, e, &r.name)?;
    }
    Ok(limits)
}

/// Every limit of the design inside the rig's envelope (the daemon's own check,
/// `ctl::verify::limits_outside`), or the design file's field named.
fn inside_envelope(
    path: &str,
    l: &Limits,
    e: &model::config::Envelope,
    rig: &str,
) -> Result<(), SynthError> {
    match ctl::verify::limits_outside(l, e) {
        None => Ok(()),
        Some(o) => Err(SynthError::field(
            path,
            format!("limits.{}", o.field),
            format!("[{}, {}]", o.value[0], o.value[1]),
            format!(
                "within rig {rig}'s [{}, {}] ({}): a controller may only narrow the rig's envelope",
                o.envelope[0], o.envelope[1], o.source
            ),
        )),
    }
}

/// The sampled linearisation of `rig` at a point of `axes`; unscheduled joints sit at 0 rad and
/// an unscheduled payload at the rig's nominal one.
pub fn rig_plant(rig: &Rig, axes: &[Axis], at: &[f64], ts: f64) -> Result<PlantPoint, SynthError> {
    let mut op = OperatingPoint {
        theta: vec![0.0; rig.n_joints()],
        payload: rig.payload,
    };
    for (a, &v) in axes.iter().zip(at) {
        match a.var {
            AxisVar::Theta1 => op.theta[0] = v,
            AxisVar::Theta2 => op.theta[1] = v,
            AxisVar::Payload => op.payload = v,
        }
    }
    let lin = linearize(rig, &op).map_err(|e| {
        SynthError::Model(format!(
            "{}: linearising at {}: {e}",
            rig.file.display(),
            super::label(axes, at)
        ))
    })?;
    let c = rig.n_joints();
    PlantPoint::sampled(
        &lin.a,
        &lin.b,
        lin.c_m,
        lin.c_c.rows(0, c).into_owned(),
        lin.c_c.rows(c, c).into_owned(),
        lin.x0,
        lin.u0,
        lin.y0,
        ts,
    )
    .map_err(|e| SynthError::Numerics {
        at: super::label(axes, at),
        stage: "c2d",
        source: e,
    })
}

/// Synthesis for a rig: the schedule over the design's axes (or the rig's default ones).
pub fn synth_rig(rig_path: &Path, design: &Design) -> Result<Synthesis, SynthError> {
    synth_rig_reduced(rig_path, design, None)
}

/// [`synth_rig`], on a reduced design model when `reduction` is given (see [`super::reduced`]).
pub fn synth_rig_reduced(
    rig_path: &Path,
    design: &Design,
    reduction: Option<super::Reduction>,
) -> Result<Synthesis, SynthError> {
    let rig = model::config::load_rig(rig_path).map_err(|e| SynthError::Model(e.to_string()))?;
    let axes = match &design.axes {
        Some(a) => a.clone(),
        None => default_axes(&rig),
    };
    for (i, a) in axes.iter().enumerate() {
        let field = format!("schedule.axes[{i}]");
        if a.var == AxisVar::Theta2 && rig.n_joints() < 2 {
            return Err(SynthError::field(
                &design.path,
                field,
                "theta_b2",
                format!("an axis of {} (a 1DOF rig has no θ_b2)", rig.name),
            ));
        }
        let j = match a.var {
            AxisVar::Theta1 => Some(0),
            AxisVar::Theta2 => Some(1),
            AxisVar::Payload => None,
        };
        let (lo, hi, what) = match j {
            Some(j) => (
                rig.joints[j].range[0],
                rig.joints[j].range[1],
                format!("within joint {} range", j + 1),
            ),
            None => (0.0, rig.payload_max, "within 0..payload_max".to_string()),
        };
        if a.grid[0] < lo || a.grid[a.grid.len() - 1] > hi {
            return Err(SynthError::field(
                &design.path,
                format!("{field}.grid"),
                format!("{:?}", a.grid),
                format!("{what} [{lo}, {hi}] of {}", rig.name),
            ));
        }
    }
    let probe = model::linear::linearize(
        &rig,
        &OperatingPoint {
            theta: vec![0.0; rig.n_joints()],
            payload: rig.payload,
        },
    )
    .map_err(|e| SynthError::Model(e.to_string()))?;
    let (m, c, p) = (probe.inputs.len(), rig.n_joints(), probe.measurements.len());
    let limits = limits(design, m, c, p, Some(&rig))?;
    let meta = Meta {
        rig: rig.name.clone(),
        digest: digest(&[&rig.digest, &design.text]),
        rig_digest: rig.physics_digest(),
        states: probe.states.clone(),
        inputs: probe
            .inputs
            .iter()
            .map(|s| ctl::Signal {
                name: s.name.clone(),
                unit: s.unit.clone(),
            })
            .collect(),
        measurements: probe
            .measurements
            .iter()
            .map(|s| ctl::Signal {
                name: s.name.clone(),
                unit: s.unit.clone(),
            })
            .collect(),
        controlled: probe
            .controlled
            .iter()
            .map(|s| ctl::Signal {
                name: s.name.clone(),
                unit: s.unit.clone(),
            })
            .collect(),
        joint_angle_measurement: probe.joint_angle_measurement.clone(),
    };
    let ts = design.ts;
    let r_v = sensor_variances(&rig);
    let axes_for_plant = axes.clone();
    let estimator = super::payload::payload_estimation(
        &rig,
        &design.payload_estimation,
        &axes,
        ts,
        &limits.rate_max,
    )?;
    let mut s = match reduction {
        None => synthesize(design, meta, axes, limits, Some(r_v), |at| {
            rig_plant(&rig, &axes_for_plant, at, ts)
        })?,
        Some(red) => {
            super::reduced::synthesize_reduced(&rig, design, meta, axes, limits, r_v, &red, &probe)?
        }
    };
    s.artifact.payload_estimator = estimator;
    s.notes.extend(super::sampling::unresolved_modes(
        &probe.a,
        ts,
        &rig_path.display().to_string(),
    ));
    // The daemon's own checks, so that design never writes what rtd would refuse.
    ctl::verify::verify(&s.artifact, Some(&rig), ctl::verify::Override::default()).map_err(
        |e| {
            SynthError::Ctl(format!(
                "the synthesised artifact would be refused by rtd: {e}"
            ))
        },
    )?;
    Ok(s)
}
