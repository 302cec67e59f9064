//! Frequency response and margins against closed forms and properties.

use design::plot::{
    DiscreteLoop, bode_data, log_grid, lqg_loop, margins, poles, schedule_pole_sets,
};
use nalgebra::DMatrix;
use std::f64::consts::PI;

fn integrator(k: f64, ts: f64) -> DiscreteLoop {
    // L(z) = K·T/(z − 1).
    DiscreteLoop::new(
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, ts),
        DMatrix::from_element(1, 1, k),
        0.0,
        ts,
    )
    .unwrap()
}

#[test]
fn discrete_integrator_margins_closed_form() {
    // |L| = KT / (2 sin(ωT/2)), ∠L = −90° − ωT/2: crossover ω_c = (2/T) asin(KT/2),
    // PM = 90° − ω_c T/2; the phase reaches −180° at Nyquist where |L| = KT/2, so GM = 2/(KT).
    for (k, ts) in [(10.0, 1e-3), (50.0, 5e-3), (200.0, 2e-3)] {
        let l = integrator(k, ts);
        let b = bode_data(&l, &log_grid(ts, 2000));
        let m = margins(&l, &b);
        let wc = 2.0 / ts * (k * ts / 2.0).asin();
        let pm = 90.0 - (wc * ts / 2.0).to_degrees();
        let wc_m = m.gain_crossover_rad_s.unwrap();
        assert!(
            (wc_m - wc).abs() < 1e-9 * wc,
            "K={k} T={ts}: ω_c {wc_m} vs {wc}"
        );
        assert!(
            (m.phase_margin_deg.unwrap() - pm).abs() < 1e-7,
            "{m:?} vs PM {pm}"
        );
        assert!(
            (m.phase_crossover_rad_s.unwrap() - PI / ts).abs() < 1e-9 * PI / ts,
            "{m:?}"
        );
        assert!(
            (m.gain_margin.unwrap() - 2.0 / (k * ts)).abs() < 1e-6,
            "{m:?}"
        );
        assert!((m.gain_margin_db.unwrap() - 20.0 * (2.0 / (k * ts)).log10()).abs() < 1e-6);
        // The response itself: |L| and phase at every grid point.
        for (i, &w) in b.omega.iter().enumerate().step_by(97) {
            assert!((b.mag[i] - k * ts / (2.0 * (w * ts / 2.0).sin())).abs() < 1e-9 * b.mag[i]);
            assert!((b.phase_deg[i] - (-90.0 - (w * ts / 2.0).to_degrees())).abs() < 1e-7);
        }
    }
}

/// A small deterministic generator (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn mat(&mut self, r: usize, c: usize, s: f64) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| s * self.next())
    }
}

/// A random stable A: random matrix scaled to spectral radius `rho`.
fn stable(rng: &mut Rng, n: usize, rho: f64) -> DMatrix<f64> {
    let a = rng.mat(n, n, 1.0);
    let r = poles(&a).iter().map(|p| p.norm()).fold(0.0, f64::max);
    a * (rho / r)
}

#[test]
fn margins_hold_their_definitions_on_random_loops() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let ts = 1e-2;
    let (mut n_gc, mut n_pc) = (0, 0);
    for trial in 0..60 {
        let n = 1 + trial % 5;
        let rho = 0.6 + 0.39 * rng.next().abs();
        let a = stable(&mut rng, n, rho);
        let b = rng.mat(n, 1, 1.0);
        let c = rng.mat(1, n, 3.0);
        let l = DiscreteLoop::new(a.clone(), b.clone(), c.clone(), 0.0, ts).unwrap();
        let m = margins(&l, &bode_data(&l, &log_grid(ts, 1500)));
        if let Some(w) = m.gain_crossover_rad_s {
            n_gc += 1;
            // |L| = 1 at the gain crossover, and PM = 180° + ∠L there.
            let lw = l.eval(w);
            assert!(
                (lw.norm() - 1.0).abs() < 1e-9,
                "trial {trial}: |L| = {}",
                lw.norm()
            );
            let pm = m.phase_margin_deg.unwrap();
            // Equal modulo 360°: the distance to the nearest multiple of 360°.
            let d = (pm - (180.0 + lw.arg().to_degrees())).rem_euclid(360.0);
            assert!(d.min(360.0 - d) < 1e-7, "trial {trial}: PM {pm}");
        }
        if let (Some(w), Some(gm)) = (m.phase_crossover_rad_s, m.gain_margin) {
            n_pc += 1;
            // L(e^{jω_pc T}) is real and negative; scaling the loop by GM puts a closed-loop
            // pole of A − GM·b·c on the unit circle at e^{jω_pc T}.
            let lw = l.eval(w);
            assert!(
                lw.im.abs() < 1e-8 * lw.norm() && lw.re < 0.0,
                "trial {trial}: L = {lw}"
            );
            let acl = &a - &b * &c * gm;
            let z = nalgebra::Complex::from_polar(1.0, w * ts);
            let closest = poles(&acl)
                .iter()
                .map(|p| (p - z).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                closest < 1e-5,
                "trial {trial}: nearest closed-loop pole {closest} from {z}"
            );
        }
    }
    // The property was exercised on both kinds of crossover.
    assert!(
        n_gc > 10 && n_pc > 10,
        "gain crossovers {n_gc}, phase crossovers {n_pc}"
    );
}

