//! Offset-free tracking: the estimator's input-disturbance model (`[estimator]` of the design
//! file). On the 1DOF horizontal rig's linearisation, simulated with `ctl::Controller` in the
//! loop, a constant input disturbance leaves no steady-state error of the TRUE tip with the
//! disturbance model and integral action, and a bias without the disturbance model.

use design::lti::{closed_loop_matrix, spectral_radius};
use design::synth::rig::rig_plant;
use design::synth::{Design, PlantPoint, synth_rig};
use std::path::PathBuf;

fn configs(f: &str) -> PathBuf {
    PathBuf::from(format!("{}/../configs/{f}", env!("CARGO_MANIFEST_DIR")))
}

const RIG: &str = "rig1dof-horizontal.toml";
const PAYLOAD: f64 = 0.1;

/// The weights of `configs/design-1dof.toml` (copied so that tuning there does not move this
/// test) on a one-point schedule at the nominal payload, q_i raised so the loop settles fast.
fn design(estimator: &str) -> Design {
    let text = format!(
        r#"
ts = 0.001
integral = true
[weights]
q_p = 400.0
q_v = 1.0
q_i = 0.1
r = 1.0
[noise]
q_w = 1.0e-2
{estimator}
[[schedule.axes]]
var = "payload"
grid = [{PAYLOAD}]
[limits]
u_max = 10.0
"#
    );
    Design::parse(&text, "offset-free-test.toml").unwrap()
}

/// The true plant: the rig linearised at `payload`, sampled.
fn plant(payload: f64) -> PlantPoint {
    let rig = model::config::load_rig(&configs(RIG)).unwrap();
    let axes = vec![ctl::Axis {
        var: ctl::AxisVar::Payload,
        grid: vec![payload],
    }];
    rig_plant(&rig, &axes, &[payload], 1e-3).unwrap()
}

fn mv(m: &nalgebra::DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)] * x[c]).sum())
        .collect()
}

/// Runs x⁺ = x0 + A (x − x0) + B (u − u0 + d), y = y0 + C_m (x − x0) under the controller of
/// `art` (at the nominal payload) with tip reference `r`, from rest at the operating point, and
/// returns the true tip error c_p x − r over the last two samples.
fn steady_tip_error(art: &ctl::Artifact, p: &PlantPoint, d: f64, r: f64, steps: usize) -> [f64; 2] {
    let mut ctl = ctl::Controller::new(art).unwrap();
    ctl.set_payload(PAYLOAD).unwrap();
    let n = p.a_d.nrows();
    let mut dx = vec![0.0; n];
    let mut u = vec![0.0; p.b_d.ncols()];
    let mut err = [f64::NAN; 2];
    for k in 0..steps {
        let y: Vec<f64> = mv(&p.c_m, &dx)
            .iter()
            .zip(p.y0.iter())
            .map(|(a, b)| a + b)
            .collect();
        ctl.step(&y, &[r], &mut u).unwrap();
        let du: Vec<f64> = u
            .iter()
            .zip(p.u0.iter())
            .map(|(u, u0)| u - u0 + d)
            .collect();
        let ax = mv(&p.a_d, &dx);
        let bu = mv(&p.b_d, &du);
        dx = ax.iter().zip(&bu).map(|(a, b)| a + b).collect();
        let tip = mv(&p.c_p, &dx)[0] + (&p.c_p * &p.x0)[0];
        err[k % 2] = tip - r;
    }
    err
}

/// Samples for the loop of spectral radius `rho` to forget its initial state to 1e-13.
fn settle_steps(rho: f64) -> usize {
    assert!(rho < 1.0);
    ((1e-13f64).ln() / rho.ln()).ceil() as usize + 10
}

#[test]
fn disturbance_model_makes_the_true_tip_error_vanish_and_its_absence_leaves_a_bias() {
    let on = synth_rig(&configs(RIG), &design("")).unwrap().artifact;
    let off = synth_rig(
        &configs(RIG),
        &design("[estimator]\ndisturbance_model = false"),
    )
    .unwrap()
    .artifact;
    let p = plant(PAYLOAD);
    let (n, m) = (p.a_d.nrows(), p.b_d.ncols());
    assert_eq!(
        on.points[0].a_d.rows,
        n + m,
        "one disturbance state per input"
    );
    assert_eq!(off.points[0].a_d.rows, n);
    let (d, r) = (0.5, 0.1); // V at the input, rad of tip
    let steps = settle_steps(on.worst_rho.max(off.worst_rho));
    eprintln!(
        "worst rho on {} off {}, {steps} steps",
        on.worst_rho, off.worst_rho
    );
    let e_on = steady_tip_error(&on, &p, d, r, steps);
    let e_off = steady_tip_error(&off, &p, d, r, steps);
    eprintln!("steady true tip error: with disturbance model {e_on:?}, without {e_off:?}");
    assert!(e_on.iter().all(|e| e.abs() <= 1e-9), "{e_on:?}");
    assert!(e_off.iter().all(|e| e.abs() >= 1e-5), "{e_off:?}");
    // Without a disturbance the loop without the model is offset-free too: the bias is the
    // filter's, caused by the unmodelled input.
    let e_free = steady_tip_error(&off, &p, 0.0, r, steps);
    assert!(e_free.iter().all(|e| e.abs() <= 1e-9), "{e_free:?}");
}

