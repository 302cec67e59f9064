//! An independent model of the arm for the gravity tests: each link a chain of N rigid uniform
//! segments joined by rotational springs k = EI/Δ (the root one, to the hub, 2EI/Δ: it spans half a
//! segment), with exact (nonlinear)
//! planar kinematics in absolute segment angles, the hub, rotor and elbow bodies rigid, the payload a
//! point mass. It shares nothing with `model::arm` but the rig's parameters: no modes, no assumed
//! deflection field, no linearised kinematics. Static equilibrium by Newton, then the undamped
//! eigenproblem (M, K + ∂²V_g) of the joints-free arm (constant holding torques), as `linearize` does.
#![allow(dead_code, clippy::needless_range_loop)]

use model::Rig;
use nalgebra::{DMatrix, DVector};

/// One rigid piece of the chain: it turns with absolute angle `angle`, starts where the previous
/// piece ends, and carries mass `mass` with first moment `first` and second moment `second` about
/// its start (along its axis; rotary inertias included in `second`).
#[derive(Debug, Clone)]
struct Piece {
    angle: usize,
    len: f64,
    mass: f64,
    first: f64,
    second: f64,
}

/// The chain: angles a (joint bodies first, then the pieces'), pieces in serial order, rotary
/// inertias on linear combinations of a, springs ½k(a_i − a_j − c)².
#[derive(Debug, Clone)]
pub struct Chain {
    n_angles: usize,
    pieces: Vec<Piece>,
    rotary: Vec<(Vec<(usize, f64)>, f64)>,
    springs: Vec<(usize, Option<usize>, f64)>,
    pub gravity: f64,
    /// a = T y: the coordinates y (joint angles relative, as the rig defines them) to the angles.
    t: DMatrix<f64>,
    /// Indices of y held fixed (joints at their pose) in the equilibrium.
    held: Vec<usize>,
    /// For each y, the held coordinates whose sum is its straight-arm value (empty: held itself).
    straight: Vec<Vec<usize>>,
}

impl Chain {
    /// The joints-free arm of `rig` (1DOF or 2DOF), `segments` per link, payload `payload`.
    /// y = [θ_b1, (θ_b2), φ_1…, (ψ_1…)] with θ_b2 measured from link 1's last segment.
    pub fn arm(rig: &Rig, segments: usize, payload: f64) -> Chain {
        let nj = rig.n_joints();
        let n_angles = nj + nj * segments;
        let mut pieces = Vec::new();
        let mut springs = Vec::new();
        let mut rotary = Vec::new();
        let j1 = &rig.joints[0];
        let rotor = |m: &model::config::Motor| m.gear_ratio * m.gear_ratio * m.inertia;
        rotary.push((vec![(0, 1.0)], j1.hub.inertia + rotor(&j1.motor)));
        let mut first_angle = nj;
        for (j, link) in rig.links.iter().enumerate() {
            let b = &link.beam;
            let d = b.length / segments as f64;
            let m = b.rho_a() * d;
            let k = b.ei() / d;
            // Link j's root spring ties its first segment to its hub: angle 0 (θ_b1) or 1 (α_2).
            for s in 0..segments {
                let a = first_angle + s;
                pieces.push(Piece {
                    angle: a,
                    len: d,
                    mass: m,
                    first: 0.5 * m * d,
                    second: m * d * d / 3.0,
                });
                // The root spring spans half a segment (the clamp to the first segment's middle).
                let (prev, kk) = if s == 0 { (j, 2.0 * k) } else { (a - 1, k) };
                springs.push((a, Some(prev), kk));
            }
            first_angle += segments;
        }
        let last1 = nj + segments - 1;
        if nj == 2 {
            let e = &rig.joints[1];
            // The elbow motor at link 1's tip, its housing turning with link 1's last segment.
            let tip = &mut pieces[segments - 1];
            tip.mass += e.motor.mass;
            tip.first += e.motor.mass * tip.len;
            tip.second += e.motor.mass * tip.len * tip.len + e.motor.housing_inertia;
            rotary.push((vec![(1, 1.0)], e.hub.inertia));
            // Rotor 2 turns at β̇_1 + N_2(α̇_2 − β̇_1).
            let n2 = e.motor.gear_ratio;
            rotary.push((vec![(last1, 1.0 - n2), (1, n2)], e.motor.inertia));
        }
        let tip = pieces.last_mut().expect("a link");
        tip.mass += payload;
        tip.first += payload * tip.len;
        tip.second += payload * tip.len * tip.len;
        // y → a: α_2 = θ_b2 + φ_N of link 1.
        let mut t = DMatrix::identity(n_angles, n_angles);
        if nj == 2 {
            t[(1, last1)] = 1.0;
        }
        let mut straight = vec![Vec::new(); n_angles];
        for (i, s) in straight.iter_mut().enumerate().skip(nj) {
            *s = if i <= last1 { vec![0] } else { vec![0, 1] };
        }
        Chain {
            n_angles,
            pieces,
            rotary,
            springs,
            gravity: rig.gravity(),
            t,
            held: (0..nj).collect(),
            straight,
        }
    }