fn mat(m: &DMatrix<f64>) -> ctl::Mat {
    ctl::Mat {
        rows: m.nrows(),
        cols: m.ncols(),
        data: (0..m.nrows())
            .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
            .collect(),
    }
}

/// A random grid point: n states, m inputs, p measurements, c joints, integral action if `cz`.
fn random_point(
    rng: &mut Rng,
    n: usize,
    m: usize,
    p: usize,
    c: usize,
    cz: usize,
) -> ctl::GridPoint {
    let z = |r, c| ctl::Mat::zeros(r, c);
    ctl::GridPoint {
        at: vec![0.0],
        a_d: mat(&rng.mat(n, n, 0.6)),
        b_d: mat(&rng.mat(n, m, 1.0)),
        c_m: mat(&rng.mat(p, n, 1.0)),
        c_c: mat(&rng.mat(2 * c, n, 1.0)),
        k_est: mat(&rng.mat(n, p, 0.5)),
        k_c: mat(&rng.mat(m, n, 0.5)),
        k_z: mat(&rng.mat(m, cz, 0.2)),
        x0: vec![0.0; n],
        u0: vec![0.0; m],
        y0: vec![0.0; p],
        n_x: z(n, c),
        n_u: z(m, c),
        ff_x: z(n, 0),
        ff_u: z(m, 0),
        rho: 0.0,
    }
}

