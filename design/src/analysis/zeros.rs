//! Transmission zeros: the finite s where the Rosenbrock system matrix
//! P(s) = [A − sI  B; C  D] loses rank (its normal rank).
//!
//! Emami-Naeini and Van Dooren, "Computation of zeros of linear multivariable systems",
//! Automatica 18 (1982): orthogonal reductions (SVD rank decisions) strip the infinite zeros
//! from (A, B, C, D) and from its dual until D has full row (then column) rank; a last column
//! compression of [C D] leaves a square pencil (A_f, B_f) with B_f invertible, whose
//! eigenvalues B_f⁻¹A_f are the finite zeros. Only orthogonal transformations touch the data,
//! so the zeros are as accurate as the model (no polynomial coefficients, no cancellation of
//! pole–zero pairs); a diagonal balancing of A first keeps the rank decisions scale-free.

use super::{AnalysisError, Ss};
use nalgebra::{Complex, DMatrix};

/// The finite transmission zeros of `ss`, sorted by real part then imaginary part.
pub fn zeros(ss: &Ss) -> Result<Vec<Complex<f64>>, AnalysisError> {
    let (a, b, c, d) = balanced(ss);
    let norm = stack(&a, &b, &c, &d).norm();
    if norm == 0.0 {
        return Ok(Vec::new());
    }
    let dims = (a.nrows() + b.ncols().max(c.nrows())) as f64;
    let tol = 10.0 * dims * f64::EPSILON * norm;
    let (a, b, c, d) = reduce(a, b, c, d, tol)?;
    let (a, b, c, d) = reduce(
        a.transpose(),
        c.transpose(),
        b.transpose(),
        d.transpose(),
        tol,
    )?;
    let nf = a.nrows();
    if nf == 0 {
        return Ok(Vec::new());
    }
    // Compress the columns of [C D] to [0 D_f]: then the first nf columns of [A B]·W against
    // [I 0]·W are the pencil of the finite zeros.
    let m = b.ncols();
    let mut cd = DMatrix::zeros(c.nrows(), nf + m);
    cd.view_mut((0, 0), (c.nrows(), nf)).copy_from(&c);
    cd.view_mut((0, nf), (c.nrows(), m)).copy_from(&d);
    let (w, rank) = right_compress(&cd, tol)?;
    if rank == 0 && c.nrows() > 0 {
        return Ok(Vec::new());
    }
    let mut ab = DMatrix::zeros(nf, nf + m);
    ab.view_mut((0, 0), (nf, nf)).copy_from(&a);
    ab.view_mut((0, nf), (nf, m)).copy_from(&b);
    let af = (&ab * &w).view((0, 0), (nf, nf)).into_owned();
    let bf = w.view((0, 0), (nf, nf)).into_owned();
    let x = bf
        .clone()
        .lu()
        .solve(&af)
        .ok_or_else(|| AnalysisError::Numeric("zeros: the final pencil is singular".into()))?;
    let mut z = crate::lti::poles(&x)?;
    // Exact conjugate pairs (the eigen solver's are equal only to rounding).
    for p in &mut z {
        if p.im.abs() <= 1e-12 * p.norm() {
            p.im = 0.0;
        }
    }
    z.sort_by(|p, q| p.re.total_cmp(&q.re).then(p.im.total_cmp(&q.im)));
    Ok(z)
}

/// A zero with its classification and how well it satisfies its definition.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Zero {
    pub re: f64,
    pub im: f64,
    /// Non-minimum phase: in the open right half plane.
    pub nmp: bool,
    /// σ_min(P(z))/σ_max(P(z)) of the Rosenbrock matrix: ≈ 1e-16…1e-10 at a true zero.
    pub residual: f64,
}

/// [`zeros`] classified: non-minimum phase when Re z > 1e-8·ρ(A) (the rounding level of the
/// zeros; a zero on the axis, such as one cancelling the hub integrator, is minimum phase).
pub fn classified(ss: &Ss) -> Result<Vec<Zero>, AnalysisError> {
    let scale = crate::lti::spectral_radius(&ss.a)?.max(f64::MIN_POSITIVE);
    Ok(zeros(ss)?
        .into_iter()
        .map(|z| Zero {
            re: z.re,
            im: z.im,
            nmp: z.re > 1e-8 * scale,
            residual: rosenbrock_residual(ss, z),
        })
        .collect())
}

