//! Small dense kernels for the Riccati iterations.
//!
//! nalgebra's `LU::solve` walks each right-hand side through one matrix view per element, which
//! at n = 18 costs more than the products around it (a third of a DARE in `perf`). The
//! elimination here runs straight along contiguous rows, so the compiler vectorises it.

use nalgebra::DMatrix;

/// Solves W·Y = R in place for the square `w` (n×n) and the right-hand sides `rhs` (n×k) by
/// Gaussian elimination with partial pivoting on the augmented [W | R], held row-major in `buf`
/// (resized as needed, so a caller's loop allocates once): each elimination is one pass along
/// rows of length ≤ n + k, long enough to vectorise, where column-major storage gives loops of
/// length ≤ n per column. `None` if a pivot is zero or not finite (W singular to working
/// precision).
pub(crate) fn solve_in_place(
    w: &DMatrix<f64>,
    rhs: &mut DMatrix<f64>,
    buf: &mut Vec<f64>,
) -> Option<()> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { solve_avx2(w, rhs, buf) };
    }
    solve(w, rhs, buf)
}

/// [`solve`] compiled for AVX2: the same operations in the same order (no FMA contraction), so
/// the same bits, four lanes wide instead of SSE2's two.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn solve_avx2(w: &DMatrix<f64>, rhs: &mut DMatrix<f64>, buf: &mut Vec<f64>) -> Option<()> {
    solve(w, rhs, buf)
}

#[inline(always)]
fn solve(w: &DMatrix<f64>, rhs: &mut DMatrix<f64>, buf: &mut Vec<f64>) -> Option<()> {
    let n = w.nrows();
    debug_assert_eq!(w.ncols(), n);
    debug_assert_eq!(rhs.nrows(), n);
    let k = rhs.ncols();
    let m = n + k;
    buf.clear();
    buf.resize(n * m, 0.0);
    for (c, col) in w.as_slice().chunks_exact(n.max(1)).enumerate() {
        for (i, &v) in col.iter().enumerate() {
            buf[i * m + c] = v;
        }
    }
    for (c, col) in rhs.as_slice().chunks_exact(n.max(1)).enumerate() {
        for (i, &v) in col.iter().enumerate() {
            buf[i * m + n + c] = v;
        }
    }
    for j in 0..n {
        // Pivot: the largest entry of column j at or below the diagonal.
        let (mut p, mut best) = (j, buf[j * m + j].abs());
        for i in j + 1..n {
            let v = buf[i * m + j].abs();
            if v > best {
                (p, best) = (i, v);
            }
        }
        let piv = buf[p * m + j];
        if !(piv != 0.0 && piv.is_finite()) {
            return None;
        }
        if p != j {
            let (top, bottom) = buf.split_at_mut(p * m);
            top[j * m..(j + 1) * m].swap_with_slice(&mut bottom[..m]);
        }
        let inv = 1.0 / piv;
        let (top, bottom) = buf.split_at_mut((j + 1) * m);
        let pivot_row = &top[j * m + j + 1..(j + 1) * m];
        for row in bottom.chunks_exact_mut(m) {
            let l = row[j] * inv;
            if l != 0.0 {
                for (v, &pv) in row[j + 1..].iter_mut().zip(pivot_row) {
                    *v -= l * pv;
                }
            }
        }
    }
    // Back substitution with U on the right-hand-side part of each row.
    for j in (0..n).rev() {
        let (top, rest) = buf.split_at_mut(j * m);
        let row_j = &mut rest[..m];
        let inv = 1.0 / row_j[j];
        for v in &mut row_j[n..] {
            *v *= inv;
        }
        let row_j = &row_j[n..];
        for row in top.chunks_exact_mut(m) {
            let u = row[j];
            if u != 0.0 {
                for (v, &r) in row[n..].iter_mut().zip(row_j) {
                    *v -= u * r;
                }
            }
        }
    }
    for (c, col) in rhs.as_mut_slice().chunks_exact_mut(n.max(1)).enumerate() {
        for (i, v) in col.iter_mut().enumerate() {
            *v = buf[i * m + n + c];
        }
    }
    Some(())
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
            let mut y = r.clone();
            solve_in_place(&w, &mut y, &mut Vec::new()).unwrap();
            // Both are backward stable: the residual is at rounding level.
            let res = (&w * &y - &r).norm() / (w.norm() * y.norm());
            assert!(res < 1e-14, "n = {n}: residual {res:e}");
            let diff = (&y - &expect).norm() / expect.norm();
            assert!(diff < 1e-9, "n = {n}: {diff:e} from nalgebra's LU");
        }
    }

    #[test]
    fn singular_matrix_is_refused() {
        let w = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 0.0]);
        assert!(solve_in_place(&w, &mut DMatrix::identity(3, 3), &mut Vec::new()).is_none());
        let w = DMatrix::from_element(2, 2, f64::NAN);
        assert!(solve_in_place(&w, &mut DMatrix::identity(2, 2), &mut Vec::new()).is_none());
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
