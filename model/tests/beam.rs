//! Beam models: clamped-free roots, tip-mass modes, FEM convergence.
#![allow(clippy::needless_range_loop)]

use model::beam::{ClampedFree, FemMesh, TipBody, frequency_roots, tip_mass_frequency_equation};
use model::linalg::gen_sym_eig;
use nalgebra::DMatrix;

const GAMMA_L: [f64; 5] = [
    1.875104069,
    4.694091133,
    7.854757438,
    10.995540735,
    14.137168391,
];

#[test]
fn clamped_free_roots_match_the_tabulated_gamma_l() {
    let r = frequency_roots(5, 0.0, 0.0).unwrap();
    for (got, want) in r.iter().zip(GAMMA_L) {
        assert!((got - want).abs() < 1e-8, "γL = {got}, want {want}");
        // and they are roots of cosh·cos = −1
        assert!((got.cosh() * got.cos() + 1.0).abs() < 1e-7 * got.cosh());
    }
}

/// Roots of the closed-form tip-mass equation, found independently (plain bisection on it).
fn closed_form_roots(ratio: f64, n: usize) -> Vec<f64> {
    let f = |b: f64| tip_mass_frequency_equation(b, ratio) / b.cosh();
    let mut out = Vec::new();
    let mut b = 0.01;
    while out.len() < n {
        let (lo, hi) = (b, b + 0.01);
        if f(lo).signum() != f(hi).signum() {
            let (mut a, mut c) = (lo, hi);
            for _ in 0..100 {
                let m = 0.5 * (a + c);
                if f(m).signum() == f(a).signum() {
                    a = m
                } else {
                    c = m
                }
            }
            out.push(0.5 * (a + c));
        }
        b = hi;
    }
    out
}

/// Rayleigh–Ritz with the given shape functions: M = ∫ρaψψᵀ + m_t ψ(L)ψ(L)ᵀ, K = ∫EIψ''ψ''ᵀ by
/// quadrature; returns ω in rad/s.
fn ritz_omega(m: &ClampedFree, tip_mass: f64) -> Vec<f64> {
    let n = m.n();
    let pts = model::beam::quad::composite_gauss4(m.length, 40);
    let mut mm = DMatrix::zeros(n, n);
    let mut kk = DMatrix::zeros(n, n);
    for (x, w) in pts {
        for r in 0..n {
            for c in 0..n {
                mm[(r, c)] += m.rho_a * w * m.eval(r, x)[0] * m.eval(c, x)[0];
                kk[(r, c)] += m.ei * w * m.eval(r, x)[2] * m.eval(c, x)[2];
            }
        }
    }
    for r in 0..n {
        for c in 0..n {
            mm[(r, c)] += tip_mass * m.eval(r, m.length)[0] * m.eval(c, m.length)[0];
        }
    }
    gen_sym_eig(&mm, &kk)
        .unwrap()
        .0
        .iter()
        .map(|l| l.sqrt())
        .collect()
}

#[test]
fn tip_mass_modes_match_the_tip_mass_frequency_equation() {
    let (l, ei, rho_a) = (0.6, 4.725, 0.243);
    for ratio in [0.0, 0.1, 0.25, 0.5, 1.0, 1.5, 2.0] {
        let tip = TipBody {
            mass: ratio * rho_a * l,
            inertia: 0.0,
            static_moment: 0.0,
        };
        let modes = ClampedFree::from_params(l, ei, rho_a, tip, 5).unwrap();
        let want = closed_form_roots(ratio, 5);
        let ritz = ritz_omega(&modes, tip.mass);
        for i in 0..5 {
            let beta = modes.gamma[i] * l;
            assert!(
                ((beta - want[i]) / want[i]).abs() < 1e-6,
                "ratio {ratio} mode {i}: βL {beta} vs {}",
                want[i]
            );
            let omega_eq = (ei / rho_a).sqrt() * (want[i] / l).powi(2);
            assert!(((modes.omega[i] - omega_eq) / omega_eq).abs() < 1e-6);
            // The shapes are right: Ritz over them reproduces the same frequencies.
            assert!(
                ((ritz[i] - omega_eq) / omega_eq).abs() < 1e-6,
                "ratio {ratio} mode {i}: Ritz {} vs {omega_eq}",
                ritz[i]
            );
        }
    }
}

#[test]
fn bare_modes_are_normalised_to_unit_tip_and_satisfy_free_end_conditions() {
    let m = ClampedFree::from_params(0.6, 4.725, 0.243, TipBody::default(), 5).unwrap();
    for i in 0..5 {
        let tip = m.eval(i, 0.6);
        assert!((tip[0] - 1.0).abs() < 1e-9, "φ_{i}(L) = {}", tip[0]);
        let g = m.gamma[i];
        assert!(
            tip[2].abs() < 1e-7 * g * g && tip[3].abs() < 1e-7 * g.powi(3),
            "free end: {tip:?}"
        );
        let root = m.eval(i, 0.0);
        assert!(root[0].abs() < 1e-12 && root[1].abs() < 1e-12);
        // φ'''' = γ⁴ φ checked by central differences of φ''
        let (x, h) = (0.37, 1e-4);
        let d4 = (m.eval(i, x + h)[2] - 2.0 * m.eval(i, x)[2] + m.eval(i, x - h)[2]) / (h * h);
        assert!(
            ((d4 - g.powi(4) * m.eval(i, x)[0]) / (g.powi(4) * 1.0)).abs() < 1e-4,
            "mode {i}"
        );
    }
}

