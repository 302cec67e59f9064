//! Small dense helpers for the runtime tests: matrices as Vec<Vec<f64>>, the Riccati recursion,
//! a seeded generator.
#![allow(dead_code)]

pub type M = Vec<Vec<f64>>;

pub fn zeros(r: usize, c: usize) -> M {
    vec![vec![0.0; c]; r]
}

pub fn eye(n: usize) -> M {
    let mut a = zeros(n, n);
    for (i, row) in a.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    a
}

pub fn mul(a: &M, b: &M) -> M {
    let (r, k, c) = (a.len(), b.len(), b[0].len());
    let mut o = zeros(r, c);
    for i in 0..r {
        for j in 0..c {
            o[i][j] = (0..k).map(|l| a[i][l] * b[l][j]).sum();
        }
    }
    o
}

pub fn t(a: &M) -> M {
    let mut o = zeros(a[0].len(), a.len());
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            o[j][i] = *v;
        }
    }
    o
}

pub fn add(a: &M, b: &M) -> M {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p + q).collect())
        .collect()
}

pub fn sub(a: &M, b: &M) -> M {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p - q).collect())
        .collect()
}

pub fn scale(a: &M, s: f64) -> M {
    a.iter()
        .map(|x| x.iter().map(|p| p * s).collect())
        .collect()
}

/// Inverse by Gauss–Jordan with partial pivoting (small, well-conditioned matrices only).
pub fn inv(a: &M) -> M {
    let n = a.len();
    let mut m = a.clone();
    let mut o = eye(n);
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
            .unwrap();
        m.swap(c, p);
        o.swap(c, p);
        let d = m[c][c];
        for j in 0..n {
            m[c][j] /= d;
            o[c][j] /= d;
        }
        for i in 0..n {
            if i != c {
                let f = m[i][c];
                for j in 0..n {
                    m[i][j] -= f * m[c][j];
                    o[i][j] -= f * o[c][j];
                }
            }
        }
    }
    o
}

/// LQR gain by iterating the Riccati recursion
/// P ← Q + AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA to convergence; K = (R + BᵀPB)⁻¹ BᵀPA.
pub fn dlqr(a: &M, b: &M, q: &M, r: &M) -> M {
    let mut p = q.clone();
    for _ in 0..20000 {
        let bt_p = mul(&t(b), &p);
        let g = inv(&add(r, &mul(&bt_p, b)));
        let k = mul(&g, &mul(&bt_p, a));
        let next = add(
            q,
            &sub(&mul(&mul(&t(a), &p), a), &mul(&mul(&t(a), &mul(&p, b)), &k)),
        );
        let diff: f64 = next
            .iter()
            .flatten()
            .zip(p.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        p = next;
        if diff < 1e-13 * p.iter().flatten().map(|x| x.abs()).fold(1.0, f64::max) {
            break;
        }
    }
    let bt_p = mul(&t(b), &p);
    mul(&inv(&add(r, &mul(&bt_p, b))), &mul(&bt_p, a))
}

/// Stationary Kalman data-update gain k_est = P Cᵀ (C P Cᵀ + R)⁻¹ with P the a-priori covariance
/// (the dual Riccati recursion).
pub fn dlqe(a: &M, c: &M, qw: &M, rv: &M) -> M {
    let mut p = qw.clone();
    for _ in 0..20000 {
        let s = inv(&add(&mul(&mul(c, &p), &t(c)), rv));
        let k = mul(&mul(&p, &t(c)), &s);
        let pf = sub(&p, &mul(&k, &mul(c, &p)));
        let next = add(&mul(&mul(a, &pf), &t(a)), qw);
        let diff: f64 = next
            .iter()
            .flatten()
            .zip(p.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        p = next;
        if diff < 1e-14 {
            break;
        }
    }
    mul(&mul(&p, &t(c)), &inv(&add(&mul(&mul(c, &p), &t(c)), rv)))
}

pub fn to_mat(a: &M) -> ctl::Mat {
    ctl::Mat {
        rows: a.len(),
        cols: a.first().map_or(0, |r| r.len()),
        data: a.iter().flatten().copied().collect(),
    }
}

/// SplitMix64, for seeded random inputs.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}
