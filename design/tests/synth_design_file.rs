//! Design-file validation: every malformed field is an error naming the file, field and value.

use design::synth::{Design, PerItem, ProcessNoise};

const GOOD: &str = r#"
ts = 0.002
integral = true
[weights]
q_p = [400.0, 300.0]
q_v = 1.0
q_i = 1.0e-3
r = [1.0, 2.0]
[noise]
q_w = 0.5
[[schedule.axes]]
var = "theta_b2"
min = -1.0
max = 1.0
points = 5
[[schedule.axes]]
var = "payload"
grid = [0.0, 0.1]
[limits]
u_max = 8.0
[goals]
settling_time_s = 1.5
"#;

#[test]
fn shipped_design_files_parse() {
    for f in [
        "design-1dof.toml",
        "design-1dof-fast.toml",
        "design-2dof.toml",
        "design-1dof-vertical.toml",
        "design-2dof-vertical.toml",
    ] {
        let path = format!("{}/../configs/{f}", env!("CARGO_MANIFEST_DIR"));
        let d = Design::load(path.as_ref()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(d.ts, 1e-3);
        assert!(d.integral && d.axes.is_some());
    }
}

#[test]
fn good_file_is_read_as_written() {
    let d = Design::parse(GOOD, "good.toml").unwrap();
    assert_eq!(d.ts, 0.002);
    assert_eq!(d.q_p, PerItem::List(vec![400.0, 300.0]));
    assert_eq!(
        d.q_v.resolve(2, "x", "q_v", "joint").unwrap(),
        vec![1.0, 1.0]
    );
    assert_eq!(d.q_w, ProcessNoise::Velocity(0.5));
    let axes = d.axes.unwrap();
    assert_eq!(axes[0].grid, vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
    assert_eq!(axes[1].var, ctl::AxisVar::Payload);
    assert!(
        d.q_p
            .resolve(3, "good.toml", "weights.q_p", "joint")
            .unwrap_err()
            .to_string()
            .contains("weights.q_p")
    );
}

#[test]
fn each_malformed_field_is_named() {
    let cases: &[(&str, &str, &str)] = &[
        ("ts = 0.002", "ts = -1.0", "ts = -1"),
        ("ts = 0.002", "ts = 0.002\ncolour = 3", "unknown field"),
        ("q_v = 1.0", "q_v = -1.0", "weights.q_v = -1"),
        ("r = [1.0, 2.0]", "r = [1.0, 0.0]", "weights.r[1] = 0"),
        ("q_i = 1.0e-3", "q_i = 0.0", "weights.q_i"),
        ("q_w = 0.5", "q_w = [[1.0, 2.0], [3.0, 1.0]]", "noise.q_w"),
        (
            "var = \"theta_b2\"",
            "var = \"elbow\"",
            "schedule.axes[0].var = elbow",
        ),
        (
            "grid = [0.0, 0.1]",
            "grid = [0.1, 0.0]",
            "schedule.axes[1].grid",
        ),
        ("grid = [0.0, 0.1]", "grid = [-0.1, 0.1]", "payloads"),
        ("points = 5", "points = 1", "schedule.axes[0]"),
        ("u_max = 8.0", "u_max = -8.0", "limits.u_max = -8"),
        ("[weights]\n", "[weights]\nq_x = 1\n", "unknown field"),
    ];
    for (from, to, expect) in cases {
        let text = GOOD.replace(from, to);
        assert_ne!(text, GOOD, "{from}");
        match Design::parse(&text, "bad.toml") {
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("bad.toml") && msg.contains(expect),
                    "{to}: {msg}"
                );
            }
            Ok(_) => panic!("accepted {to}"),
        }
    }
    let missing = GOOD.replace("q_p = [400.0, 300.0]\n", "");
    assert!(
        Design::parse(&missing, "bad.toml")
            .unwrap_err()
            .to_string()
            .contains("q_p")
    );
}