#[test]
fn payload_enters_the_fixed_basis_affinely_and_approximates_the_exact_modes() {
    // Basis at payload 0, payload added as m_p ψ(L)ψ(L)ᵀ (eq. 19.6): frequencies approach the exact ones.
    let (l, ei, rho_a) = (0.6, 4.725, 0.243);
    let basis = ClampedFree::from_params(l, ei, rho_a, TipBody::default(), 5).unwrap();
    for ratio in [0.5, 1.0, 2.0] {
        let mp = ratio * rho_a * l;
        let ritz = ritz_omega(&basis, mp);
        let exact = ClampedFree::from_params(
            l,
            ei,
            rho_a,
            TipBody {
                mass: mp,
                inertia: 0.0,
                static_moment: 0.0,
            },
            1,
        )
        .unwrap()
        .omega[0];
        // Ritz is an upper bound and close for the first mode.
        assert!(
            ritz[0] >= exact * (1.0 - 1e-12) && ritz[0] < exact * 1.01,
            "ratio {ratio}: {} vs {exact}",
            ritz[0]
        );
    }
}

#[test]
fn fem_frequencies_converge_monotonically_to_the_modal_ones() {
    let (l, ei, rho_a) = (0.6, 4.725, 0.243);
    let exact = ClampedFree::from_params(l, ei, rho_a, TipBody::default(), 3)
        .unwrap()
        .hz();
    let mut last = [f64::INFINITY; 3];
    for elements in 2..=20 {
        let f = FemMesh::new(l, elements)
            .frequencies(ei, rho_a, TipBody::default())
            .unwrap();
        for i in 0..3 {
            if 2 * elements <= i + 1 {
                continue;
            }
            let err = ((f[i] - exact[i]) / exact[i]).abs();
            assert!(
                err < last[i] || err < 1e-9,
                "mode {i}: error {err} at {elements} elements did not fall below {}",
                last[i]
            );
            last[i] = err;
            if elements == 20 {
                assert!(err < 0.005, "mode {i}: {err}");
            }
        }
    }
}

#[test]
fn fem_with_tip_mass_agrees_with_the_exact_tip_mass_modes() {
    let (l, ei, rho_a) = (0.6, 4.725, 0.243);
    let tip = TipBody {
        mass: 0.1,
        inertia: 2e-4,
        static_moment: 0.0,
    };
    let exact = ClampedFree::from_params(l, ei, rho_a, tip, 3).unwrap().hz();
    let f = FemMesh::new(l, 20).frequencies(ei, rho_a, tip).unwrap();
    for i in 0..3 {
        assert!(
            ((f[i] - exact[i]) / exact[i]).abs() < 1e-4,
            "mode {i}: {} vs {}",
            f[i],
            exact[i]
        );
    }
}

/// A tip body reaching beyond the tip (link 2 locked straight on link 1): its static
/// moment enters the frequency equation and the shapes. The modes satisfy the tip conditions
/// EI φ'' = ω²(Sφ + Jφ') and EI φ''' = −ω²(mφ + Sφ'), are orthonormal (to ρaL/4) under the mass
/// operator with the body's [[m, S], [S, J]], and agree with a fine FEM mesh carrying the same body.
/// Without S the first frequency is 16 % high (`gravity_chain.rs` has the arm-level comparison).
#[test]
fn tip_body_with_static_moment_sets_frequencies_shapes_and_orthogonality() {
    let (l, ei, rho_a) = (0.5, 11.2, 0.324);
    let (m2, l2, mp) = (0.0365, 0.45, 0.1);
    let tip = TipBody {
        mass: 0.22 + m2 + mp,
        static_moment: 0.5 * m2 * l2 + mp * l2,
        inertia: 6e-5 + 4e-4 + m2 * l2 * l2 / 3.0 + mp * l2 * l2,
    };
    let modes = ClampedFree::from_params(l, ei, rho_a, tip, 4).unwrap();
    for i in 0..4 {
        let w2 = modes.omega[i].powi(2);
        let t = modes.eval(i, l);
        let scale = ei * (t[2].abs() + t[3].abs() * l);
        let r1 = ei * t[2] - w2 * (tip.static_moment * t[0] + tip.inertia * t[1]);
        let r2 = ei * t[3] + w2 * (tip.mass * t[0] + tip.static_moment * t[1]);
        assert!(
            r1.abs() < 1e-8 * scale && r2.abs() < 1e-8 * scale,
            "mode {i}: tip residuals {r1:e} {r2:e} (scale {scale:e})"
        );
    }
    let pts = model::beam::quad::composite_gauss4(l, 64);
    for i in 0..4 {
        for j in 0..4 {
            let (ti, tj) = (modes.eval(i, l), modes.eval(j, l));
            let mut m = tip.mass * ti[0] * tj[0]
                + tip.static_moment * (ti[0] * tj[1] + ti[1] * tj[0])
                + tip.inertia * ti[1] * tj[1];
            for &(x, w) in &pts {
                m += rho_a * w * modes.eval(i, x)[0] * modes.eval(j, x)[0];
            }
            let want = if i == j { 0.25 * rho_a * l } else { 0.0 };
            assert!(
                (m - want).abs() < 1e-9 * rho_a * l,
                "modal mass ({i}, {j}) = {m}, want {want}"
            );
        }
    }
    let fem = FemMesh::new(l, 40).frequencies(ei, rho_a, tip).unwrap();
    let exact = modes.hz();
    for i in 0..3 {
        assert!(
            (fem[i] / exact[i] - 1.0).abs() < 1e-5,
            "mode {i}: FEM {} Hz vs exact {} Hz",
            fem[i],
            exact[i]
        );
    }
    let no_moment = ClampedFree::from_params(
        l,
        ei,
        rho_a,
        TipBody {
            static_moment: 0.0,
            ..tip
        },
        1,
    )
    .unwrap();
    assert!(no_moment.hz()[0] > 1.1 * exact[0]);
}
