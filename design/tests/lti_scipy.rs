//! Agreement with scipy's `solve_discrete_are` on the checked-in fixtures
//! (design/fixtures/make_dare_fixtures.py made them).

use design::lti::{dare_residual, dlqe, dlqr};
use nalgebra::DMatrix;
use serde_json::Value;

fn mat(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().expect("matrix rows");
    let r = rows.len();
    let c = rows[0].as_array().expect("matrix row").len();
    DMatrix::from_row_iterator(
        r,
        c,
        rows.iter().flat_map(|row| {
            row.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("number"))
        }),
    )
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

fn fixtures() -> Vec<Value> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/dare_fixtures.json"
    ))
    .expect("fixture file");
    let v: Value = serde_json::from_str(&text).expect("fixture json");
    v["cases"].as_array().expect("cases").clone()
}

#[test]
fn lqr_gain_and_riccati_solution_agree_with_scipy() {
    let cases = fixtures();
    assert!(cases.len() >= 8);
    for c in &cases {
        let name = c["name"].as_str().unwrap();
        let (a, b, q, r) = (mat(&c["a"]), mat(&c["b"]), mat(&c["q"]), mat(&c["r"]));
        let lqr = dlqr(&a, &b, &q, &r).unwrap_or_else(|e| panic!("{name}: {e}"));
        let dk = rel(&lqr.k, &mat(&c["k"]));
        let dx = rel(&lqr.x, &mat(&c["x"]));
        assert!(dk <= 1e-7, "{name}: K differs by {dk:e}");
        assert!(dx <= 1e-7, "{name}: X differs by {dx:e}");
        let res = dare_residual(&a, &b, &q, &r, &lqr.x);
        assert!(res <= 1e-10, "{name}: residual {res:e}");
    }
}

#[test]
fn kalman_gain_and_covariance_agree_with_scipy() {
    for c in &fixtures() {
        let name = c["name"].as_str().unwrap();
        let a = mat(&c["a"]);
        let n = a.nrows();
        let h = n / 2;
        let mut g = DMatrix::zeros(n, h);
        g.view_mut((n - h, 0), (h, h)).fill_with_identity();
        let q_w = DMatrix::identity(h, h) * c["q_w"].as_f64().unwrap();
        let kf = dlqe(&a, &g, &mat(&c["c_m"]), &q_w, &mat(&c["r_v"]))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let dm = rel(&kf.k_est, &mat(&c["k_est"]));
        let dp = rel(&kf.p, &mat(&c["p"]));
        assert!(dm <= 1e-7, "{name}: k_est differs by {dm:e}");
        assert!(dp <= 1e-7, "{name}: P differs by {dp:e}");
        assert!(kf.residual <= 1e-10, "{name}: residual {:e}", kf.residual);
    }
}