fn dm(m: &ctl::Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

type Matrices = (
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
);

/// A grid point's A, B, C_m, C_c, K_est, K_c, K_z as nalgebra matrices.
fn matrices(gp: &ctl::GridPoint) -> Matrices {
    (
        dm(&gp.a_d),
        dm(&gp.b_d),
        dm(&gp.c_m),
        dm(&gp.c_c),
        dm(&gp.k_est),
        dm(&gp.k_c),
        dm(&gp.k_z),
    )
}

/// Separation: the closed loop has eig(A_aug − B_aug [K_c K_z]) with the integrator-augmented
/// plant A_aug = [[A, 0], [−C_p, I]], B_aug = [B; 0], and eig(A (I − K_est C_m)) of the current
/// estimator.
fn separation_poles(gp: &ctl::GridPoint) -> Vec<nalgebra::Complex<f64>> {
    let (a, b, cm, cc, kest, kc, kz) = matrices(gp);
    let (n, m, cz) = (a.nrows(), b.ncols(), kz.ncols());
    let mut aa = DMatrix::zeros(n + cz, n + cz);
    aa.view_mut((0, 0), (n, n)).copy_from(&a);
    aa.view_mut((n, 0), (cz, n)).copy_from(&(-cc.rows(0, cz)));
    aa.view_mut((n, n), (cz, cz)).fill_with_identity();
    let mut ba = DMatrix::zeros(n + cz, m);
    ba.view_mut((0, 0), (n, m)).copy_from(&b);
    let mut k = DMatrix::zeros(m, n + cz);
    k.view_mut((0, 0), (m, n)).copy_from(&kc);
    k.view_mut((0, n), (m, cz)).copy_from(&kz);
    let est = &a * (DMatrix::identity(n, n) - &kest * &cm);
    poles(&(aa - ba * k))
        .into_iter()
        .chain(poles(&est))
        .collect()
}

fn assert_same_poles(
    got: &[nalgebra::Complex<f64>],
    expect: &[nalgebra::Complex<f64>],
    what: &str,
) {
    assert_eq!(got.len(), expect.len(), "{what}");
    for e in expect {
        let d = got
            .iter()
            .map(|c| (c - e).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d < 1e-6,
            "{what}: expected pole {e} not found (nearest {d})"
        );
    }
}

#[test]
fn lqg_loop_closes_to_the_separation_poles() {
    let mut rng = Rng(42);
    for trial in 0..12 {
        let (n, m, p, c) = (2 + trial % 3, 1 + trial % 2, 1 + trial % 3, 1 + trial % 2);
        let cz = if trial % 3 == 0 { 0 } else { c };
        let gp = random_point(&mut rng, n, m, p, c, cz);
        let expect = separation_poles(&gp);
        for input in 0..m {
            let l = lqg_loop(&gp, 0.01, input, 0).unwrap();
            assert_eq!(l.a.nrows(), 2 * n + cz);
            let closed = poles(&(&l.a - &l.b * &l.c));
            assert_same_poles(&closed, &expect, &format!("trial {trial} input {input}"));
        }
    }
    let bad = DiscreteLoop::new(
        DMatrix::zeros(2, 2),
        DMatrix::zeros(1, 1),
        DMatrix::zeros(1, 2),
        0.0,
        0.01,
    );
    assert!(
        bad.unwrap_err()
            .to_string()
            .contains("expected n×n, n×1, 1×n")
    );
}

#[test]
fn schedule_pole_sets_cover_every_grid_point() {
    let art = ctl::testing::ArtifactBuilder::new(3, 1, 2, 1)
        .axis(ctl::AxisVar::Payload, &[0.0, 0.5, 1.0])
        .point(|at, gp| {
            let mut rng = Rng(1 + (at[0] * 10.0) as u64);
            *gp = ctl::GridPoint {
                at: gp.at.clone(),
                ..random_point(&mut rng, 3, 1, 2, 1, 1)
            };
        })
        .build();
    let sets = schedule_pole_sets(&art).unwrap();
    assert_eq!(sets.len(), 2);
    assert!(!sets[0].closed && sets[1].closed);
    // Open loop: n per point; closed: plant + estimator + integrator per point.
    assert_eq!(sets[0].poles.len(), 3 * 3);
    assert_eq!(sets[1].poles.len(), 3 * (2 * 3 + 1));
    let expect: Vec<_> = art.points.iter().flat_map(separation_poles).collect();
    assert_same_poles(&sets[1].poles, &expect, "schedule");
    let open: Vec<_> = art.points.iter().flat_map(|p| poles(&dm(&p.a_d))).collect();
    assert_same_poles(&sets[0].poles, &open, "open loop");

    // The run schema of the same artifact: joints named after the controlled positions.
    let schema = design::run::RunSchema::from_artifact(&art);
    assert_eq!(schema.joints, ["theta_t1"]);
    assert_eq!(schema.sched[0].name, "payload");
    assert_eq!(schema.sched[0].unit, "kg");
    assert!(
        schema
            .header()
            .starts_with("t [s],ref_theta_t1 [rad],y0 [rad],y1 [rad],u_u0 [V],xhat_x0 [1]")
    );
}

/// A random grid point whose controller carries input-disturbance states as
/// `[estimator] disturbance_model` builds them: A = [[A_p, B_p], [0, I]], B = [B_p; 0],
/// C_m = [C_mp, 0], K_c = [K_p, I], controlled outputs on the plant states only.
fn random_disturbance_point(
    rng: &mut Rng,
    np: usize,
    m: usize,
    p: usize,
    cz: usize,
) -> (ctl::GridPoint, DMatrix<f64>) {
    let n = np + m;
    let (ap, bp) = (rng.mat(np, np, 0.6), rng.mat(np, m, 1.0));
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (np, np)).copy_from(&ap);
    a.view_mut((0, np), (np, m)).copy_from(&bp);
    a.view_mut((np, np), (m, m)).fill_with_identity();
    let mut b = DMatrix::zeros(n, m);
    b.view_mut((0, 0), (np, m)).copy_from(&bp);
    let mut cm = DMatrix::zeros(p, n);
    cm.view_mut((0, 0), (p, np)).copy_from(&rng.mat(p, np, 1.0));
    let mut cc = DMatrix::zeros(2 * cz.max(1), n);
    cc.view_mut((0, 0), (2 * cz.max(1), np))
        .copy_from(&rng.mat(2 * cz.max(1), np, 1.0));
    let mut kc = DMatrix::zeros(m, n);
    kc.view_mut((0, 0), (m, np)).copy_from(&rng.mat(m, np, 0.5));
    kc.view_mut((0, np), (m, m)).fill_with_identity();
    let mut gp = random_point(rng, n, m, p, cz.max(1), cz);
    gp.a_d = mat(&a);
    gp.b_d = mat(&b);
    gp.c_m = mat(&cm);
    gp.c_c = mat(&cc);
    gp.k_c = mat(&kc);
    gp.k_est = mat(&rng.mat(n, p, 0.5));
    (gp, ap)
}