#[test]
fn offset_free_under_a_twenty_percent_payload_mismatch() {
    let on = synth_rig(&configs(RIG), &design("")).unwrap().artifact;
    let p = plant(1.2 * PAYLOAD);
    let rho = {
        let pt = &on.points[0];
        let k = design::lti::ControllerMatrices {
            a_d: dm(&pt.a_d),
            b_d: dm(&pt.b_d),
            c_m: dm(&pt.c_m),
            c_p: dm(&pt.c_c).rows(0, 1).into_owned(),
            k_est: dm(&pt.k_est),
            k_c: dm(&pt.k_c),
            k_z: dm(&pt.k_z),
        };
        spectral_radius(&closed_loop_matrix(&p.a_d, &p.b_d, &p.c_m, &k).unwrap()).unwrap()
    };
    let e = steady_tip_error(&on, &p, 0.5, 0.1, settle_steps(rho));
    eprintln!("payload +20 %: rho {rho}, steady true tip error {e:?}");
    assert!(e.iter().all(|e| e.abs() <= 1e-9), "{e:?}");
}

fn dm(m: &ctl::Mat) -> nalgebra::DMatrix<f64> {
    nalgebra::DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

/// The certificate is the true plant's loop; the augmented model taken as the plant would
/// carry the disturbance's uncontrollable mode at z = 1.
#[test]
fn certificate_uses_the_true_plant_not_the_augmented_model() {
    let s = synth_rig(&configs(RIG), &design("")).unwrap();
    let pt = &s.artifact.points[0];
    let p = plant(PAYLOAD);
    let k = design::lti::ControllerMatrices {
        a_d: dm(&pt.a_d),
        b_d: dm(&pt.b_d),
        c_m: dm(&pt.c_m),
        c_p: dm(&pt.c_c).rows(0, 1).into_owned(),
        k_est: dm(&pt.k_est),
        k_c: dm(&pt.k_c),
        k_z: dm(&pt.k_z),
    };
    let true_loop = closed_loop_matrix(&p.a_d, &p.b_d, &p.c_m, &k).unwrap();
    let n = p.a_d.nrows();
    assert_eq!(true_loop.nrows(), n + (n + 1) + 1);
    let rho = spectral_radius(&true_loop).unwrap();
    assert!(
        (rho - pt.rho).abs() <= 1e-12 && rho < 1.0,
        "{rho} vs {}",
        pt.rho
    );
    let aug = spectral_radius(&closed_loop_matrix(&k.a_d, &k.b_d, &k.c_m, &k).unwrap()).unwrap();
    assert!(
        (aug - 1.0).abs() <= 1e-9,
        "augmented-plant loop radius {aug}"
    );
    // K_d = I: the control cancels the estimated disturbance at the input.
    assert_eq!(pt.k_c.get(0, n), 1.0);
    assert_eq!(s.artifact.states.last().unwrap(), "d_u1");
    assert_eq!(pt.x0[n], 0.0);
}

#[test]
fn estimator_table_is_validated() {
    let d = design("[estimator]\nq_d = [2.0e-6]");
    assert!(d.disturbance_model);
    assert_eq!(d.q_d, design::synth::PerItem::List(vec![2.0e-6]));
    for (extra, field) in [
        ("[estimator]\nq_d = -1.0", "estimator.q_d"),
        ("[estimator]\ndisturbance = true", "disturbance"),
        ("[estimator]\ndisturbance_model = 1", "disturbance_model"),
    ] {
        let text = format!("[weights]\nq_p = 1.0\nq_v = 1.0\nq_i = 1.0\nr = 1.0\n{extra}\n");
        let e = Design::parse(&text, "bad.toml").unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains(field), "{e}");
    }
    // One q_d per input: a 1DOF rig has one.
    let two = design("[estimator]\nq_d = [1.0e-6, 1.0e-6]");
    let e = synth_rig(&configs(RIG), &two).unwrap_err().to_string();
    assert!(e.contains("estimator.q_d"), "{e}");
}
