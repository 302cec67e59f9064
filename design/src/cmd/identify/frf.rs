//! `design identify --frf CHANNEL [--frf-plot FILE]`: the measured frequency response (H1, from
//! the first run) from u1 to a measurement against the catalogue's and the fitted model's, as a
//! table of the coherent bins and as a Bode plot of all three with the coherence under it.

use super::Failure;
use crate::identify::Experiment;
use crate::identify::frf::{FrfComparison, TRUSTED_COHERENCE};
use crate::plot::{BodeCurve, BodeData, Coherence, bode_from_response, draw_bode_overlay};
use nalgebra::Complex;
use std::f64::consts::TAU;
use std::path::Path;

/// Segment of the H1 estimate: 4.096 s at 1 kHz (0.24 Hz between bins).
const SEGMENT: usize = 4096;
/// The band compared, Hz: above the drift of the slow moves, below the gauges' noise floor.
const BAND_HZ: (f64, f64) = (0.5, 40.0);

/// The comparison's text (every fourth coherent bin), its JSON and, with `plot`, the figure.
pub fn frf_views(
    catalogue: &model::Rig,
    fitted: &model::Rig,
    e: &Experiment,
    channel: &str,
    plot: Option<&Path>,
) -> Result<(String, serde_json::Value), Failure> {
    let names = model::sensors::measurement_signals(catalogue);
    let c = names
        .iter()
        .position(|s| s.name == channel)
        .ok_or_else(|| Failure::Bad(format!("--frf: no measurement {channel:?} on this rig")))?;
    let cmp = FrfComparison::new(catalogue, fitted, e, 0, c, SEGMENT, BAND_HZ)?;
    let db = |z: Complex<f64>| 20.0 * z.norm().log10();
    let mut s = format!(
        "\nmeasured frequency response u1 → {channel} (H1, coherence ≥ {TRUSTED_COHERENCE}) \
         against the models, dB:\n{:>9} {:>10} {:>10} {:>10} {:>6}\n",
        "Hz", "measured", "catalogue", "fitted", "γ²"
    );
    let rows = cmp.measured.iter().zip(&cmp.catalogue).zip(&cmp.fitted);
    for ((p, a), b) in rows
        .filter(|((p, _), _)| p.coherence >= TRUSTED_COHERENCE)
        .step_by(4)
    {
        s += &format!(
            "{:>9.3} {:>10.2} {:>10.2} {:>10.2} {:>6.3}\n",
            p.omega / TAU,
            db(p.value()),
            db(*a),
            db(*b),
            p.coherence
        );
    }
    let (e_cat, e_fit) = (
        cmp.mean_db_error(&cmp.catalogue),
        cmp.mean_db_error(&cmp.fitted),
    );
    let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.2}"));
    s += &format!(
        "mean |magnitude error| where γ² ≥ {TRUSTED_COHERENCE}: catalogue {} dB, fitted {} dB\n",
        f(e_cat),
        f(e_fit)
    );
    let mut j = serde_json::json!({
        "channel": channel,
        "hz": cmp.omega().iter().map(|w| w / TAU).collect::<Vec<_>>(),
        "measured_db": cmp.measured.iter().map(|p| db(p.value())).collect::<Vec<_>>(),
        "catalogue_db": cmp.catalogue.iter().map(|z| db(*z)).collect::<Vec<_>>(),
        "fitted_db": cmp.fitted.iter().map(|z| db(*z)).collect::<Vec<_>>(),
        "coherence": cmp.measured.iter().map(|p| p.coherence).collect::<Vec<_>>(),
        "catalogue_mean_db_error": e_cat,
        "fitted_mean_db_error": e_fit,
    });
    if let Some(path) = plot {
        let [m, a, b] = bode_curves(&cmp);
        let gamma: Vec<f64> = cmp.measured.iter().map(|p| p.coherence).collect();
        let omega = cmp.omega();
        let summary = draw_bode_overlay(
            &format!("u1 → {channel}: measured (H1) and the models"),
            &[
                BodeCurve {
                    label: "measured H1",
                    data: &m,
                },
                BodeCurve {
                    label: "catalogue",
                    data: &a,
                },
                BodeCurve {
                    label: "fitted",
                    data: &b,
                },
            ],
            Some(Coherence {
                omega: &omega,
                value: &gamma,
                threshold: TRUSTED_COHERENCE,
            }),
            path,
        )?;
        s += &format!("frequency response plot: {}\n", path.display());
        j["plot"] =
            serde_json::json!({ "path": path, "series": summary.series, "panels": summary.panels });
    }
    Ok((s, j))
}

/// The three curves the figure draws, at the H1's bins: the measurement, the catalogue's and
/// the fitted model's response. The measured phase is put on the branch of the fitted model's
/// at the lowest bin (the H1's own start would follow its noisy low-frequency slope).
pub fn bode_curves(cmp: &FrfComparison) -> [BodeData; 3] {
    let omega = cmp.omega();
    let measured: Vec<Complex<f64>> = cmp.measured.iter().map(|p| p.value()).collect();
    let mut m = bode_from_response(&omega, &measured);
    let b = bode_from_response(&omega, &cmp.fitted);
    if let (Some(pm), Some(pb)) = (m.phase_deg.first(), b.phase_deg.first()) {
        let shift = 360.0 * ((pb - pm) / 360.0).round();
        m.phase_deg.iter_mut().for_each(|p| *p += shift);
    }
    [m, bode_from_response(&omega, &cmp.catalogue), b]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::frf::FrfPoint;

    #[test]
    fn the_curves_drawn_are_the_measurement_and_the_models_at_its_bins() {
        let omega = [3.0, 5.0, 8.0];
        let h = [
            Complex::new(-1.0, -0.2),
            Complex::new(-2.0, 0.5),
            Complex::new(0.3, 0.1),
        ];
        let cmp = FrfComparison {
            measured: omega
                .iter()
                .zip(&h)
                .map(|(&omega, z)| FrfPoint {
                    omega,
                    re: z.re,
                    im: z.im,
                    coherence: 0.95,
                })
                .collect(),
            catalogue: vec![Complex::new(0.0, -1.0); 3],
            fitted: h.iter().map(|z| z * 1.1).collect(),
        };
        let [m, a, b] = bode_curves(&cmp);
        for (d, z) in [
            (&m, h.to_vec()),
            (&a, cmp.catalogue.clone()),
            (&b, cmp.fitted.clone()),
        ] {
            assert_eq!(d.omega, omega);
            for (k, z) in z.iter().enumerate() {
                assert!((d.mag_db[k] - 20.0 * z.norm().log10()).abs() < 1e-12);
                let wrapped = crate::plot::wrap_deg(d.phase_deg[k] - z.arg().to_degrees());
                assert!(wrapped.abs() < 1e-9, "{} vs {}", d.phase_deg[k], z.arg());
            }
        }
        // The measurement's phase follows the fitted model's branch (10 % off in magnitude,
        // the same phase: the curves coincide).
        for (p, q) in m.phase_deg.iter().zip(&b.phase_deg) {
            assert!((p - q).abs() < 1e-9);
        }
        let e = cmp.mean_db_error(&cmp.fitted).unwrap();
        assert!((e - 20.0 * 1.1f64.log10()).abs() < 1e-12, "{e}");
    }
}