    /// Link 1 of a 2DOF rig clamped at the hub, carrying the elbow motor (mass and housing), hub 2,
    /// rotor 2 and link 2 locked straight (one rigid uniform piece) with the payload; no gravity.
    pub fn locked_link1(rig: &Rig, segments: usize, payload: f64) -> Chain {
        let b1 = &rig.links[0].beam;
        let b2 = &rig.links[1].beam;
        let e = &rig.joints[1];
        let d = b1.length / segments as f64;
        let m = b1.rho_a() * d;
        let k = b1.ei() / d;
        // Angle 0: the (clamped) hub; 1..=N: link 1's segments.
        let mut pieces = Vec::new();
        let mut springs = Vec::new();
        for s in 0..segments {
            pieces.push(Piece {
                angle: 1 + s,
                len: d,
                mass: m,
                first: 0.5 * m * d,
                second: m * d * d / 3.0,
            });
            springs.push((1 + s, Some(s), if s == 0 { 2.0 * k } else { k }));
        }
        let tip = &mut pieces[segments - 1];
        tip.mass += e.motor.mass;
        tip.first += e.motor.mass * d;
        tip.second += e.motor.mass * d * d;
        let (m2, l2) = (b2.mass(), b2.length);
        pieces.push(Piece {
            angle: segments,
            len: l2,
            mass: m2 + payload,
            first: 0.5 * m2 * l2 + payload * l2,
            second: m2 * l2 * l2 / 3.0 + payload * l2 * l2,
        });
        // With θ_b2 locked the housing, hub 2 and rotor 2 all turn with link 1's tip.
        let rotary = vec![(
            vec![(segments, 1.0)],
            e.motor.housing_inertia + e.hub.inertia + e.motor.inertia,
        )];
        let n_angles = segments + 1;
        Chain {
            n_angles,
            pieces,
            rotary,
            springs,
            gravity: 0.0,
            t: DMatrix::identity(n_angles, n_angles),
            held: vec![0],
            straight: (0..n_angles)
                .map(|i| if i == 0 { vec![] } else { vec![0] })
                .collect(),
        }
    }

    /// Σ over pieces of their mass outboard (after them in the chain).
    fn outboard(&self) -> Vec<f64> {
        let mut c = vec![0.0; self.pieces.len()];
        let mut acc = 0.0;
        for (i, p) in self.pieces.iter().enumerate().rev() {
            c[i] = acc;
            acc += p.mass;
        }
        c
    }

    /// M(a) over the angles: T = ½ Σ m|ṗ|² + rotary terms, exact.
    fn mass(&self, a: &[f64]) -> DMatrix<f64> {
        let n = self.n_angles;
        let c = self.outboard();
        let mut m = DMatrix::zeros(n, n);
        // Moment of piece t's and everything outboard's mass about piece t's start, along its axis.
        let mom: Vec<f64> = self
            .pieces
            .iter()
            .zip(&c)
            .map(|(p, c)| p.len * c + p.first)
            .collect();
        for (s, ps) in self.pieces.iter().enumerate() {
            m[(ps.angle, ps.angle)] += ps.len * ps.len * c[s] + ps.second;
            for t in s + 1..self.pieces.len() {
                let pt = &self.pieces[t];
                let v = ps.len * (a[ps.angle] - a[pt.angle]).cos() * mom[t];
                m[(ps.angle, pt.angle)] += v;
                m[(pt.angle, ps.angle)] += v;
            }
        }
        for (e, j) in &self.rotary {
            for &(r, er) in e {
                for &(q, eq) in e {
                    m[(r, q)] += j * er * eq;
                }
            }
        }
        m
    }

