//! The schedule certificate: a too-coarse grid is caught, a fine one passes, and a schedule of
//! equal gains is certified exactly like the fixed-gain controller.

use ctl::{Axis, AxisVar, Limits, Signal};
use design::synth::{Design, Meta, PlantPoint, SynthError, synthesize};
use nalgebra::{DMatrix, DVector};

const DESIGN: &str = r#"
ts = 0.01
integral = false
[weights]
q_p = 1.0
q_v = 0.0
r = 1.0e-6
[noise]
q_w = [[1.0]]
r_v = 1.0e-6
# The fast deadbeat-like loop without the (slow) input-disturbance estimate, so that the
# weak spots are the interpolated midpoints.
[estimator]
disturbance_model = false
"#;

/// x⁺ = 1.2 x + b(p) u with the input gain varying a hundredfold over p ∈ [0, 1] (think of a
/// payload changing the inertia): near-deadbeat gains K(p) ≈ 1.2/b(p) are far from linear in p.
fn plant(at: &[f64]) -> Result<PlantPoint, SynthError> {
    let b = 10f64.powf(2.0 * at[0]);
    let m = |v: f64| DMatrix::from_element(1, 1, v);
    Ok(PlantPoint {
        a_d: m(1.2),
        b_d: m(b),
        c_m: m(1.0),
        c_p: m(1.0),
        c_v: m(0.0),
        x0: DVector::zeros(1),
        u0: DVector::zeros(1),
        y0: DVector::zeros(1),
    })
}

fn meta() -> Meta {
    let s = |n: &str, u: &str| Signal {
        name: n.into(),
        unit: u.into(),
    };
    Meta {
        rig: "scalar test plant".into(),
        rig_digest: String::new(),
        digest: "0".into(),
        states: vec!["x".into()],
        inputs: vec![s("u", "V")],
        measurements: vec![s("y", "rad")],
        controlled: vec![s("tip1", "rad"), s("dtip1", "rad/s")],
        joint_angle_measurement: vec![0],
    }
}

fn limits() -> Limits {
    Limits {
        u_min: vec![-10.0],
        u_max: vec![10.0],
        joint_min: vec![-1.0],
        joint_max: vec![1.0],
        rate_max: vec![1.0],
        y_min: vec![-10.0],
        y_max: vec![10.0],
    }
}

fn run(grid: Vec<f64>) -> Result<design::synth::Synthesis, SynthError> {
    let design = Design::parse(DESIGN, "test-design.toml").unwrap();
    synthesize(
        &design,
        meta(),
        vec![Axis {
            var: AxisVar::Payload,
            grid,
        }],
        limits(),
        None,
        plant,
    )
}

#[test]
fn too_coarse_grid_is_caught_at_the_midpoint() {
    match run(vec![0.0, 1.0]) {
        Err(SynthError::Certificate { kind, at, rho, .. }) => {
            assert_eq!(kind, "midpoint");
            assert!(at.contains("payload=0.5000"), "{at}");
            assert!(rho > 1.0);
        }
        Err(e) => panic!("expected a certificate failure, got {e}"),
        Ok(s) => panic!(
            "a two-point grid passed with worst rho {}",
            s.artifact.worst_rho
        ),
    }
    // The message names the point.
    let msg = run(vec![0.0, 1.0]).unwrap_err().to_string();
    assert!(
        msg.contains("midpoint (payload=0.5000)") && msg.contains(">= 1"),
        "{msg}"
    );
}

#[test]
fn fine_grid_passes_and_every_grid_point_is_stable() {
    let grid: Vec<f64> = (0..=10).map(|k| k as f64 / 10.0).collect();
    let s = run(grid).unwrap();
    assert!(s.artifact.worst_rho < 1.0);
    assert_eq!(s.checked, 11 + 10);
    // The midpoints are the weak spots: the worst is one of them, above every grid point.
    assert!(s.worst_is_midpoint);
    assert!(
        s.artifact
            .points
            .iter()
            .all(|p| p.rho < s.artifact.worst_rho)
    );
    ctl::validate(&s.artifact).unwrap();
}

#[test]
fn equal_gains_everywhere_certify_as_the_fixed_gain_controller() {
    let design = Design::parse(DESIGN, "test-design.toml").unwrap();
    let flat = |_: &[f64]| plant(&[0.3]);
    let axes = vec![Axis {
        var: AxisVar::Payload,
        grid: vec![0.0, 0.5, 1.0],
    }];
    let s = synthesize(&design, meta(), axes, limits(), None, flat).unwrap();
    let single = synthesize(&design, meta(), vec![], limits(), None, flat).unwrap();
    let rho0 = single.artifact.points[0].rho;
    assert_eq!(s.artifact.points[1].k_c, single.artifact.points[0].k_c);
    assert!(
        (s.artifact.worst_rho - rho0).abs() <= 1e-12,
        "{} vs {rho0}",
        s.artifact.worst_rho
    );
}
