//! Small dense kernels for the Riccati iterations: in-place elimination on column-major buffers.
//!
//! nalgebra's `LU::solve` walks each right-hand side through one matrix view per element, which
//! at n = 18 costs more than the products around it (a third of a DARE in `perf`). These loops
//! run straight over contiguous columns, so the compiler vectorises them, and allocate nothing.

use nalgebra::DMatrix;

/// Solves W·Y = R in place for the square `w` (n×n) and the right-hand sides `rhs` (n×k) by
/// Gaussian elimination with partial pivoting: on return `rhs` holds Y = W⁻¹R and `w` its LU
/// factors (row-permuted). `None` if a pivot is zero or not finite (W singular to working
/// precision).
pub(crate) fn solve_in_place(w: &mut DMatrix<f64>, rhs: &mut DMatrix<f64>) -> Option<()> {
    let n = w.nrows();
    debug_assert_eq!(w.ncols(), n);
    debug_assert_eq!(rhs.nrows(), n);
    let k = rhs.ncols();
    let w = w.as_mut_slice();
    let y = rhs.as_mut_slice();
    for j in 0..n {
        // Pivot: the largest entry of column j at or below the diagonal.
        let col = &w[j * n..(j + 1) * n];
        let (p, &piv) = col[j..]
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
        let p = p + j;
        if !(piv != 0.0 && piv.is_finite()) {
            return None;
        }
        if p != j {
            for c in 0..n {
                w.swap(c * n + j, c * n + p);
            }
            for c in 0..k {
                y.swap(c * n + j, c * n + p);
            }
        }
        let inv = 1.0 / piv;
        for v in &mut w[j * n + j + 1..(j + 1) * n] {
            *v *= inv;
        }
        // Rank-one update of the trailing columns of W and of every right-hand side.
        let (head, tail) = w.split_at_mut((j + 1) * n);
        let l = &head[j * n + j + 1..(j + 1) * n];
        for c in tail.chunks_exact_mut(n) {
            eliminate(&mut c[j..], l);
        }
        for c in y.chunks_exact_mut(n) {
            eliminate(&mut c[j..], l);
        }
    }
    // Back substitution with U, column by column of Y.
    for c in y.chunks_exact_mut(n) {
        for j in (0..n).rev() {
            let yj = c[j] / w[j * n + j];
            c[j] = yj;
            if yj != 0.0 {
                let u = &w[j * n..j * n + j];
                for (v, &u) in c[..j].iter_mut().zip(u) {
                    *v -= u * yj;
                }
            }
        }
    }
    Some(())
}

/// c[1..] −= l · c[0] (one column of a rank-one update below the pivot row).
#[inline]
fn eliminate(c: &mut [f64], l: &[f64]) {
    let f = c[0];
    if f != 0.0 {
        for (v, &l) in c[1..].iter_mut().zip(l) {
            *v -= l * f;
        }
    }
}

/// m ← m + (inc + incᵀ)/2 for a square `inc`; returns (‖(inc + incᵀ)/2‖_F, ‖m_new‖_F) and
/// whether every entry stayed finite.
pub(crate) fn add_symmetric(m: &mut DMatrix<f64>, inc: &DMatrix<f64>) -> (f64, f64, bool) {
    let n = m.nrows();
    let (mut inc2, mut m2) = (0.0, 0.0);
    let mut finite = true;
    for j in 0..n {
        for i in 0..=j {
            let d = 0.5 * (inc[(i, j)] + inc[(j, i)]);
            let v = 0.5 * (m[(i, j)] + m[(j, i)]) + d;
            m[(i, j)] = v;
            m[(j, i)] = v;
            let w = if i == j { 1.0 } else { 2.0 };
            inc2 += w * d * d;
            m2 += w * v * v;
            finite &= v.is_finite();
        }
    }
    (inc2.sqrt(), m2.sqrt(), finite)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_matches_nalgebra_lu_on_random_systems() {
        // A linear congruential sequence is enough for test matrices.
        let mut s = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in [1, 2, 5, 18, 31] {
            let w = DMatrix::from_fn(n, n, |_, _| next());
            let r = DMatrix::from_fn(n, 2 * n + 1, |_, _| next());
            let expect = w.clone().lu().solve(&r).unwrap();
            let (mut w2, mut y) = (w.clone(), r.clone());
            solve_in_place(&mut w2, &mut y).unwrap();
            // Both are backward stable: the residual is at rounding level.
            let res = (&w * &y - &r).norm() / (w.norm() * y.norm());
            assert!(res < 1e-14, "n = {n}: residual {res:e}");
            let diff = (&y - &expect).norm() / expect.norm();
            assert!(diff < 1e-9, "n = {n}: {diff:e} from nalgebra's LU");
        }
    }

    #[test]
    fn singular_matrix_is_refused() {
        let mut w = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 0.0]);
        assert!(solve_in_place(&mut w, &mut DMatrix::identity(3, 3)).is_none());
        let mut w = DMatrix::from_element(2, 2, f64::NAN);
        assert!(solve_in_place(&mut w, &mut DMatrix::identity(2, 2)).is_none());
    }

    #[test]
    fn add_symmetric_adds_the_symmetric_part() {
        let mut m = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 3.0]);
        let inc = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 2.0, -1.0]);
        let (d, v, finite) = add_symmetric(&mut m, &inc);
        assert_eq!(m, DMatrix::from_row_slice(2, 2, &[2.0, 3.0, 3.0, 2.0]));
        assert!((d - (1.0f64 + 1.0 + 1.0 + 1.0).sqrt()).abs() < 1e-15);
        assert!((v - (4.0f64 + 9.0 + 9.0 + 4.0).sqrt()).abs() < 1e-15);
        assert!(finite);
    }
}
