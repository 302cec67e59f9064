//! `cargo bench -p design --bench expm`: accuracy and speed of `design::lti::expm` (Higham 2005
//! Padé, scaling and squaring) beside nalgebra's `Matrix::exp` (Al-Mohy & Higham 2009), one row
//! per case. Accuracy is the relative error ‖E − E_ref‖₁/‖E_ref‖₁ against a closed form where one
//! exists; for the rig's augmented ZOH matrices (no closed form) against the exact structure of
//! exp([A B; 0 0]·T) (last rows [0 I]) and the group law ‖e^{M}e^{M} − e^{2M}‖₁/‖e^{2M}‖₁.

use nalgebra::DMatrix;
use std::time::Instant;

fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn rel(e: &DMatrix<f64>, r: &DMatrix<f64>) -> f64 {
    norm1(&(e - r)) / norm1(r)
}

fn median_us(mut f: impl FnMut(), reps: usize) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// e^{At} of ẍ + 2ζω ẋ + ω² x = 0 (ζ < 1): e^{−ζωt}[cos(ω_d t) I + sin(ω_d t)/ω_d (A + ζω I)].
fn oscillator(w: f64, z: f64, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
    let wd = w * (1.0 - z * z).sqrt();
    let id = DMatrix::<f64>::identity(2, 2);
    let r = ((&id * (wd * t).cos()) + (&a + &id * (z * w)) * ((wd * t).sin() / wd))
        * (-z * w * t).exp();
    (a * t, r)
}

/// V·diag(λ)·V⁻¹ with V = I + strictly upper part (exact inverse by back-substitution, unit
/// triangular, so V⁻¹ carries no rounding of a pivot) and its exponential V·diag(e^λ)·V⁻¹.
fn diagonalisable(lambda: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = lambda.len();
    let v = DMatrix::from_fn(n, n, |i, j| match i.cmp(&j) {
        std::cmp::Ordering::Equal => 1.0,
        std::cmp::Ordering::Less => 0.5 / (1 + j - i) as f64,
        _ => 0.0,
    });
    let vi = v.clone().try_inverse().expect("unit triangular");
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(lambda));
    let ed = d.map_diagonal(f64::exp);
    let ed = DMatrix::from_diagonal(&ed);
    (&v * d * &vi, &v * ed * &vi)
}

/// The augmented [A B; 0 0]·ts of a shipped rig at its nominal payload, and A's order.
fn rig_aug(file: &str, ts: f64) -> (DMatrix<f64>, usize) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/").to_string() + file;
    let rig = model::load_rig(std::path::Path::new(&path)).expect("rig");
    let op = model::OperatingPoint {
        theta: vec![0.0; rig.n_joints()],
        payload: 0.1,
    };
    let lin = model::linearize(&rig, &op).expect("linearize");
    let (n, m) = (lin.a.nrows(), lin.b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(&lin.a * ts));
    aug.view_mut((0, n), (n, m)).copy_from(&(&lin.b * ts));
    (aug, n)
}

/// (For scaling and squaring this is weak evidence: e^{2M} takes one squaring more of the same
/// scaled matrix, so it can hold exactly; the closed forms above are the real reference.)
/// The structural error of exp([A B; 0 0]·T): its last m rows must be exactly [0 I].
fn structure(e: &DMatrix<f64>, n: usize) -> f64 {
    let k = e.nrows();
    let mut worst = 0.0_f64;
    for i in n..k {
        for j in 0..k {
            let want = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((e[(i, j)] - want).abs());
        }
    }
    worst
}

fn group(f: impl Fn(&DMatrix<f64>) -> DMatrix<f64>, m: &DMatrix<f64>) -> f64 {
    let e = f(m);
    let e2 = f(&(m * 2.0));
    rel(&(&e * &e), &e2)
}

fn ours(m: &DMatrix<f64>) -> DMatrix<f64> {
    design::lti::expm(m).expect("expm")
}

fn theirs(m: &DMatrix<f64>) -> DMatrix<f64> {
    m.clone().exp()
}

fn row(name: &str, m: &DMatrix<f64>, err: impl Fn(&DMatrix<f64>) -> f64) {
    let reps = 2000;
    let t_ours = median_us(|| drop(std::hint::black_box(ours(m))), reps);
    let t_na = median_us(|| drop(std::hint::black_box(theirs(m))), reps);
    println!(
        "| {name} | {} | {:.1} | {:.2e} | {:.2e} | {t_ours:.2} | {t_na:.2} |",
        m.nrows(),
        norm1(m),
        err(&ours(m)),
        err(&theirs(m)),
    );
}

fn main() {
    println!("| case | n | ‖M‖₁ | error ours | error nalgebra | µs ours | µs nalgebra |");
    println!("|---|---|---|---|---|---|---|");
    for (w, z, t) in [
        (1.0, 0.0, 0.5),
        (1.0, 0.0, 100.0),
        (200.0, 0.02, 0.001),
        (200.0, 0.02, 0.1),
        (2000.0, 0.3, 0.01),
    ] {
        let (m, r) = oscillator(w, z, t);
        row(&format!("oscillator ω={w} ζ={z} t={t}"), &m, |e| {
            rel(e, &r)
        });
    }
    for l in [
        vec![-1.0, -2.0, -3.0, 0.5],
        vec![-1e3, -10.0, -0.1, 0.0, 1.0, 2.0],
        vec![-30.0, -5.0, -1.0, 0.0, 0.0, 0.2, 3.0, 5.0],
    ] {
        let (m, r) = diagonalisable(&l);
        row(&format!("V·diag{l:?}·V⁻¹"), &m, |e| rel(e, &r));
    }
    for file in ["rig1dof-horizontal.toml", "rig2dof-horizontal.toml"] {
        for ts in [1e-3, 1e-1] {
            let (m, n) = rig_aug(file, ts);
            row(
                &format!("{file} [A B; 0 0]·{ts}, last rows [0 I]"),
                &m,
                |e| structure(e, n),
            );
            println!(
                "| {file} [A B; 0 0]·{ts}, group law | {} | {:.1} | {:.2e} | {:.2e} | | |",
                m.nrows(),
                norm1(&m),
                group(ours, &m),
                group(theirs, &m)
            );
        }
    }
}
