//! Shared by the DARE benchmarks: the scipy fixtures (design/fixtures/dare_fixtures.json).

use nalgebra::DMatrix;
use serde_json::Value;

pub struct Case {
    pub name: String,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
}

fn mat(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().expect("rows");
    let c = rows[0].as_array().expect("row").len();
    DMatrix::from_row_iterator(
        rows.len(),
        c,
        rows.iter().flat_map(|r| {
            r.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("number"))
        }),
    )
}

/// The rig-like cases (n = 6, 12, 18, 30, 40).
pub fn rig_cases() -> Vec<Case> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/dare_fixtures.json"
    ))
    .expect("fixtures");
    let v: Value = serde_json::from_str(&text).expect("json");
    v["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .filter(|c| c["name"].as_str().unwrap_or("").starts_with("rig_"))
        .map(|c| Case {
            name: c["name"].as_str().unwrap().into(),
            a: mat(&c["a"]),
            b: mat(&c["b"]),
            q: mat(&c["q"]),
            r: mat(&c["r"]),
        })
        .collect()
}

pub fn config(f: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(format!("{}/../configs/{f}", env!("CARGO_MANIFEST_DIR")))
}