/// σ_min/σ_max of P(s) = [A − sI  B; C  D] of the balanced system (scale-free; for a
/// non-square P, the min(n+p, n+m)-th singular value: its normal-rank part).
pub fn rosenbrock_residual(ss: &Ss, s: Complex<f64>) -> f64 {
    let (a, b, c, d) = balanced(ss);
    let ss = &Ss { a, b, c, d };
    let (n, m, p) = (ss.states(), ss.inputs(), ss.outputs());
    let q = DMatrix::from_fn(n + p, n + m, |i, j| {
        let v = if i < n && j < n {
            ss.a[(i, j)]
        } else if i < n {
            ss.b[(i, j - n)]
        } else if j < n {
            ss.c[(i - n, j)]
        } else {
            ss.d[(i - n, j - n)]
        };
        let mut v = Complex::new(v, 0.0);
        if i == j && i < n {
            v -= s;
        }
        v
    });
    let sv = q.singular_values();
    let k = (n + p).min(n + m);
    let max = sv.iter().copied().fold(0.0, f64::max);
    let mut sorted: Vec<f64> = sv.iter().copied().collect();
    sorted.sort_by(|a, b| b.total_cmp(a));
    if max == 0.0 || k == 0 {
        return 0.0;
    }
    sorted[k - 1] / max
}

/// The diagonal T (powers of 2) of Osborne's iteration that balances the off-diagonal row and
/// column norms of T⁻¹AT: states of very different scales (a stiff FEM model's positions and
/// rates) become comparable, which the rank decisions and iterations need.
pub fn osborne(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut a = a.clone();
    let mut t = vec![1.0; n];
    for _ in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let col: f64 = (0..n).filter(|&k| k != i).map(|k| a[(k, i)].abs()).sum();
            let row: f64 = (0..n).filter(|&k| k != i).map(|k| a[(i, k)].abs()).sum();
            if col == 0.0 || row == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut cc, mut rr) = (col, row);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * (col + row) {
                changed = true;
                t[i] *= f;
                for k in 0..n {
                    a[(k, i)] *= f;
                    a[(i, k)] /= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    t
}

type Quad = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

fn stack(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, d: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
    let mut s = DMatrix::zeros(n + p, n + m);
    s.view_mut((0, 0), (n, n)).copy_from(a);
    s.view_mut((0, n), (n, m)).copy_from(b);
    s.view_mut((n, 0), (p, n)).copy_from(c);
    s.view_mut((n, n), (p, m)).copy_from(d);
    s
}

/// T⁻¹AT, T⁻¹B, CT with T = diag([`osborne`]), then unit-norm columns of B and rows of C:
/// neither a state similarity nor input/output scaling moves a zero.
fn balanced(ss: &Ss) -> Quad {
    let t = osborne(&ss.a);
    let (mut a, mut b, mut c, mut d) = (ss.a.clone(), ss.b.clone(), ss.c.clone(), ss.d.clone());
    let n = a.nrows();
    for i in 0..n {
        for k in 0..n {
            a[(k, i)] *= t[i] / t[k];
        }
        b.row_mut(i).scale_mut(1.0 / t[i]);
        c.column_mut(i).scale_mut(t[i]);
    }
    for j in 0..b.ncols() {
        let s = b.column(j).norm();
        if s > 0.0 {
            b.column_mut(j).scale_mut(1.0 / s);
            d.column_mut(j).scale_mut(1.0 / s);
        }
    }
    for i in 0..c.nrows() {
        let s = c.row(i).norm();
        if s > 0.0 {
            c.row_mut(i).scale_mut(1.0 / s);
            d.row_mut(i).scale_mut(1.0 / s);
        }
    }
    (a, b, c, d)
}

/// The SVD of `m` or an error instead of nalgebra's panic on non-convergence.
fn svd(m: DMatrix<f64>) -> Result<nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>, AnalysisError> {
    let mut s = nalgebra::SVD::try_new_unordered(m, true, true, f64::EPSILON, 10_000)
        .ok_or_else(|| AnalysisError::Numeric("zeros: SVD did not converge".into()))?;
    if s.singular_values.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::Numeric(
            "zeros: non-finite singular value".into(),
        ));
    }
    s.sort_by_singular_values();
    Ok(s)
}

