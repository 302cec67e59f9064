//! The matrix exponential e^M by scaling and squaring with Padé approximants
//! (Higham, "The scaling and squaring method for the matrix exponential revisited", SIAM J.
//! Matrix Anal. Appl. 26(4), 2005, Algorithm 2.3).
//!
//! r_m(M) = [q_m(M)]⁻¹ p_m(M) with p_m(M) = V + U, q_m(M) = V − U (U the odd, V the even part);
//! for ‖M‖₁ ≤ θ_m the degree m ∈ {3, 5, 7, 9} is used directly, otherwise M is scaled by 2^−s
//! so that ‖M/2^s‖₁ ≤ θ₁₃, r₁₃ evaluated and the result squared s times.

use super::{LtiError, check};
use nalgebra::DMatrix;

const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];
/// θ_m of Higham's Table 2.3: the largest ‖M‖₁ for which r_m meets unit roundoff in double.
/// (Digits as published.)
#[allow(clippy::excessive_precision)]
const THETA: [(usize, f64); 4] = [
    (3, 1.495585217958292e-2),
    (5, 2.539398330063230e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
];
const THETA13: f64 = 5.371920351148152;

fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// U and V of the low-degree approximants: U = M Σ b_{2k+1} M^{2k}, V = Σ b_{2k} M^{2k}.
fn pade_low(m: &DMatrix<f64>, b: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = m.nrows();
    let m2 = m * m;
    let mut power = DMatrix::identity(n, n);
    let mut u = DMatrix::zeros(n, n);
    let mut v = DMatrix::zeros(n, n);
    for k in 0..b.len() / 2 {
        if k > 0 {
            power = &power * &m2;
        }
        u += &power * b[2 * k + 1];
        v += &power * b[2 * k];
    }
    (m * u, v)
}

/// U and V of r₁₃, with the six-multiplication evaluation of Higham's eq. (2.4)/(2.5).
fn pade13(m: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = m.nrows();
    let b = &B13;
    let id = DMatrix::<f64>::identity(n, n);
    let m2 = m * m;
    let m4 = &m2 * &m2;
    let m6 = &m4 * &m2;
    let inner_u = &m6 * (&m6 * b[13] + &m4 * b[11] + &m2 * b[9]);
    let u = m * (inner_u + &m6 * b[7] + &m4 * b[5] + &m2 * b[3] + &id * b[1]);
    let inner_v = &m6 * (&m6 * b[12] + &m4 * b[10] + &m2 * b[8]);
    let v = inner_v + &m6 * b[6] + &m4 * b[4] + &m2 * b[2] + &id * b[0];
    (u, v)
}

/// e^M of a square real matrix.
pub fn expm(m: &DMatrix<f64>) -> Result<DMatrix<f64>, LtiError> {
    let n = m.nrows();
    check(m, "expm argument", n, n)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let norm = norm1(m);
    let solve = |u: DMatrix<f64>, v: DMatrix<f64>| -> Result<DMatrix<f64>, LtiError> {
        (&v - &u).lu().solve(&(&v + &u)).ok_or(LtiError::Singular {
            what: "Padé denominator q_m(M)",
        })
    };
    for &(deg, theta) in &THETA {
        if norm <= theta {
            let b: &[f64] = match deg {
                3 => &B3,
                5 => &B5,
                7 => &B7,
                _ => &B9,
            };
            let (u, v) = pade_low(m, b);
            return solve(u, v);
        }
    }
    let s = (norm / THETA13).log2().ceil().max(0.0) as i32;
    let scaled = m * 2f64.powi(-s);
    let (u, v) = pade13(&scaled);
    let mut r = solve(u, v)?;
    for _ in 0..s {
        r = &r * &r;
    }
    Ok(r)
}
