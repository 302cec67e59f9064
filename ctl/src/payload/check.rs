//! Validation of the estimator's parameters (called from [`crate::validate()`]).

use super::MAX_DRIVES;
use crate::artifact::PayloadEstimation;
use crate::error::CtlError;
use crate::validate::Dims;

fn bad(field: &str, value: impl std::fmt::Display, expected: &str) -> CtlError {
    CtlError::Invalid(format!(
        "payload_estimator.{field} = {value}, expected {expected}"
    ))
}

/// Channel indices within the measurements, a usable table, every number finite and in range.
pub fn check(e: &PayloadEstimation, d: Dims) -> Result<(), CtlError> {
    if e.strain >= d.p {
        return Err(bad(
            "strain",
            e.strain,
            &format!("a measurement index below {}", d.p),
        ));
    }
    if e.rates.is_empty() || e.rates.len() + e.base_strains.len() > MAX_DRIVES {
        return Err(bad(
            "rates",
            format!("{:?} and base_strains {:?}", e.rates, e.base_strains),
            &format!("1 to {MAX_DRIVES} measurement indices in all"),
        ));
    }
    for (field, list) in [("rates", &e.rates), ("base_strains", &e.base_strains)] {
        if let Some(&k) = list.iter().find(|&&k| k >= d.p) {
            return Err(bad(field, k, &format!("measurement indices below {}", d.p)));
        }
    }
    let positive = [
        ("filter_bandwidth", e.filter_bandwidth),
        ("omega_ref", e.omega_ref),
        ("strain_ref", e.strain_ref),
        ("rate_ref", e.rate_ref),
        ("p0", e.p0),
        ("excitation_min", e.excitation_min),
        ("sigma_ok", e.sigma_ok),
        ("rate_max", e.rate_max),
    ];
    for (field, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(field, v, "a finite number > 0"));
        }
    }
    if !(e.forgetting > 0.0 && e.forgetting <= 1.0) {
        return Err(bad("forgetting", e.forgetting, "a factor in (0, 1]"));
    }
    if !(e.conf_min >= 0.0 && e.conf_min <= 1.0) {
        return Err(bad("conf_min", e.conf_min, "a confidence in [0, 1]"));
    }
    check_table(e, d)?;
    let m = &e.table_payload;
    if !(e.start.is_finite() && e.start >= m[0] && e.start <= m[m.len() - 1]) {
        return Err(bad(
            "start",
            e.start,
            &format!("a payload within the table [{}, {}]", m[0], m[m.len() - 1]),
        ));
    }
    Ok(())
}

/// The ω²(θ_b2, payload) table: sizes, finite values, ω² decreasing along every row, the axes
/// increasing, the θ_b2 channel a measurement.
fn check_table(e: &PayloadEstimation, d: Dims) -> Result<(), CtlError> {
    let (w, m, th) = (&e.table_omega2, &e.table_payload, &e.table_theta);
    if m.len() < 2 || m.len() > super::MAX_TABLE || th.len() > super::MAX_TABLE {
        return Err(bad(
            "table_payload",
            format!("{} payloads and {} angles", m.len(), th.len()),
            &format!("2 to {0} payloads and at most {0} angles", super::MAX_TABLE),
        ));
    }
    let rows = th.len().max(1);
    if w.len() != rows * m.len() {
        return Err(bad(
            "table_omega2",
            format!("{} entries for {} payloads × {rows} rows", w.len(), m.len()),
            "one entry per (angle, payload)",
        ));
    }
    for k in 0..m.len() {
        if !(m[k].is_finite() && m[k] >= 0.0) || (k > 0 && m[k] <= m[k - 1]) {
            return Err(bad(
                &format!("table_payload[{k}]"),
                m[k],
                "finite, ≥ 0 and strictly increasing",
            ));
        }
    }
    for k in 0..th.len() {
        if !th[k].is_finite() || (k > 0 && th[k] <= th[k - 1]) {
            return Err(bad(
                &format!("table_theta[{k}]"),
                th[k],
                "finite and strictly increasing",
            ));
        }
    }
    if !th.is_empty() && e.theta_measurement >= d.p {
        return Err(bad(
            "theta_measurement",
            e.theta_measurement,
            &format!("a measurement index below {}", d.p),
        ));
    }
    for (r, row) in w.chunks(m.len()).enumerate() {
        for k in 0..row.len() {
            if !(row[k].is_finite() && row[k] > 0.0) || (k > 0 && row[k] >= row[k - 1]) {
                return Err(bad(
                    &format!("table_omega2[{}]", r * m.len() + k),
                    row[k],
                    "finite, > 0 and strictly decreasing along each row of payloads",
                ));
            }
        }
    }
    check_tilt(e, d)
}

/// Samples of θ_b1 over a turn at which the tilted rows must stay a usable table.
const TILT_SAMPLES: usize = 16;

/// The θ_b1 dependence: both parts or neither, shaped like the table, finite, and every row
/// tilted to any θ_b1 still > 0 and strictly decreasing (the lookups need it).
fn check_tilt(e: &PayloadEstimation, d: Dims) -> Result<(), CtlError> {
    let (w, s, c) = (&e.table_omega2, &e.table_tilt_sin, &e.table_tilt_cos);
    if s.is_empty() && c.is_empty() {
        return Ok(());
    }
    for (name, t) in [("table_tilt_sin", s), ("table_tilt_cos", c)] {
        if t.len() != w.len() {
            return Err(bad(
                name,
                format!("{} entries", t.len()),
                &format!("{} (one per table_omega2 entry), or none", w.len()),
            ));
        }
        if let Some(k) = t.iter().position(|v| !v.is_finite()) {
            return Err(bad(&format!("{name}[{k}]"), t[k], "finite"));
        }
    }
    if !(0..d.p).contains(&super::TILT_MEASUREMENT) {
        return Err(bad(
            "table_tilt_sin",
            "a θ_b1 dependence",
            "a shoulder pot among the measurements",
        ));
    }
    let np = e.table_payload.len();
    for i in 0..TILT_SAMPLES {
        let a = std::f64::consts::TAU * i as f64 / TILT_SAMPLES as f64;
        let (sa, ca) = (a.sin(), a.cos() - 1.0);
        for r in 0..w.len() / np {
            let row = |k: usize| w[r * np + k] + s[r * np + k] * sa + c[r * np + k] * ca;
            for k in 0..np {
                let (w, ok) = (row(k), row(k) > 0.0);
                if !ok || (k > 0 && w >= row(k - 1)) {
                    return Err(bad(
                        &format!("table_tilt_sin[{}]", r * np + k),
                        s[r * np + k],
                        &format!(
                            "a tilt that keeps the row > 0 and strictly decreasing at θ_b1 = {a:.3} rad"
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}
