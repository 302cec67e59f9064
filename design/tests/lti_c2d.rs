//! Zero-order-hold sampling against closed forms.

use design::lti::{c2d, expm, poles};
use nalgebra::DMatrix;

/// Row-major matrix literal: `dmatrix![1.0, 2.0; 3.0, 4.0]` (nalgebra's macro needs a feature).
macro_rules! dmatrix {
    ($($($x:expr),+);+ $(;)?) => {{
        let rows: Vec<Vec<f64>> = vec![$(vec![$(($x)),+]),+];
        let (r, c) = (rows.len(), rows[0].len());
        nalgebra::DMatrix::from_row_iterator(r, c, rows.into_iter().flatten())
    }};
}

fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax()
}

#[test]
fn double_integrator_is_exact() {
    for &t in &[1e-4, 1e-3, 0.05, 1.0, 7.5] {
        let (a_d, b_d) = c2d(&dmatrix![0.0, 1.0; 0.0, 0.0], &dmatrix![0.0; 1.0], t).unwrap();
        let a_ref = dmatrix![1.0, t; 0.0, 1.0];
        let b_ref = dmatrix![t * t / 2.0; t];
        assert!(
            max_abs_diff(&a_d, &a_ref) <= 1e-12 * (1.0 + t),
            "T={t}: {a_d}"
        );
        assert!(
            max_abs_diff(&b_d, &b_ref) <= 1e-12 * (1.0 + t * t),
            "T={t}: {b_d}"
        );
    }
}

/// ẍ + 2ζω ẋ + ω² x = u, the closed-form response over one period.
fn oscillator_zoh(w: f64, zeta: f64, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let s = zeta * w;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let (e, c, sn) = ((-s * t).exp(), (wd * t).cos(), (wd * t).sin());
    let a = dmatrix![
        e * (c + s / wd * sn), e * sn / wd;
        -e * w * w / wd * sn, e * (c - s / wd * sn)
    ];
    let b = dmatrix![(1.0 - e * (c + s / wd * sn)) / (w * w); e * sn / wd];
    (a, b)
}

#[test]
fn damped_oscillator_is_exact() {
    // From a lightly damped bending mode at 1 ms to a stiff one over a long period (scaling
    // and squaring with s > 0).
    for &(w, zeta, t) in &[
        (2.0 * std::f64::consts::PI * 4.0, 0.005, 1e-3),
        (2.0 * std::f64::consts::PI * 40.0, 0.02, 1e-3),
        (3.0, 0.3, 0.1),
        (5.0, 0.1, 2.0),
        (50.0, 0.7, 0.2),
    ] {
        let a = dmatrix![0.0, 1.0; -w * w, -2.0 * zeta * w];
        let (a_d, b_d) = c2d(&a, &dmatrix![0.0; 1.0], t).unwrap();
        let (a_ref, b_ref) = oscillator_zoh(w, zeta, t);
        let da = max_abs_diff(&a_d, &a_ref) / a_ref.amax().max(1.0);
        let db = max_abs_diff(&b_d, &b_ref) / b_ref.amax();
        assert!(da <= 1e-12, "w={w} ζ={zeta} T={t}: A_d error {da:e}");
        assert!(db <= 1e-12, "w={w} ζ={zeta} T={t}: B_d error {db:e}");
    }
}

