//! Model reduction: balanced truncation's measured H∞ error lies between σ_{r+1} and the bound
//! 2·Σ discarded σ; modal truncation keeps its poles exactly; the integrator is kept exactly.

use design::analysis::reduce::{Method, error_grid, hinf_error, reduce};
use design::analysis::{Plant, PlantArgs, response};
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};

fn cfg(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(name)
}

fn fem_1dof() -> Plant {
    Plant::load(&PlantArgs {
        elements: Some(10),
        ..PlantArgs::rig(cfg("rig1dof-horizontal.toml"))
    })
    .unwrap()
}

#[test]
fn balanced_truncation_error_lies_within_the_bound() {
    let plant = fem_1dof();
    let ss = plant.ss();
    for order in [3, 5, 7, 11, 16] {
        let red = reduce(&ss, order, Method::Balanced).unwrap();
        assert_eq!(red.n_unstable, 1, "the hub integrator");
        let r = order - red.n_unstable;
        let bound = red.bound.unwrap();
        let err = hinf_error(&red.stable, &red.stable_reduced, &error_grid(&red.stable));
        eprintln!(
            "order {order}: σ_r+1 = {:.4e}, measured {err:.4e}, bound {bound:.4e}",
            red.hsv[r]
        );
        assert!(
            err <= bound,
            "order {order}: error {err:e} above the bound {bound:e}"
        );
        // No order-r model does better than σ_{r+1} (the Hankel norm of the error): a grid
        // that found less would have missed the peak, or the σ would be wrong.
        assert!(
            err >= red.hsv[r] * (1.0 - 1e-6),
            "order {order}: {err:e} < σ = {:e}",
            red.hsv[r]
        );
        // W V = I: a projection.
        let wv = &red.w * &red.v;
        assert!((wv - DMatrix::<f64>::identity(order, order)).amax() < 1e-8);
    }
}

#[test]
fn modal_truncation_keeps_the_slowest_poles_exactly() {
    let plant = fem_1dof();
    let ss = plant.ss();
    let mut full = design::analysis::poles(&ss.a).unwrap();
    full.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    // The integrator, two arm modes and the real tacho-loop pole: 1 + 4 + 1.
    let red = reduce(&ss, 6, Method::Modal).unwrap();
    let mut kept = design::lti::poles(&red.ss.a).unwrap();
    kept.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    assert_eq!(kept.len(), 6);
    for (k, f) in kept.iter().zip(&full) {
        assert!((k - f).norm() <= 1e-9 * f.norm().max(1.0), "{k} vs {f}");
    }
    // An order that would split a complex pair is refused, naming the order.
    let e = reduce(&ss, 7, Method::Modal).unwrap_err().to_string();
    assert!(e.contains("--order = 7") && e.contains("pairs"), "{e}");
}

#[test]
fn the_integrator_is_kept_exactly() {
    let plant = fem_1dof();
    let ss = plant.ss();
    let (u, y) = (plant.input("u1").unwrap(), plant.output("tip1").unwrap());
    let red = reduce(&ss, 5, Method::Balanced).unwrap();
    // At low frequency the integrator dominates: ω·G(jω) of both agree.
    let w = 1e-4;
    let g = response::siso(&ss, u, y, &[w])[0] * w;
    let gr = response::siso(&red.ss, u, y, &[w])[0] * w;
    assert!((g - gr).norm() < 1e-6 * g.norm(), "{g} vs {gr}");
}

#[test]
fn orders_out_of_range_are_refused() {
    let plant = fem_1dof();
    let ss = plant.ss();
    for order in [0, 43] {
        let e = reduce(&ss, order, Method::Balanced)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--order") && e.contains(&order.to_string()) && e.contains("42"),
            "{e}"
        );
    }
}
