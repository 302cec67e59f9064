//! `--model ss.json`: a user's state-space model, one grid point, through the artifact file.

use design::synth::{Design, SynthError, UserModel, synth_model};
use nalgebra::DMatrix;
use std::path::PathBuf;

#[path = "support/cli.rs"]
mod cli;

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("synth-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Hub integrator with a bending mode, continuous (the kind of model identified on a rig).
const SS: &str = r#"{
  "continuous": true,
  "a": [[0,0,1,0],[0,0,0,1],[0,2,-3,0],[0,-355,0,-0.38]],
  "b": [[0],[0],[40],[-60]],
  "c_m": [[1,0,0,0],[0,0,1,0],[0,50,0,0]],
  "c_p": [[1,0.4,0,0]],
  "c_v": [[0,0,1,0.4]],
  "states": ["theta", "q", "dtheta", "dq"],
  "measurements": [{"name": "pot", "unit": "rad"}, {"name": "tacho", "unit": "rad/s"}, "strain"]
}"#;

const DESIGN: &str = r#"
ts = 0.001
integral = true
[weights]
q_p = 400.0
q_v = 1.0
q_i = 1.0e-3
r = 1.0
[noise]
q_w = 0.01
r_v = [1e-7, 1e-5, 0.25]
"#;

fn mat(m: &ctl::Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

#[test]
fn model_json_gives_a_valid_artifact_that_round_trips() {
    let model = tmp("ss.json", SS);
    let design = Design::parse(DESIGN, "design.toml").unwrap();
    let s = synth_model(&model, &design).unwrap();
    let a = &s.artifact;
    assert!(a.axes.is_empty() && a.points.len() == 1);
    assert!(a.worst_rho < 1.0 && a.worst_rho == a.points[0].rho);
    assert_eq!(
        a.joint_angle_measurement,
        vec![0],
        "the pot row is closest to c_p"
    );
    assert_eq!(a.measurements[2].unit, "1");
    assert!(s.max_residual <= 1e-10);
    let p = &a.points[0];
    // Feed-forward: (A_d − I) N_x + B_d N_u = 0 and C_p N_x = I.
    let (ad, bd, cc) = (mat(&p.a_d), mat(&p.b_d), mat(&p.c_c));
    let (nx, nu) = (mat(&p.n_x), mat(&p.n_u));
    // 4 model states and the input-disturbance state of the estimator (on by default).
    assert_eq!(ad.nrows(), 5);
    assert_eq!(a.states.last().map(String::as_str), Some("d_u1"));
    let eq = (&ad - DMatrix::identity(5, 5)) * &nx + &bd * &nu;
    assert!(eq.amax() <= 1e-12, "{eq}");
    assert!(((cc.rows(0, 1) * &nx)[0] - 1.0).abs() <= 1e-12);
    // The file round trip gives bit-identical matrices.
    let out = tmp("ctl.bin", "");
    ctl::save(&out, a).unwrap();
    let back = ctl::load(&out).unwrap();
    assert_eq!(&back, a);
}

#[test]
fn discrete_model_must_match_the_design_period() {
    let (ad, bd) = design::lti::c2d(
        &DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -2.0]),
        &DMatrix::from_row_slice(2, 1, &[0.0, 30.0]),
        0.002,
    )
    .unwrap();
    let rows = |m: &DMatrix<f64>| {
        let r: Vec<Vec<f64>> = (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect();
        serde_json::to_string(&r).unwrap()
    };
    let text = format!(
        r#"{{"continuous": false, "ts": 0.002, "a": {}, "b": {}, "c_m": [[1,0],[0,1]], "c_p": [[1,0]],
            "c_v": [[0,1]], "states": ["th","w"], "measurements": ["pot","tacho"]}}"#,
        rows(&ad),
        rows(&bd)
    );
    let model = tmp("discrete.json", &text);
    let d1 = Design::parse(
        &DESIGN
            .replace("ts = 0.001", "ts = 0.002")
            .replace("[1e-7, 1e-5, 0.25]", "1e-6"),
        "d.toml",
    )
    .unwrap();
    let s = synth_model(&model, &d1).unwrap();
    // The artifact holds the estimator's model [A_d B_d; 0 I] (input-disturbance state): its
    // plant block is the file's A_d bit for bit.
    let got = mat(&s.artifact.points[0].a_d);
    assert_eq!(got.shape(), (3, 3));
    assert_eq!(got.view((0, 0), (2, 2)).into_owned(), ad);
    assert!((got.view((0, 2), (2, 1)) - &bd).amax() <= 1e-15);
    assert_eq!(
        got.row(2).iter().copied().collect::<Vec<_>>(),
        vec![0.0, 0.0, 1.0]
    );
    let d2 = Design::parse(&DESIGN.replace("[1e-7, 1e-5, 0.25]", "1e-6"), "d.toml").unwrap();
    let e = synth_model(&model, &d2).unwrap_err().to_string();
    assert!(
        e.contains("discrete.json") && e.contains("ts = 0.002"),
        "{e}"
    );
}