/// The closed loop of a plant without disturbance states under a controller with them: the
/// regulator eig([[A_p − B_p K_p, −B_p K_z], [−C_pp, I]]) (the true d is 0) and the estimator
/// eig(A (I − K_est C_m)) of the augmented model.
fn disturbance_separation_poles(gp: &ctl::GridPoint, np: usize) -> Vec<nalgebra::Complex<f64>> {
    let (a, b, cm, cc, kest, kc, kz) = matrices(gp);
    let (n, cz) = (a.nrows(), kz.ncols());
    let mut aa = DMatrix::zeros(np + cz, np + cz);
    aa.view_mut((0, 0), (np, np))
        .copy_from(&(a.view((0, 0), (np, np)) - b.rows(0, np) * kc.columns(0, np)));
    aa.view_mut((0, np), (np, cz))
        .copy_from(&(-b.rows(0, np) * &kz));
    aa.view_mut((np, 0), (cz, np))
        .copy_from(&(-cc.view((0, 0), (cz, np))));
    aa.view_mut((np, np), (cz, cz)).fill_with_identity();
    let est = &a * (DMatrix::identity(n, n) - &kest * &cm);
    poles(&aa).into_iter().chain(poles(&est)).collect()
}

#[test]
fn disturbance_states_are_controller_states_not_plant_poles() {
    // Regression: the pole map showed the d_* random walks as open-loop plant poles at z = 1,
    // and the loop carried them on the plant side too (uncontrollable modes at z = 1 in the
    // "closed loop").
    let (np, m, p, cz) = (3, 1, 2, 1);
    let art = ctl::testing::ArtifactBuilder::new(np + m, m, p, 1)
        .axis(ctl::AxisVar::Payload, &[0.0, 0.5])
        .point(move |at, gp| {
            let mut rng = Rng(7 + (at[0] * 10.0) as u64);
            *gp = ctl::GridPoint {
                at: gp.at.clone(),
                ..random_disturbance_point(&mut rng, np, m, p, cz).0
            };
        })
        .build();
    let mut art = art;
    art.states[np] = "d_u0".into();
    assert_eq!(design::plot::disturbance_states(&art), 1);
    let sets = schedule_pole_sets(&art).unwrap();
    assert_eq!(sets.len(), 3, "plant, disturbance model, closed loop");
    let (plant, dist, closed) = (&sets[0], &sets[1], &sets[2]);
    assert!(!plant.closed && !dist.closed && closed.closed);
    assert!(dist.label.contains("d_*"), "{}", dist.label);
    // The plant set is A_p's eigenvalues; the disturbance set the random walks at z = 1.
    let expect_open: Vec<_> = art
        .points
        .iter()
        .flat_map(|gp| poles(&dm(&gp.a_d).view((0, 0), (np, np)).into_owned()))
        .collect();
    assert_same_poles(&plant.poles, &expect_open, "plant");
    assert_eq!(dist.poles.len(), 2 * m);
    assert!(dist.poles.iter().all(|z| (z - 1.0).norm() < 1e-12));
    // Closed loop: n_p + n + c_z per point, the separation poles, none left at z = 1.
    assert_eq!(closed.poles.len(), 2 * (np + (np + m) + cz));
    let expect: Vec<_> = art
        .points
        .iter()
        .flat_map(|gp| disturbance_separation_poles(gp, np))
        .collect();
    assert_same_poles(&closed.poles, &expect, "closed loop");
    let nearest_one = closed
        .poles
        .iter()
        .map(|z| (z - 1.0).norm())
        .fold(f64::INFINITY, f64::min);
    assert!(
        nearest_one > 1e-6,
        "a closed-loop pole at z = 1: {nearest_one}"
    );
    // An artifact without the naming convention has no disturbance states.
    art.states[np] = "x3".into();
    assert_eq!(design::plot::disturbance_states(&art), 0);
}