/// A full orthogonal U (rows×rows) with Uᵀm = [R; 0], R of full row rank, and that rank.
fn left_compress(m: &DMatrix<f64>, tol: f64) -> Result<(DMatrix<f64>, usize), AnalysisError> {
    let r = m.nrows();
    if r == 0 {
        return Ok((DMatrix::zeros(0, 0), 0));
    }
    // Padding with r zero columns makes the SVD return all r left singular vectors.
    let mut pad = DMatrix::zeros(r, m.ncols() + r);
    pad.view_mut((0, 0), (r, m.ncols())).copy_from(m);
    let s = svd(pad)?;
    let rank = s.singular_values.iter().filter(|&&v| v > tol).count();
    Ok((s.u.unwrap_or_else(|| DMatrix::identity(r, r)), rank))
}

/// A full orthogonal V (cols×cols) with m·V = [0 S], S of full column rank (the null space
/// first), and that rank.
fn right_compress(m: &DMatrix<f64>, tol: f64) -> Result<(DMatrix<f64>, usize), AnalysisError> {
    let k = m.ncols();
    if k == 0 {
        return Ok((DMatrix::zeros(0, 0), 0));
    }
    let mut pad = DMatrix::zeros(m.nrows() + k, k);
    pad.view_mut((0, 0), (m.nrows(), k)).copy_from(m);
    let s = svd(pad)?;
    let rank = s.singular_values.iter().filter(|&&v| v > tol).count();
    let vt = s.v_t.unwrap_or_else(|| DMatrix::identity(k, k));
    // Rows of vᵀ: the row space first (descending σ); reorder to null space first.
    let order: Vec<usize> = (rank..k).chain(0..rank).collect();
    Ok((DMatrix::from_fn(k, k, |i, j| vt[(order[j], i)]), rank))
}

/// REDUCE of Emami-Naeini & Van Dooren: the system (with the same finite zeros) whose D has full
/// row rank, the infinite zeros and the zero outputs removed.
fn reduce(
    mut a: DMatrix<f64>,
    mut b: DMatrix<f64>,
    mut c: DMatrix<f64>,
    mut d: DMatrix<f64>,
    tol: f64,
) -> Result<Quad, AnalysisError> {
    loop {
        let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
        if n == 0 {
            return Ok((a, b, c, d));
        }
        let (u, sigma) = left_compress(&d, tol)?;
        if p > 0 {
            d = u.transpose() * &d;
            c = u.transpose() * &c;
        }
        if sigma == p {
            return Ok((a, b, c, d));
        }
        let ctilde = c.rows(sigma, p - sigma).into_owned();
        let (v, rho) = right_compress(&ctilde, tol)?;
        let nu = n - rho;
        if rho == 0 {
            // The remaining outputs are identically zero: drop them.
            return Ok((
                a,
                b,
                c.rows(0, sigma).into_owned(),
                d.rows(0, sigma).into_owned(),
            ));
        }
        if nu == 0 {
            return Ok((
                DMatrix::zeros(0, 0),
                DMatrix::zeros(0, m),
                DMatrix::zeros(sigma, 0),
                d.rows(0, sigma).into_owned(),
            ));
        }
        // M = blkdiag(Vᵀ, I_σ)·[A B; C̄ D̄]·blkdiag(V, I_m).
        let cbar = c.rows(0, sigma).into_owned();
        let dbar = d.rows(0, sigma).into_owned();
        let at = v.transpose() * &a * &v;
        let bt = v.transpose() * &b;
        let ct = &cbar * &v;
        let mm = stack(&at, &bt, &ct, &dbar);
        a = mm.view((0, 0), (nu, nu)).into_owned();
        b = mm.view((0, n), (nu, m)).into_owned();
        c = mm.view((nu, 0), (rho + sigma, nu)).into_owned();
        d = mm.view((nu, n), (rho + sigma, m)).into_owned();
    }
}
