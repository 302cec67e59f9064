//! Transmission zeros: exact on hand-built systems, invariant under a similarity transform, and
//! the 1DOF tip's non-minimum-phase zero converging to the Euler–Bernoulli closed form.

use design::analysis::{Plant, PlantArgs, Ss, beam_zero, zeros};
use nalgebra::{Complex, DMatrix};
use std::path::{Path, PathBuf};

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

/// The controllable canonical form of num(s)/den(s) (den monic, coefficients highest first).
fn canonical(num: &[f64], den: &[f64]) -> Ss {
    let n = den.len() - 1;
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        a[(n - 1, j)] = -den[n - j];
    }
    let mut b = DMatrix::zeros(n, 1);
    b[(n - 1, 0)] = 1.0;
    let mut c = DMatrix::zeros(1, n);
    for (k, v) in num.iter().rev().enumerate() {
        c[(0, k)] = *v;
    }
    Ss::new(a, b, c, None).unwrap()
}

fn assert_zeros(got: &[Complex<f64>], want: &[Complex<f64>], tol: f64) {
    assert_eq!(got.len(), want.len(), "zeros {got:?}, expected {want:?}");
    for w in want {
        let best = got
            .iter()
            .map(|g| (g - w).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(best <= tol * w.norm().max(1.0), "{w} not among {got:?}");
    }
}

fn re(v: f64) -> Complex<f64> {
    Complex::new(v, 0.0)
}

#[test]
fn siso_zeros_of_a_known_transfer_function_are_found() {
    // (s − 1)(s + 3) = s² + 2s − 3 over (s + 1)(s + 2)(s + 4) = s³ + 7s² + 14s + 8.
    let ss = canonical(&[1.0, 2.0, -3.0], &[1.0, 7.0, 14.0, 8.0]);
    assert_zeros(&zeros::zeros(&ss).unwrap(), &[re(1.0), re(-3.0)], 1e-12);
    // s² + 2s + 5 (zeros −1 ± 2i) over a fourth-order denominator: relative degree 2.
    let ss = canonical(&[1.0, 2.0, 5.0], &[1.0, 3.0, 5.0, 7.0, 2.0]);
    let z = zeros::zeros(&ss).unwrap();
    assert_zeros(
        &z,
        &[Complex::new(-1.0, 2.0), Complex::new(-1.0, -2.0)],
        1e-12,
    );
    let c = zeros::classified(&ss).unwrap();
    assert!(c.iter().all(|z| !z.nmp));
}

#[test]
fn a_feedthrough_and_a_mimo_block_diagonal_plant() {
    // (s + 5)/(s + 1) = 1 + 4/(s + 1): one zero at −5 from D ≠ 0.
    let ss = Ss::new(
        DMatrix::from_element(1, 1, -1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 4.0),
        Some(DMatrix::from_element(1, 1, 1.0)),
    )
    .unwrap();
    assert_zeros(&zeros::zeros(&ss).unwrap(), &[re(-5.0)], 1e-12);
    // diag((s − 2)/((s+1)(s+3)), (s + 4)/((s+2)(s+5))): the zeros of both channels.
    let g1 = canonical(&[1.0, -2.0], &[1.0, 4.0, 3.0]);
    let g2 = canonical(&[1.0, 4.0], &[1.0, 7.0, 10.0]);
    let mut a = DMatrix::zeros(4, 4);
    a.view_mut((0, 0), (2, 2)).copy_from(&g1.a);
    a.view_mut((2, 2), (2, 2)).copy_from(&g2.a);
    let mut b = DMatrix::zeros(4, 2);
    b.view_mut((0, 0), (2, 1)).copy_from(&g1.b);
    b.view_mut((2, 1), (2, 1)).copy_from(&g2.b);
    let mut c = DMatrix::zeros(2, 4);
    c.view_mut((0, 0), (1, 2)).copy_from(&g1.c);
    c.view_mut((1, 2), (1, 2)).copy_from(&g2.c);
    let mimo = Ss::new(a, b, c, None).unwrap();
    assert_zeros(&zeros::zeros(&mimo).unwrap(), &[re(2.0), re(-4.0)], 1e-12);
    let z = zeros::classified(&mimo).unwrap();
    assert_eq!(z.iter().filter(|z| z.nmp).count(), 1);
    // A tall plant (both states measured) has no transmission zero at all.
    let tall = Ss::new(g1.a.clone(), g1.b.clone(), DMatrix::identity(2, 2), None).unwrap();
    assert!(zeros::zeros(&tall).unwrap().is_empty());
}

#[test]
fn zeros_are_invariant_under_a_state_similarity() {
    let plant = Plant::load(&PlantArgs::rig(cfg("rig2dof-horizontal.toml"))).unwrap();
    let (ss, _) = plant.ss_of(design::analysis::OutputSet::Tips);
    let z0 = zeros::zeros(&ss).unwrap();
    assert!(!z0.is_empty());
    let n = ss.states();
    // A well-conditioned dense T: I + a small deterministic perturbation, with scaled states.
    let t = DMatrix::from_fn(n, n, |i, j| {
        let off = 0.3 * (((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.5);
        (if i == j { 1.0 + i as f64 * 0.5 } else { 0.0 }) + off
    });
    let ti = t.clone().try_inverse().unwrap();
    let moved = Ss::new(&ti * &ss.a * &t, &ti * &ss.b, &ss.c * &t, None).unwrap();
    let z1 = zeros::zeros(&moved).unwrap();
    assert_zeros(&z1, &z0, 1e-7);
    // At a zero the Rosenbrock matrix loses rank to rounding; points off the zeros are far from it.
    let z = zeros::classified(&ss).unwrap();
    let at_zeros = z.iter().map(|z| z.residual).fold(0.0, f64::max);
    let away = [
        Complex::new(z0[0].re + 10.0, 3.0),
        Complex::new(1.0, 1.0),
        Complex::new(10.0, 50.0),
    ]
    .iter()
    .map(|&s| zeros::rosenbrock_residual(&ss, s))
    .fold(f64::INFINITY, f64::min);
    assert!(
        at_zeros < 1e-3 * away,
        "at the zeros {at_zeros:e}, away {away:e}"
    );
}

/// A copy of the shipped configs with every link's modal damping set to 0 (the closed form is
/// undamped), in a fresh temporary directory.
fn undamped_rig(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flexarm-zeros-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["params.toml", "rig1dof-horizontal.toml"] {
        let mut text = std::fs::read_to_string(cfg(f)).unwrap();
        if f == "params.toml" {
            text = text
                .lines()
                .map(|l| {
                    if l.starts_with("damping = [") {
                        "damping = [0.0]".to_string()
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
            assert!(text.contains("damping = [0.0]"));
        }
        std::fs::write(dir.join(f), text).unwrap();
    }
    dir.join("rig1dof-horizontal.toml")
}

fn first_nmp(args: &PlantArgs) -> f64 {
    let plant = Plant::load(args).unwrap();
    let (u, y) = (plant.input("u1").unwrap(), plant.output("tip1").unwrap());
    let z = zeros::classified(&plant.ss().channel(u, y)).unwrap();
    z.iter()
        .filter(|z| z.nmp && z.im == 0.0)
        .map(|z| z.re)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn tip_zero_of_the_1dof_link_converges_to_the_closed_form() {
    let rig = undamped_rig("converge");
    let b = &model::load_rig(&rig).unwrap().links[0].beam;
    let exact = beam_zero::tip_zeros(b.length, b.ei(), b.rho_a(), 1)[0];
    let err = |args: PlantArgs| (first_nmp(&args) - exact).abs() / exact;
    let modes: Vec<f64> = (1..=5)
        .map(|m| {
            err(PlantArgs {
                modes: Some(m),
                ..PlantArgs::rig(&rig)
            })
        })
        .collect();
    let fem: Vec<f64> = [2, 5, 10, 20]
        .iter()
        .map(|&e| {
            err(PlantArgs {
                elements: Some(e),
                ..PlantArgs::rig(&rig)
            })
        })
        .collect();
    eprintln!("closed form {exact} rad/s; relative error by modes {modes:?}, by elements {fem:?}");
    // One mode is a poor model of the zero; five and the FEM meshes are within 0.5 %.
    assert!(modes[0] > 0.05, "{modes:?}");
    assert!(modes[4] < 0.005 && modes[4] < modes[0] / 10.0, "{modes:?}");
    assert!(fem[3] < 0.005 && fem[3] <= fem[0], "{fem:?}");
    // The payload (a point mass, at rest in the zero dynamics) does not move the zero.
    let light = first_nmp(&fem10_at(&rig, 0.0));
    let heavy = first_nmp(&fem10_at(&rig, 0.3));
    assert!((light - heavy).abs() < 1e-4 * exact, "{light} vs {heavy}");
    std::fs::remove_dir_all(rig.parent().unwrap()).ok();
}

#[test]
fn the_shipped_damping_shifts_the_zero_pair() {
    // With the database's ζ = 0.6…1 % the ± pair is no longer symmetric: the NMP zero moves up.
    let exact = {
        let b = &model::load_rig(&cfg("rig1dof-horizontal.toml"))
            .unwrap()
            .links[0]
            .beam;
        beam_zero::tip_zeros(b.length, b.ei(), b.rho_a(), 1)[0]
    };
    let damped = first_nmp(&PlantArgs {
        elements: Some(20),
        ..PlantArgs::rig(cfg("rig1dof-horizontal.toml"))
    });
    assert!(damped > exact * 1.01, "{damped} vs {exact}");
}

#[test]
fn unknown_signals_and_sizes_are_named() {
    let plant = Plant::load(&PlantArgs::rig(cfg("rig1dof-horizontal.toml"))).unwrap();
    let e = plant.output("tip3").unwrap_err().to_string();
    assert!(
        e.contains("tip3") && e.contains("tip1") && e.contains("sg1_2"),
        "{e}"
    );
    let e = plant.input("u2").unwrap_err().to_string();
    assert!(e.contains("u2") && e.contains("u1"), "{e}");
    let e = Plant::load(&PlantArgs {
        modes: Some(9),
        ..PlantArgs::rig(cfg("rig1dof-horizontal.toml"))
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("--modes") && e.contains('9'), "{e}");
}

/// The rig at `kg` with a 10-element FEM beam.
fn fem10_at(rig: &std::path::Path, kg: f64) -> PlantArgs {
    let mut a = PlantArgs {
        elements: Some(10),
        ..PlantArgs::rig(rig)
    };
    a.at.payload = Some(kg);
    a
}
