//! The few dense kernels the runtime needs, on row-major slices. Loops run over the fixed
//! dimensions only; nothing allocates except [`pinv`], which runs at construction.

/// `out[i] = Σ_j a[i, j] x[j]` for a row-major `a` with `x.len()` columns.
#[inline]
pub fn matvec(out: &mut [f64], a: &[f64], x: &[f64]) {
    let cols = x.len();
    if cols == 0 {
        out.fill(0.0);
        return;
    }
    for (o, row) in out.iter_mut().zip(a.chunks_exact(cols)) {
        *o = dot(row, x);
    }
}

/// `out[i] += Σ_j a[i, j] x[j]`.
#[inline]
pub fn matvec_add(out: &mut [f64], a: &[f64], x: &[f64]) {
    let cols = x.len();
    if cols == 0 {
        return;
    }
    for (o, row) in out.iter_mut().zip(a.chunks_exact(cols)) {
        *o += dot(row, x);
    }
}

/// `out[i] -= Σ_j a[i, j] x[j]`.
#[inline]
pub fn matvec_sub(out: &mut [f64], a: &[f64], x: &[f64]) {
    let cols = x.len();
    if cols == 0 {
        return;
    }
    for (o, row) in out.iter_mut().zip(a.chunks_exact(cols)) {
        *o -= dot(row, x);
    }
}

/// Σ a_k b_k with four independent partial sums (short dependency chains; the loop bound is the
/// fixed length).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `out = a − b` elementwise.
#[inline]
pub fn sub(out: &mut [f64], a: &[f64], b: &[f64]) {
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = x - y;
    }
}

/// Moore–Penrose pseudo-inverse of a row-major `rows × cols` matrix, returned `cols × rows`.
///
/// C⁺ = Cᵀ V Λ⁺ Vᵀ with C Cᵀ = V Λ Vᵀ (cyclic Jacobi); eigenvalues below 1e-13·λ_max count as
/// zero, so a rank-deficient C gives the minimum-norm least-squares inverse.
pub fn pinv(c: &[f64], rows: usize, cols: usize) -> Vec<f64> {
    // G = C Cᵀ (rows × rows), symmetric.
    let mut g = vec![0.0; rows * rows];
    for i in 0..rows {
        for j in 0..rows {
            g[i * rows + j] = dot(&c[i * cols..(i + 1) * cols], &c[j * cols..(j + 1) * cols]);
        }
    }
    let mut v = vec![0.0; rows * rows];
    for i in 0..rows {
        v[i * rows + i] = 1.0;
    }
    jacobi_eig(&mut g, &mut v, rows);
    let lmax = (0..rows).map(|i| g[i * rows + i]).fold(0.0f64, f64::max);
    let tol = lmax * 1e-13;
    // M = V Λ⁺ Vᵀ (rows × rows).
    let mut mm = vec![0.0; rows * rows];
    for k in 0..rows {
        let l = g[k * rows + k];
        if l <= tol || l <= 0.0 {
            continue;
        }
        for i in 0..rows {
            for j in 0..rows {
                mm[i * rows + j] += v[i * rows + k] * v[j * rows + k] / l;
            }
        }
    }
    // C⁺ = Cᵀ M (cols × rows).
    let mut out = vec![0.0; cols * rows];
    for i in 0..cols {
        for j in 0..rows {
            out[i * rows + j] = (0..rows).map(|k| c[k * cols + i] * mm[k * rows + j]).sum();
        }
    }
    out
}

/// Cyclic Jacobi eigenvalue iteration on a symmetric `n × n` matrix: on return `g` is diagonal
/// (the eigenvalues) and the columns of `v` are the eigenvectors. At most 60 sweeps.
fn jacobi_eig(g: &mut [f64], v: &mut [f64], n: usize) {
    for _sweep in 0..60 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| g[i * n + j] * g[i * n + j])
            .sum();
        let diag: f64 = (0..n).map(|i| g[i * n + i] * g[i * n + i]).sum();
        if off <= 1e-30 * diag || off == 0.0 {
            return;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = g[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (g[q * n + q] - g[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let cs = 1.0 / (t * t + 1.0).sqrt();
                let sn = t * cs;
                for k in 0..n {
                    let gkp = g[k * n + p];
                    let gkq = g[k * n + q];
                    g[k * n + p] = cs * gkp - sn * gkq;
                    g[k * n + q] = sn * gkp + cs * gkq;
                }
                for k in 0..n {
                    let gpk = g[p * n + k];
                    let gqk = g[q * n + k];
                    g[p * n + k] = cs * gpk - sn * gqk;
                    g[q * n + k] = sn * gpk + cs * gqk;
                }
                for k in 0..n {
                    let vkp = v[k * n + p];
                    let vkq = v[k * n + q];
                    v[k * n + p] = cs * vkp - sn * vkq;
                    v[k * n + q] = sn * vkp + cs * vkq;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinv_of_full_row_rank_is_right_inverse() {
        // 2×3, C C⁺ = I.
        let c = [1.0, 2.0, 0.5, -1.0, 0.3, 4.0];
        let p = pinv(&c, 2, 3);
        for i in 0..2 {
            for j in 0..2 {
                let s: f64 = (0..3).map(|k| c[i * 3 + k] * p[k * 2 + j]).sum();
                assert!(
                    (s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12,
                    "{i}{j} {s}"
                );
            }
        }
    }

    #[test]
    fn pinv_of_rank_deficient_satisfies_penrose() {
        // 3×2 with rows 2 and 3 equal: C C⁺ C = C.
        let c = [1.0, 2.0, 3.0, -1.0, 3.0, -1.0];
        let p = pinv(&c, 3, 2);
        for i in 0..3 {
            for j in 0..2 {
                let mut s = 0.0;
                for k in 0..3 {
                    let cp: f64 = (0..2).map(|l| c[i * 2 + l] * p[l * 3 + k]).sum();
                    s += cp * c[k * 2 + j];
                }
                assert!((s - c[i * 2 + j]).abs() < 1e-12);
            }
        }
    }
}