#[test]
fn user_model_errors_name_file_field_and_value() {
    let cases: &[(&str, &str, &str)] = &[
        ("\"b\": [[0],[0],[40],[-60]]", "\"b\": [[0],[0],[40]]", "b"),
        ("\"c_p\": [[1,0.4,0,0]]", "\"c_p\": [[1,0.4,0]]", "c_p"),
        ("[0,-355,0,-0.38]", "[0,-355,0,1e999]", "number"),
        (
            "\"states\": [\"theta\", \"q\", \"dtheta\", \"dq\"]",
            "\"states\": [\"theta\"]",
            "states",
        ),
        (
            "\"continuous\": true",
            "\"continuous\": true, \"extra\": 1",
            "unknown field",
        ),
    ];
    for (from, to, expect) in cases {
        let text = SS.replace(from, to);
        assert_ne!(text, SS, "{from}");
        match UserModel::parse(&text, "bad.json", "bad") {
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains("bad.json") && msg.contains(expect), "{msg}");
            }
            Ok(_) => panic!("accepted {to}"),
        }
    }
}

#[test]
fn missing_noise_and_uncontrollable_model_are_clear_errors() {
    let model = tmp("ss2.json", SS);
    let no_rv = Design::parse(&DESIGN.replace("r_v = [1e-7, 1e-5, 0.25]", ""), "d.toml").unwrap();
    let e = synth_model(&model, &no_rv).unwrap_err().to_string();
    assert!(e.contains("noise.r_v"), "{e}");
    // Input that reaches nothing: the hub integrator cannot be stabilised.
    let dead = tmp(
        "dead.json",
        &SS.replace("[[0],[0],[40],[-60]]", "[[0],[0],[0],[0]]"),
    );
    let design = Design::parse(DESIGN, "d.toml").unwrap();
    match synth_model(&dead, &design) {
        Err(SynthError::Numerics { stage, source, .. }) => {
            assert_eq!(stage, "LQR");
            assert!(source.to_string().contains("not stabilisable"), "{source}");
        }
        other => panic!("{other:?}"),
    }
}

/// `design linearize --json` writes the schema `design synth --model` reads: the rig's model at an
/// operating point, synthesised from the file, has the discrete plant of the file's A and B and
/// its C_c, whose rows the reader split into positions and velocities.
#[test]
fn linearize_json_is_a_model_that_synth_reads() {
    let root = cli::root();
    let run = |args: &[&str]| cli::design_ok(&root, args);
    let json = run(&[
        "linearize",
        "configs/rig1dof-horizontal.toml",
        "--payload",
        "0.1",
        "--json",
    ]);
    let model = tmp("linearized.json", &json);
    let bin = tmp("linearized.bin", "");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let r_v = cli::noise_by_unit(&v);
    let design = DESIGN.replace("r_v = [1e-7, 1e-5, 0.25]", &format!("r_v = {r_v:?}"));
    run(&[
        "synth",
        "--model",
        model.to_str().unwrap(),
        "--design",
        tmp("linearized.toml", &design).to_str().unwrap(),
        "-o",
        bin.to_str().unwrap(),
    ]);
    let a = ctl::load(&bin).unwrap();
    let m = |key: &str| {
        let rows: Vec<Vec<f64>> = serde_json::from_value(v[key].clone()).unwrap();
        DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    };
    let (ac, bc, cc) = (m("a"), m("b"), m("c_c"));
    let n = ac.nrows();
    let (ad, bd) = design::lti::c2d(&ac, &bc, a.ts).unwrap();
    let p = &a.points[0];
    let (pa, pb, pc) = (mat(&p.a_d), mat(&p.b_d), mat(&p.c_c));
    assert!((pa.view((0, 0), (n, n)) - &ad).amax() <= 1e-12);
    assert!((pb.rows(0, n) - &bd).amax() <= 1e-12);
    assert_eq!(pc.view((0, 0), (cc.nrows(), n)), cc);
    let states: Vec<String> = serde_json::from_value(v["states"].clone()).unwrap();
    assert_eq!(a.states[..n], states[..]);
    assert_eq!(a.measurements.len(), m("c_m").nrows());
}

#[test]
fn controlled_rows_as_c_c_must_be_whole_and_not_given_twice() {
    let design = Design::parse(DESIGN, "design.toml").unwrap();
    let with_cc = |extra: &str| {
        SS.replace(
            r#""c_p": [[1,0.4,0,0]],
  "c_v": [[0,0,1,0.4]],"#,
            extra,
        )
    };
    let split = tmp(
        "cc.json",
        &with_cc(r#""c_c": [[1,0.4,0,0],[0,0,1,0.4]], "controlled": ["tip", "dtip"],"#),
    );
    let whole = synth_model(&tmp("ss-whole.json", SS), &design).unwrap();
    let from_cc = synth_model(&split, &design).unwrap();
    assert_eq!(from_cc.artifact.points, whole.artifact.points);
    for (name, extra, needle) in [
        (
            "odd.json",
            r#""c_c": [[1,0.4,0,0]],"#,
            "even number of rows",
        ),
        (
            "twice.json",
            r#""c_p": [[1,0.4,0,0]], "c_v": [[0,0,1,0.4]], "c_c": [[1,0.4,0,0],[0,0,1,0.4]],"#,
            "either c_p and c_v, or c_c",
        ),
        ("none.json", "", "either c_p and c_v, or c_c"),
    ] {
        let err = synth_model(&tmp(name, &with_cc(extra)), &design).unwrap_err();
        assert!(err.to_string().contains(needle), "{name}: {err}");
    }
}
