//! `design identify` on the simulated rig whose parameters are 10–30 % off the catalogue
//! (docs/guide/lab-rig.toml, three modes, sensor noise on): it recovers every fitted parameter
//! within 2 % (the modal frequencies within 0.5 %, damping within 20 %) from a 28.5 s run, the
//! controller designed on the calibrated rig meets the shipped goals on that plant where the
//! catalogue's fails them, and a run that cannot support a fit gets a message, exit 1 and no
//! file. The heavy fits of the project live in this one binary.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A temp dir removed on drop, holding the catalogue rig and the database.
struct Dir(PathBuf);

impl Dir {
    fn new(tag: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("flexarm-identify-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }
    fn p(&self, name: &str) -> String {
        self.0.join(name).display().to_string()
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

fn config(name: &str) -> String {
    root().join("configs").join(name).display().to_string()
}

fn lab() -> String {
    root().join("docs/guide/lab-rig.toml").display().to_string()
}

fn design(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_design"))
        .args(args)
        .output()
        .expect("run design")
}

fn ok(args: &[&str]) -> String {
    let out = design(args);
    assert!(
        out.status.success(),
        "design {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The excitation of the guide: a chirp over the first mode, one over the second (as large as
/// the acceleration limit lets it be), slow ramps for the friction.
const EXCITE: &str = "seq:chirp:0.05,0.2,3,10@0.5;chirp:0.0003,3,40,8@10.5;triangle:0.2,0.1@18.5";

/// Simulates the lab rig under `ctl` with `reference` for `duration` s into `out`.
fn run_lab(ctl: &str, reference: &str, duration: &str, seed: &str, out: &str) {
    ok(&[
        "simulate",
        &lab(),
        "--controller",
        ctl,
        "--controller-payload",
        "0.1",
        "--reference",
        reference,
        "--duration",
        duration,
        "--seed",
        seed,
        "-o",
        out,
    ]);
}

/// The true values of the lab rig, by parameter name.
fn truth() -> Vec<(&'static str, f64, f64)> {
    // (name, true value, tolerance in per cent; None-like 0 means absolute µstrain 0.1)
    vec![
        ("joints[0].motor.tacho_gain", 0.0226, 2.0),
        ("joints[0].motor.amplifier_gain", 2.55, 2.0),
        ("joints[0].motor.coulomb", 1.9e-3, 2.0),
        ("joints[0].hub.inertia", 2.4e-3, 2.0),
        ("links[0].beam.youngs_modulus", 59.5e9, 2.0),
        ("links[0].beam.damping[0]", 0.0125, 20.0),
        ("links[0].beam.damping[1]", 0.0064, 20.0),
        ("links[0].strain_gauges[0].scale", 1.12, 2.0),
        ("links[0].strain_gauges[1].scale", 0.9, 2.0),
        ("payload.mass", 0.12, 2.0),
    ]
}

/// The validation run's reference (not used in the fit).
const VALIDATE: &str = "r2r:0.5,0.55@0.5";

#[test]
fn identify_recovers_the_perturbed_rig_and_its_controller_meets_the_goals() {
    let d = Dir::new("fit");
    let rig = config("rig1dof-horizontal.toml");
    ok(&[
        "synth",
        &rig,
        "--design",
        &config("design-1dof-ident.toml"),
        "-o",
        &d.p("ident.bin"),
    ]);
    run_lab(&d.p("ident.bin"), EXCITE, "28.5", "1", &d.p("excite.csv"));
    // Validated on the move of a controller designed on the catalogue for the shipped goals
    // (the one that fails them on the rig, below).
    let goals = config("design-1dof.toml");
    ok(&["synth", &rig, "--design", &goals, "-o", &d.p("cat.bin")]);
    ok(&[
        "simulate",
        &lab(),
        "--controller",
        &d.p("cat.bin"),
        "--reference",
        VALIDATE,
        "--duration",
        "4",
        "--seed",
        "2",
        "-o",
        &d.p("val.csv"),
    ]);
    let out = ok(&[
        "identify",
        &d.p("excite.csv"),
        "--rig",
        &rig,
        "--modes",
        "3",
        "--validate",
        &d.p("val.csv"),
        "--plot",
        &d.p("val.svg"),
        "--goals",
        &goals,
        "--controller",
        &d.p("cat.bin"),
        "--reference",
        VALIDATE,
        "--frf",
        "sg1_1",
        "--frf-plot",
        &d.p("frf.svg"),
        "-o",
        &d.p("cal.toml"),
        "--json",
    ]);
    let j: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["trusted"], true, "{out}");
    let est = |name: &str| -> f64 {
        j["estimates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["name"] == name)
            .unwrap_or_else(|| panic!("{name} not fitted"))["value"]
            .as_f64()
            .unwrap()
    };
    for (name, truth, tol) in truth() {
        let err = 100.0 * (est(name) / truth - 1.0);
        assert!(
            err.abs() <= tol,
            "{name}: {} vs {truth} ({err:+.3} %)",
            est(name)
        );
    }
    for (name, truth) in [
        ("links[0].strain_gauges[0].offset", 4.0),
        ("links[0].strain_gauges[1].offset", -3.0),
    ] {
        assert!((est(name) - truth).abs() < 0.1, "{name}: {}", est(name));
    }
    // The modal frequencies of the lab rig (clamped-free at its 0.12 kg: `design modes`).
    let modes: Value = serde_json::from_str(&ok(&["modes", &lab(), "--json"])).unwrap();
    let true_hz = modes["links"][0]["modal_hz"].as_array().unwrap().clone();
    for (i, t) in true_hz.iter().take(2).enumerate() {
        let fitted = j["modal_hz"][i]["value"].as_f64().unwrap();
        let t = t.as_f64().unwrap();
        assert!(
            (fitted / t - 1.0).abs() < 0.005,
            "mode {i}: {fitted} Hz vs {t} Hz"
        );
    }
    // Down to the noise, and on the run not used in the fit too, far better than the catalogue.
    assert!(
        (j["s2"].as_f64().unwrap() - 1.0).abs() < 0.05,
        "{}",
        j["s2"]
    );
    let val = &j["validation"];
    for (cat, fit) in val["catalogue"]
        .as_array()
        .unwrap()
        .iter()
        .zip(val["fitted"].as_array().unwrap())
    {
        let (c, f) = (
            cat["rms_sigma"].as_f64().unwrap(),
            fit["rms_sigma"].as_f64().unwrap(),
        );
        assert!(
            f < 1.2 && c > 3.0 * f,
            "{}: catalogue {c} σ, fitted {f} σ",
            fit["channel"]
        );
    }
    assert!(std::fs::metadata(d.p("val.svg")).unwrap().len() > 1000);

    // The evaluate table of the validation run beside its simulation on each model: the
    // calibrated model predicts the measured metrics, the catalogue's does not.
    let rows = val["evaluate"]["rows"].as_array().unwrap();
    assert!(rows.len() >= 4, "{rows:?}");
    let (mut off_cat, mut off_cal) = (0.0, 0.0);
    for r in rows {
        let v = |k: &str| r[k].as_f64();
        if let (Some(m), Some(a), Some(b)) = (v("measured"), v("catalogue"), v("calibrated")) {
            off_cat += (a / m).ln().abs();
            off_cal += (b / m).ln().abs();
        }
    }
    let pass = |r: &Value, k: &str| {
        r[k].as_f64()
            .is_some_and(|v| v <= r["bound"].as_f64().unwrap())
    };
    let wrong_cat = rows
        .iter()
        .filter(|r| pass(r, "catalogue") != pass(r, "measured"))
        .count();
    for r in rows {
        assert_eq!(pass(r, "calibrated"), pass(r, "measured"), "{r}");
    }
    assert!(
        wrong_cat >= 4,
        "the catalogue mispredicts {wrong_cat} goals: {rows:?}"
    );
    assert!(
        off_cal < 0.5 * off_cat,
        "Σ|ln(model/measured)|: calibrated {off_cal}, catalogue {off_cat}: {rows:?}"
    );

    // The measured frequency response against the models: drawn as three curves (magnitude
    // and phase) and the coherence; the fitted model is nearer the measurement where it is
    // coherent.
    let frf = &j["frf"];
    assert_eq!(frf["plot"]["series"], 7, "{frf}");
    assert_eq!(frf["plot"]["panels"], 3);
    let svg = std::fs::read_to_string(d.p("frf.svg")).unwrap();
    for label in ["measured H1", "catalogue", "fitted", "coherence"] {
        assert!(svg.contains(label), "{label} not in the figure");
    }
    let (e_cat, e_fit) = (
        frf["catalogue_mean_db_error"].as_f64().unwrap(),
        frf["fitted_mean_db_error"].as_f64().unwrap(),
    );
    assert!(e_fit < e_cat, "fitted {e_fit} dB, catalogue {e_cat} dB");
    // Below the first mode the linear response is the whole story: the fitted model within
    // about a dB of the measurement. (Above it the small chirp leaves the hub in Coulomb
    // friction, which a linearisation has not: the measurement falls below both models.)
    let first_mode = j["modal_hz"][0]["value"].as_f64().unwrap();
    let col = |k: &str| -> Vec<f64> {
        frf[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (hz, gamma, m) = (col("hz"), col("coherence"), col("measured_db"));
    let below = |model: &str| {
        let g = col(model);
        let e: Vec<f64> = (0..hz.len())
            .filter(|&k| gamma[k] >= 0.9 && hz[k] < 0.9 * first_mode)
            .map(|k| (g[k] - m[k]).abs())
            .collect();
        assert!(e.len() >= 5, "{} coherent bins below the mode", e.len());
        e.iter().sum::<f64>() / e.len() as f64
    };
    let (below_cat, below_fit) = (below("catalogue_db"), below("fitted_db"));
    assert!(
        below_fit < 1.5 && below_fit < 0.6 * below_cat,
        "below the mode: fitted {below_fit} dB, catalogue {below_cat} dB"
    );

    // The rig that includes the overrides: a controller designed on it meets the shipped goals
    // on the lab rig, the catalogue's does not (same design file, same move, same plant).
    let cal_rig = std::fs::read_to_string(&rig).unwrap().replace(
        "params = \"params.toml\"",
        &format!(
            "params = \"{}\"\noverrides = \"cal.toml\"",
            config("params.toml")
        ),
    );
    std::fs::write(d.p("cal-rig.toml"), cal_rig).unwrap();
    ok(&[
        "synth",
        &d.p("cal-rig.toml"),
        "--design",
        &goals,
        "-o",
        &d.p("cal.bin"),
    ]);
    for name in ["cat", "cal"] {
        ok(&[
            "simulate",
            &lab(),
            "--controller",
            &d.p(&format!("{name}.bin")),
            "--reference",
            VALIDATE,
            "--duration",
            "4",
            "-o",
            &d.p(&format!("{name}.csv")),
        ]);
    }
    let judge = |name: &str| {
        design(&[
            "evaluate",
            &d.p(&format!("{name}.csv")),
            "--rig",
            &lab(),
            "--goals",
            &goals,
        ])
    };
    let (cat, cal) = (judge("cat"), judge("cal"));
    assert_eq!(
        cat.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&cat.stdout)
    );
    assert_eq!(
        cal.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&cal.stdout)
    );
}

#[test]
fn a_run_that_cannot_support_a_fit_gets_no_overrides() {
    let d = Dir::new("refuse");
    let rig = config("rig1dof-horizontal.toml");
    ok(&[
        "synth",
        &rig,
        "--design",
        &config("design-1dof-ident.toml"),
        "-o",
        &d.p("ident.bin"),
    ]);
    ok(&[
        "synth",
        &rig,
        "--design",
        &config("design-1dof.toml"),
        "-o",
        &d.p("cat.bin"),
    ]);
    // Too little excitation: one small step.
    run_lab(
        &d.p("ident.bin"),
        "step:0.02@0.5",
        "3",
        "1",
        &d.p("small.csv"),
    );
    // The catalogue controller on the lab rig under the chirps: the loop limit-cycles, the
    // gauges clip at ±1000 µstrain.
    ok(&[
        "simulate",
        &lab(),
        "--controller",
        &d.p("cat.bin"),
        "--reference",
        "seq:chirp:0.05,0.2,3,10@0.5;chirp:0.0003,3,40,8@10.5",
        "--duration",
        "20",
        "-o",
        &d.p("clipped.csv"),
    ]);
    // A saturated input: a joint torque (40 N·m) beyond what 10 V of tacho-loop reference holds
    // (the guards fault the run, exit 1, after the file is written).
    design(&[
        "simulate",
        &rig,
        "--controller",
        &d.p("cat.bin"),
        "--reference",
        "hold",
        "--disturbance",
        "40",
        "--disturbance-at",
        "1",
        "--duration",
        "3",
        "-o",
        &d.p("saturated.csv"),
    ]);
    for (run, says) in [
        ("small.csv", "is not determined by these runs"),
        ("clipped.csv", "reads the end of its range"),
        ("saturated.csv", "at its DAC limit"),
    ] {
        let out = design(&[
            "identify",
            &d.p(run),
            "--rig",
            &rig,
            "--modes",
            "3",
            "-o",
            &d.p("cal.toml"),
        ]);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.status.code(), Some(1), "{run}: {text}");
        assert!(text.contains(says), "{run}: {text}");
        assert!(
            !Path::new(&d.p("cal.toml")).exists(),
            "{run}: wrote overrides"
        );
    }
}

#[test]
fn h1_recovers_the_response_of_a_known_system_from_noisy_data() {
    use design::identify::frf::h1;
    use std::f64::consts::PI;
    // y_k = a·y_{k−1} + b·u_{k−1} + noise, u white: H(e^{jωT}) = b·z⁻¹/(1 − a·z⁻¹).
    let (a, b, ts, n) = (0.95, 0.3, 1e-3, 60_000);
    let mut seed: u64 = 7;
    let mut white = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let u: Vec<f64> = (0..n).map(|_| white()).collect();
    let mut y = vec![0.0; n];
    for k in 1..n {
        y[k] = a * y[k - 1] + b * u[k - 1];
    }
    let y: Vec<f64> = y.iter().map(|v| v + 0.01 * white()).collect();
    let pts = h1(&u, &y, ts, 512, 2.0, 200.0);
    assert!(pts.len() > 90);
    for p in &pts {
        let z = nalgebra::Complex::from_polar(1.0, -p.omega * ts);
        let h = b * z / (1.0 - a * z);
        let err = (p.value() - h).norm() / h.norm();
        assert!(err < 0.05, "{} Hz: {err}", p.omega / (2.0 * PI));
        assert!(p.coherence > 0.95, "{}", p.coherence);
    }
}

#[test]
fn levenberg_marquardt_finds_a_least_squares_fit_and_its_covariance() {
    use design::identify::lm::levenberg_marquardt;
    // r_k(θ) = (y_k − θ₀·exp(−θ₁·t_k))/σ, σ = 1e-3, exact data at θ = (2, 0.5): the fit lands
    // there from afar (to what a cost change of COST_TOLERANCE resolves).
    let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.1).collect();
    let y: Vec<f64> = t.iter().map(|t| 2.0 * (-0.5 * t).exp()).collect();
    let f = |th: &[f64]| -> Result<Vec<f64>, ()> {
        Ok(t.iter()
            .zip(&y)
            .map(|(t, y)| (y - th[0] * (-th[1] * t).exp()) / 1e-3)
            .collect())
    };
    let fit = levenberg_marquardt(f, &[1.0, 1.5], &[1e-7, 1e-7], 50).unwrap();
    let (a, b) = (fit.theta[0], fit.theta[1]);
    assert!(
        (a - 2.0).abs() < 1e-4 && (b - 0.5).abs() < 1e-4,
        "{:?}",
        fit.theta
    );
    // A linear model y = a + b·x with noise: the covariance is s²(XᵀX)⁻¹.
    let x: Vec<f64> = (0..40).map(|k| k as f64 / 10.0).collect();
    let noise: Vec<f64> = (0..40)
        .map(|k| ((k * 7919) % 13) as f64 / 13.0 - 0.5)
        .collect();
    let yl: Vec<f64> = x
        .iter()
        .zip(&noise)
        .map(|(x, e)| 1.0 + 0.3 * x + e)
        .collect();
    let g = |th: &[f64]| -> Result<Vec<f64>, ()> {
        Ok(x.iter()
            .zip(&yl)
            .map(|(x, y)| y - th[0] - th[1] * x)
            .collect())
    };
    let fit = levenberg_marquardt(g, &[0.0, 0.0], &[1e-6, 1e-6], 50).unwrap();
    let n = x.len() as f64;
    let (sx, sxx) = (x.iter().sum::<f64>(), x.iter().map(|v| v * v).sum::<f64>());
    let det = n * sxx - sx * sx;
    let cov = fit.covariance();
    let s2 = fit.s2();
    for (got, want) in [
        (cov[(0, 0)], s2 * sxx / det),
        (cov[(1, 1)], s2 * n / det),
        (cov[(0, 1)], -s2 * sx / det),
    ] {
        assert!((got / want - 1.0).abs() < 1e-4, "{got} vs {want}");
    }
    // Two parameters that enter only as a sum: the data cannot tell them apart.
    let h = |th: &[f64]| -> Result<Vec<f64>, ()> {
        Ok(x.iter()
            .zip(&yl)
            .map(|(x, y)| y - (th[0] + th[1]) * x - th[2])
            .collect())
    };
    let fit = levenberg_marquardt(h, &[0.1, 0.1, 0.0], &[1e-6, 1e-6, 1e-6], 50).unwrap();
    let cov = fit.covariance();
    assert!(
        cov[(0, 0)].is_infinite() && cov[(1, 1)].is_infinite(),
        "{cov}"
    );
    assert!(cov[(2, 2)].is_finite());
}
