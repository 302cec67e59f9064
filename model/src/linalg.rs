//! Small dense linear algebra: the allocation-free Cholesky solve used inside the simulation step, and a
//! generalised symmetric eigenproblem for frequencies.

use crate::ModelError;
use nalgebra::{DMatrix, DVector};

/// Solve A x = b in place for symmetric positive definite A (row-major n×n, only the lower triangle
/// read; overwritten by its Cholesky factor L, A = L Lᵀ). `b` becomes x. Returns false if A is not
/// positive definite. No allocation.
pub fn cholesky_solve_in_place(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    // Sizes of the modal arms (1DOF: 2..=6, 2DOF: 4..=12) get a loop the compiler fully unrolls.
    match n {
        1 => chol_fixed::<1>(a, b),
        2 => chol_fixed::<2>(a, b),
        3 => chol_fixed::<3>(a, b),
        4 => chol_fixed::<4>(a, b),
        5 => chol_fixed::<5>(a, b),
        6 => chol_fixed::<6>(a, b),
        7 => chol_fixed::<7>(a, b),
        8 => chol_fixed::<8>(a, b),
        9 => chol_fixed::<9>(a, b),
        10 => chol_fixed::<10>(a, b),
        11 => chol_fixed::<11>(a, b),
        12 => chol_fixed::<12>(a, b),
        _ => chol_any(a, b, n),
    }
}

/// Solves L Lᵀ x = b in place for a factor left in the lower triangle of `l` (row-major n × n) by a
/// successful [`cholesky_solve_in_place`]: a further right-hand side for the same matrix.
pub fn cholesky_resolve(l: &[f64], b: &mut [f64], n: usize) {
    for i in 0..n {
        let (done, rest) = b.split_at_mut(i);
        rest[0] = (rest[0] - dot(&l[i * n..i * n + i], done)) / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for (k, bk) in b.iter().enumerate().skip(i + 1) {
            s -= l[k * n + i] * bk;
        }
        b[i] = s / l[i * n + i];
    }
}

/// [`cholesky_solve_in_place`] for a size known at compile time (indexed loops: with N constant the
/// bounds checks vanish and the compiler unrolls them).
#[allow(clippy::needless_range_loop)]
fn chol_fixed<const N: usize>(a: &mut [f64], b: &mut [f64]) -> bool {
    let (rows, _) = a[..N * N].as_chunks_mut::<N>();
    let b: &mut [f64; N] = (&mut b[..N]).try_into().expect("b has N entries");
    let mut inv = [0.0; N];
    for j in 0..N {
        let mut d = rows[j][j];
        for k in 0..j {
            d -= rows[j][k] * rows[j][k];
        }
        // Positive and finite, in two compares (false for NaN too).
        if !(d > 0.0 && d < f64::INFINITY) {
            return false;
        }
        let d = d.sqrt();
        rows[j][j] = d;
        inv[j] = 1.0 / d;
        for i in j + 1..N {
            let mut s = rows[i][j];
            for k in 0..j {
                s -= rows[i][k] * rows[j][k];
            }
            rows[i][j] = s * inv[j];
        }
    }
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= rows[i][k] * b[k];
        }
        b[i] = s * inv[i];
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in i + 1..N {
            s -= rows[k][i] * b[k];
        }
        b[i] = s * inv[i];
    }
    true
}

/// [`cholesky_solve_in_place`] for any size.
fn chol_any(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    let (a, b) = (&mut a[..n * n], &mut b[..n]);
    for j in 0..n {
        // Rows 0..=j are final above row j; split so row j can be read while rows below are written.
        let (head, tail) = a.split_at_mut((j + 1) * n);
        let row_j = &mut head[j * n..j * n + j + 1];
        let (lj, djj) = row_j.split_at_mut(j);
        let d = djj[0] - dot(lj, lj);
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        djj[0] = d;
        let inv = 1.0 / d;
        let lj = &*lj;
        for row_i in tail.chunks_exact_mut(n) {
            let (li, rest) = row_i.split_at_mut(j);
            rest[0] = (rest[0] - dot(li, lj)) * inv;
        }
    }
    cholesky_resolve(a, b, n);
    true
}

/// Σ x_k y_k over the shorter of the two.
#[inline]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(p, q)| p * q).sum()
}

/// K v = λ M v for symmetric K and SPD M: eigenvalues ascending and M-orthonormal eigenvectors (columns).
pub fn gen_sym_eig(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), ModelError> {
    let n = m.nrows();
    let chol = m
        .clone()
        .cholesky()
        .ok_or_else(|| ModelError::Numeric("mass matrix is not positive definite".into()))?;
    let l = chol.l();
    let linv = l
        .clone()
        .try_inverse()
        .ok_or_else(|| ModelError::Numeric("singular Cholesky factor".into()))?;
    let c = &linv * k * linv.transpose();
    let c = (&c + c.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::new(c);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let lam: Vec<f64> = idx.iter().map(|&i| eig.eigenvalues[i]).collect();
    let mut v = DMatrix::zeros(n, n);
    let lt_inv = linv.transpose();
    for (c_out, &i) in idx.iter().enumerate() {
        let y: DVector<f64> = eig.eigenvectors.column(i).into_owned();
        v.set_column(c_out, &(&lt_inv * y));
    }
    Ok((lam, v))
}