    /// Spring stiffness over the angles.
    fn springs(&self) -> DMatrix<f64> {
        let n = self.n_angles;
        let mut k = DMatrix::zeros(n, n);
        for &(i, j, kk) in &self.springs {
            k[(i, i)] += kk;
            if let Some(j) = j {
                k[(j, j)] += kk;
                k[(i, j)] -= kk;
                k[(j, i)] -= kk;
            }
        }
        k
    }

    /// ∂V_g/∂a and ∂²V_g/∂a² (diagonal in absolute angles).
    fn gravity_terms(&self, a: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let n = self.n_angles;
        let c = self.outboard();
        let mut g = DVector::zeros(n);
        let mut h = DMatrix::zeros(n, n);
        for (s, p) in self.pieces.iter().enumerate() {
            let w = self.gravity * (p.len * c[s] + p.first);
            g[p.angle] += w * a[p.angle].cos();
            h[(p.angle, p.angle)] -= w * a[p.angle].sin();
        }
        (g, h)
    }

    /// The static equilibrium with the held coordinates at `held` (y), the rest starting straight.
    pub fn equilibrium(&self, held: &[f64]) -> Vec<f64> {
        let ny = self.t.ncols();
        let mut y = vec![0.0; ny];
        for (&i, v) in self.held.iter().zip(held) {
            y[i] = *v;
        }
        // Straight start: each segment along its link's hub (y holds absolute segment angles).
        for (i, sum) in self.straight.iter().enumerate() {
            if !sum.is_empty() {
                y[i] = sum.iter().map(|&h| y[h]).sum();
            }
        }
        let free: Vec<usize> = (0..ny).filter(|i| !self.held.contains(i)).collect();
        let k = self.springs();
        for _ in 0..50 {
            let a = &self.t * DVector::from_column_slice(&y);
            let (g, h) = self.gravity_terms(a.as_slice());
            let r_a = &k * &a + g;
            let j_a = &k + h;
            let r = self.t.transpose() * r_a;
            let j = self.t.transpose() * j_a * &self.t;
            let rf = DVector::from_iterator(free.len(), free.iter().map(|&i| r[i]));
            let jf = DMatrix::from_fn(free.len(), free.len(), |r, c| j[(free[r], free[c])]);
            let dy = jf.lu().solve(&rf).expect("regular equilibrium Jacobian");
            for (k, &i) in free.iter().enumerate() {
                y[i] -= dy[k];
            }
            if dy.amax() < 1e-14 {
                break;
            }
        }
        y
    }

    /// Undamped natural frequencies (Hz, ascending by eigenvalue; negative eigenvalues as −√|λ|/2π)
    /// about the equilibrium `y`, the coordinates in `keep` (indices of y) free.
    pub fn frequencies(&self, y: &[f64], keep: &[usize]) -> Vec<f64> {
        let a = &self.t * DVector::from_column_slice(y);
        let m_a = self.mass(a.as_slice());
        let (_, h) = self.gravity_terms(a.as_slice());
        let k_a = self.springs() + h;
        let m_y = self.t.transpose() * m_a * &self.t;
        let k_y = self.t.transpose() * k_a * &self.t;
        let n = keep.len();
        let m = DMatrix::from_fn(n, n, |r, c| m_y[(keep[r], keep[c])]);
        let k = DMatrix::from_fn(n, n, |r, c| k_y[(keep[r], keep[c])]);
        let (lam, _) = model::linalg::gen_sym_eig(&m, &k).expect("positive definite mass");
        lam.iter()
            .map(|l| l.signum() * l.abs().sqrt() / std::f64::consts::TAU)
            .collect()
    }

    /// All coordinates but the held ones (the joints-free eigenproblem keeps the joints too).
    pub fn all(&self) -> Vec<usize> {
        (0..self.t.ncols()).collect()
    }

    /// The coordinates that are not held.
    pub fn unheld(&self) -> Vec<usize> {
        (0..self.t.ncols())
            .filter(|i| !self.held.contains(i))
            .collect()
    }
}

/// Richardson extrapolation of f(N), f(2N), f(4N): the observed order p and the extrapolated value.
pub fn richardson(f1: f64, f2: f64, f4: f64) -> (f64, f64) {
    let p = ((f1 - f2) / (f2 - f4)).abs().log2();
    (p, f4 + (f4 - f2) / (2f64.powf(p) - 1.0))
}
