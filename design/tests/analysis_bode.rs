//! The open-loop plant's frequency response: the DC gain −C A⁻¹ B where A is invertible, the
//! integrator's −20 dB/decade and −90° where it is not, and an independent real solve.

use design::analysis::{Plant, PlantArgs, response};
use design::cmd::bode::{BodeArgs, compute};
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

fn args(rig: &str, input: &str, output: &str) -> BodeArgs {
    BodeArgs {
        plant: PlantArgs::rig(cfg(rig)),
        input: input.into(),
        output: output.into(),
        wmin: None,
        wmax: None,
        points: 200,
        output_file: None,
        json: false,
    }
}

#[test]
fn dc_gain_of_a_stiff_plant_is_minus_c_a_inverse_b() {
    // Hanging down (θ1 = −1.5 rad) gravity makes the joint a spring: A is invertible.
    let mut a = args("rig1dof-vertical.toml", "u1", "sg1_1");
    a.plant.at.theta1 = -1.5;
    // Far below the slowest pole (the overdamped pendulum, ≈ 0.15 rad/s).
    a.wmin = Some(1e-8);
    let (plant, d) = compute(&a).unwrap();
    let ss = plant.ss();
    let o = plant.output("sg1_1").unwrap();
    let dc = -(ss.c.rows(o, 1) * ss.a.clone().lu().solve(&ss.b).unwrap())[(0, 0)];
    assert!(dc.abs() > 0.0);
    let rel = (d.mag[0] - dc.abs()) / dc.abs();
    assert!(
        rel.abs() < 1e-6,
        "|G(j·1e-8)| = {} vs |−CA⁻¹B| = {}",
        d.mag[0],
        dc
    );
    // The phase is that of the sign of the DC gain.
    let want = if dc > 0.0 { 0.0 } else { 180.0 };
    let got = design::plot::wrap_deg(d.phase_deg[0] - want);
    assert!(got.abs() < 1e-3, "phase {} vs {want}", d.phase_deg[0]);
}

#[test]
fn the_hub_integrator_gives_minus_20_db_per_decade_and_minus_90_degrees() {
    let mut a = args("rig1dof-horizontal.toml", "u1", "tip1");
    a.wmin = Some(1e-4);
    let (_, d) = compute(&a).unwrap();
    let (w0, w1) = (d.omega[0], d.omega[3]);
    let (g0, g1) = (d.mag[0] * w0, d.mag[3] * w1);
    assert!(w1 > 1.1 * w0);
    assert!(
        (g0 - g1).abs() < 1e-4 * g0,
        "ω|G| = {g0} at {w0}, {g1} at {w1}"
    );
    assert!((d.phase_deg[0] + 90.0).abs() < 0.05, "{}", d.phase_deg[0]);
}

#[test]
fn the_response_agrees_with_a_real_block_solve() {
    let plant = Plant::load(&PlantArgs::rig(cfg("rig2dof-horizontal.toml"))).unwrap();
    let ss = plant.ss();
    let (i, o) = (plant.input("u2").unwrap(), plant.output("tip1").unwrap());
    let n = ss.states();
    for w in [0.7, 35.0, 410.0] {
        // (jωI − A)(x_r + j x_i) = b ⇔ [−A −ωI; ωI −A][x_r; x_i] = [b; 0].
        let mut m = DMatrix::zeros(2 * n, 2 * n);
        m.view_mut((0, 0), (n, n)).copy_from(&(-&ss.a));
        m.view_mut((n, n), (n, n)).copy_from(&(-&ss.a));
        m.view_mut((0, n), (n, n))
            .copy_from(&(DMatrix::identity(n, n) * -w));
        m.view_mut((n, 0), (n, n))
            .copy_from(&(DMatrix::identity(n, n) * w));
        let mut rhs = DMatrix::zeros(2 * n, 1);
        rhs.view_mut((0, 0), (n, 1)).copy_from(&ss.b.column(i));
        let x = m.lu().solve(&rhs).unwrap();
        let c = ss.c.row(o);
        let (gr, gi) = ((c * x.rows(0, n))[(0, 0)], (c * x.rows(n, n))[(0, 0)]);
        let g = response::siso(&ss, i, o, &[w])[0];
        assert!(
            (g.re - gr).abs() + (g.im - gi).abs() < 1e-9 * gr.hypot(gi),
            "ω = {w}: {g} vs {gr}{gi:+}i"
        );
    }
}

#[test]
fn an_unknown_output_is_named_with_the_known_ones() {
    let e = compute(&args("rig1dof-horizontal.toml", "u1", "tip9"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("tip9") && e.contains("pot1") && e.contains("dtip1"),
        "{e}"
    );
    let mut a = args("rig1dof-horizontal.toml", "u1", "tip1");
    a.wmin = Some(10.0);
    a.wmax = Some(1.0);
    let e = compute(&a).unwrap_err().to_string();
    assert!(e.contains("--wmax"), "{e}");
}
