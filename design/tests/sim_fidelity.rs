//! The simulated plant's integration error on the standard 2DOF move (`design simulate` of
//! rig2dof-horizontal under design-2dof, "move:0.5|move:0.3"): the simulator's integrator at its
//! substep rule against classical RK4 at a tenth of that step, driven by the voltages of a
//! closed-loop run. The true tip angles must agree far below what the pots resolve (quantisation
//! step 1.8e-4 rad, noise σ = 5e-4 rad), for the shipped 2 modes per link and for 3. Measured
//! (docs/model.md): exponential RK4, 2 modes, one substep per ms: 2.4e-5 and 3.0e-5 rad (seeds 7
//! and 3); 3 modes, three substeps: 1.2e-6 rad (exponential), 4.1e-6 rad (classical RK4, which
//! the default `Integrator::Auto` takes there). Classical RK4 at one substep would give 3.9e-4 rad,
//! set by the friction-smoothing pole at h·|λ| = 1.87; at its own rule (two substeps) 2.2e-5.
//! Every measurement (noise-free) must also stay within half its sensor's noise σ: 0.40 and
//! 0.35 σ (2 modes, a tacho), 0.02 σ (3 modes).

use ctl::{Artifact, Axis, AxisVar, Reference, ReferenceContext};
use design::simulate::{SimSpec, simulate_to_run};
use design::synth::{Design, synth_rig};
use model::Integrator;
use std::path::{Path, PathBuf};

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

/// design-2dof's weights on a coarse grid around the move (the full grid is `design synth`'s).
fn artifact() -> Artifact {
    let path = cfg("design-2dof.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut d = Design::parse(&text, &path.display().to_string()).unwrap();
    let axis = |var, grid: &[f64]| Axis {
        var,
        grid: grid.to_vec(),
    };
    d.axes = Some(vec![
        axis(AxisVar::Theta2, &[-0.25, 0.25, 0.75]),
        axis(AxisVar::Payload, &[0.0, 0.1, 0.2]),
    ]);
    synth_rig(&cfg("rig2dof-horizontal.toml"), &d)
        .unwrap()
        .artifact
}

/// The voltages of a closed-loop run of the standard move with noise seeded by `seed`, per sample.
fn closed_loop_u(rig: &model::Rig, art: &Artifact, seed: u64) -> Vec<[f64; 2]> {
    let r = Reference::parse("move:0.5|move:0.3", &ReferenceContext::from_artifact(art)).unwrap();
    let (run, _) = simulate_to_run(rig, art, r, &SimSpec::new(3.0, seed)).unwrap();
    let (u1, u2) = (run.column("u_u1").unwrap(), run.column("u_u2").unwrap());
    u1.iter().zip(u2).map(|(a, b)| [*a, *b]).collect()
}

/// The integration error of the plant driven open loop by `u`, 1 ms a sample: the simulator's
/// integrator at substeps ≤ `h` against classical RK4 at ≤ `h`/10 (the integration error alone:
/// in closed loop a difference far below the ADC step can flip a quantisation level and the two
/// runs part by that noise).
struct Fidelity {
    /// max |tip error|, rad, and max |tip|, rad.
    tip_error: f64,
    tip_size: f64,
    /// max over the measurements (pots, tachos, gauges, noise-free) of |error| / noise σ.
    measurement_error_in_sigma: f64,
}

fn fidelity(rig: &model::Rig, u: &[[f64; 2]], h: f64) -> Fidelity {
    let run = |h: f64, integrator: Integrator| {
        let mut sim = model::SimRig::new(rig, 7).unwrap();
        sim.set_integrator(integrator);
        sim.set_max_substep(h);
        let c_m = model::sensors::c_m(rig, sim.arm());
        let mut tip = [0.0; 2];
        u.iter()
            .map(|uk| {
                sim.write(uk, 1e-3);
                sim.tip_angles(&mut tip);
                let y = &c_m * nalgebra::DVector::from_column_slice(sim.state());
                (tip, y)
            })
            .collect::<Vec<_>>()
    };
    let (coarse, fine) = (
        run(h, Integrator::default()),
        run(h / 10.0, Integrator::Rk4),
    );
    let sigma: Vec<f64> = model::sensors::measurement_sensors(rig)
        .iter()
        .map(|s| s.noise_std)
        .collect();
    let mut f = Fidelity {
        tip_error: 0.0,
        tip_size: 0.0,
        measurement_error_in_sigma: 0.0,
    };
    for ((tip_a, y_a), (tip_b, y_b)) in coarse.iter().zip(&fine) {
        for (x, y) in tip_a.iter().zip(tip_b) {
            f.tip_error = f.tip_error.max((x - y).abs());
            f.tip_size = f.tip_size.max(y.abs());
        }
        for ((a, b), s) in y_a.iter().zip(y_b.iter()).zip(&sigma) {
            f.measurement_error_in_sigma = f.measurement_error_in_sigma.max((a - b).abs() / s);
        }
    }
    f
}

#[test]
fn rule_substeps_track_a_ten_times_finer_rk4_on_the_standard_move() {
    let art = artifact();
    for (modes, seed) in [(2, 7), (2, 3), (3, 7)] {
        let rig = model::load_rig(&cfg("rig2dof-horizontal.toml"))
            .unwrap()
            .with_modes(modes);
        let sim = model::SimRig::new(&rig, 1).unwrap();
        let h = 1e-3 / (1e-3 / sim.max_substep()).ceil();
        if modes == 2 {
            assert_eq!(h, 1e-3, "the shipped rig takes one substep per millisecond");
        }
        let u = closed_loop_u(&rig, &art, seed);
        let f = fidelity(&rig, &u, h);
        let (err, size, in_sigma) = (f.tip_error, f.tip_size, f.measurement_error_in_sigma);
        eprintln!(
            "{modes} modes, seed {seed}, h = {h:e} s: tip error {err:e} rad of {size}, \
             measurement error {in_sigma:.3} σ"
        );
        assert!(size > 0.29, "the arm moved by {size} rad");
        assert!(
            err < 5e-5,
            "{modes} modes, seed {seed}: tip error {err:e} rad"
        );
        assert!(
            in_sigma < 0.5,
            "{modes} modes, seed {seed}: a measurement off by {in_sigma} of its noise σ"
        );
    }
}