#[test]
fn poles_map_as_z_equals_exp_st() {
    // Block-diagonal continuous system: integrator, real pole, two oscillators.
    let mut a = DMatrix::zeros(6, 6);
    a[(1, 1)] = -20.0;
    for (k, (w, z)) in [(25.0f64, 0.01f64), (160.0, 0.05)].iter().enumerate() {
        let i = 2 + 2 * k;
        a[(i, i + 1)] = 1.0;
        a[(i + 1, i)] = -w * w;
        a[(i + 1, i + 1)] = -2.0 * z * w;
    }
    let ts = 1e-3;
    let (a_d, _) = c2d(&a, &DMatrix::from_element(6, 1, 1.0), ts).unwrap();
    let mut zd: Vec<_> = poles(&a_d).unwrap();
    let mut zc: Vec<_> = poles(&a).unwrap().iter().map(|s| (s * ts).exp()).collect();
    let key = |c: &nalgebra::Complex<f64>| {
        (c.re * 1e6).round() as i64 * 10_000_000 + (c.im * 1e6).round() as i64
    };
    zd.sort_by_key(key);
    zc.sort_by_key(key);
    for (d, c) in zd.iter().zip(&zc) {
        assert!((d - c).norm() <= 1e-12, "{d} vs {c}");
    }
}

#[test]
fn expm_of_rotation_generator_is_rotation() {
    for &phi in &[1e-3f64, 0.3, 2.0, 30.0] {
        let e = expm(&dmatrix![0.0, -phi; phi, 0.0]).unwrap();
        let r = dmatrix![phi.cos(), -phi.sin(); phi.sin(), phi.cos()];
        assert!(max_abs_diff(&e, &r) <= 1e-12 * phi.max(1.0), "φ={phi}: {e}");
    }
}

#[test]
fn expm_satisfies_group_law() {
    // e^{2M} = (e^M)²; exercises every Padé degree through the range of norms.
    for &s in &[1e-3, 0.1, 0.5, 1.5, 4.0, 20.0] {
        let m = dmatrix![0.1, 1.0, -0.3; -2.0, -0.4, 0.5; 0.2, 0.7, -1.0] * s;
        let e1 = expm(&m).unwrap();
        let e2 = expm(&(&m * 2.0)).unwrap();
        let rel = max_abs_diff(&e2, &(&e1 * &e1)) / e2.amax();
        assert!(rel <= 1e-12 * (1.0 + s), "scale {s}: {rel:e}");
    }
}

#[test]
fn bad_input_is_an_error() {
    assert!(c2d(&dmatrix![0.0, 1.0; 0.0, 0.0], &dmatrix![0.0; 1.0], 0.0).is_err());
    assert!(c2d(&dmatrix![0.0, 1.0; 0.0, 0.0], &dmatrix![0.0; 1.0; 2.0], 0.1).is_err());
    assert!(c2d(&dmatrix![f64::NAN, 1.0; 0.0, 0.0], &dmatrix![0.0; 1.0], 0.1).is_err());
    assert!(expm(&dmatrix![1.0, 2.0]).is_err());
}

/// A lightly damped mode sampled slowly (a non-normal argument of large norm) against the closed
/// form e^{At} = e^{−ζωt}[cos(ω_d t) I + sin(ω_d t)/ω_d (A + ζω I)]: the case where scaling and
/// squaring without a backward-error bound over-squares and loses digits.
#[test]
fn expm_of_a_damped_oscillator_matches_its_closed_form() {
    for &(w, z, t) in &[
        (200.0f64, 0.02f64, 0.1f64),
        (2000.0, 0.3, 0.01),
        (1.0, 0.0, 100.0),
    ] {
        let a = dmatrix![0.0, 1.0; -w * w, -2.0 * z * w];
        let wd = w * (1.0 - z * z).sqrt();
        let id = nalgebra::DMatrix::<f64>::identity(2, 2);
        let r = (&id * (wd * t).cos() + (&a + &id * (z * w)) * ((wd * t).sin() / wd))
            * (-z * w * t).exp();
        let e = expm(&(&a * t)).unwrap();
        let rel = max_abs_diff(&e, &r) / r.amax();
        assert!(rel <= 1e-13, "ω={w} ζ={z} t={t}: {rel:e}");
    }
}

#[test]
fn expm_that_overflows_is_an_error() {
    assert!(expm(&dmatrix![800.0, 0.0; 0.0, 1.0]).is_err());
    assert!(
        expm(&nalgebra::DMatrix::<f64>::zeros(0, 0))
            .unwrap()
            .is_empty()
    );
}
