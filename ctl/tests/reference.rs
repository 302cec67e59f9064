//! (h) References: shapes, minimum-jerk limits, the spec parser (garbage rejected with messages,
//! never a panic over many seeded random specs), tables and the shaper.

mod common;

use common::Rng;
use ctl::reference::{Shape, min_jerk, min_jerk_duration};
use ctl::testing::ArtifactBuilder;
use ctl::{Reference, ReferenceContext, ReferenceShaper};

fn ctx(joints: usize) -> ReferenceContext {
    let mut a = ArtifactBuilder::new(2 * joints, joints, 2 * joints, joints).build();
    a.limits.rate_max = (0..joints).map(|j| 0.5 + j as f64).collect();
    let mut c = ReferenceContext::from_artifact(&a);
    c.read_file = |path| match path {
        "ok.csv" => Ok("time,j1\n0,0\n1,1\n3,0\n".to_string()),
        "bad.csv" => Ok("time,j1\n0,0\n0,1\n".to_string()),
        _ => Err(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            "no such file",
        )),
    };
    c
}

fn at(r: &Reference, t: f64) -> Vec<f64> {
    let mut out = vec![f64::NAN; r.joints()];
    r.sample(t, &mut out);
    out
}

#[test]
fn shapes_have_their_textbook_values() {
    let c = ctx(1);
    let r = |s: &str| Reference::parse(s, &c).unwrap();
    assert_eq!(at(&r("step:0.5"), 0.0), [0.5]);
    let s = r("step:0.5@1");
    assert_eq!((at(&s, 0.999), at(&s, 1.0)), (vec![0.0], vec![0.5]));
    assert!((at(&r("ramp:0.2"), 2.5)[0] - 0.5).abs() < 1e-15);
    let ramp = r("ramp:0.2,0.3");
    assert!((at(&ramp, 1.0)[0] - 0.2).abs() < 1e-15);
    assert_eq!(at(&ramp, 1.6), [0.3]);
    assert_eq!(at(&r("ramp:0.2,-0.3"), 10.0), [-0.3]);
    let sine = r("sine:0.3,0.5");
    assert!((at(&sine, 0.5)[0] - 0.3).abs() < 1e-15); // quarter period of 0.5 Hz
    assert!(at(&sine, 1.0)[0].abs() < 1e-15);
    let sq = r("square:0.3,0.2");
    assert_eq!(
        (at(&sq, 1.0), at(&sq, 3.0), at(&sq, 6.0)),
        (vec![0.3], vec![-0.3], vec![0.3])
    );
    // A sequence: each segment starts from the previous one's value at its start time.
    let seq = r("seq:step:0.5@0;move:0@4;ramp:-0.1@20");
    assert_eq!(at(&seq, 3.9), [0.5]);
    assert_eq!(at(&seq, 19.0), [0.0]);
    assert!((at(&seq, 21.0)[0] + 0.1).abs() < 1e-15);
    assert!(at(&seq, 5.0)[0] < 0.5 && at(&seq, 5.0)[0] > 0.0);
    // Starting elsewhere: the initial position is the base of everything.
    let mut c2 = ctx(1);
    c2.initial = vec![0.2];
    assert!((at(&Reference::parse("sine:0.1,1@1", &c2).unwrap(), 1.25)[0] - 0.3).abs() < 1e-15);
    assert_eq!(at(&Reference::parse("hold", &c2).unwrap(), 9.0), [0.2]);
}

#[test]
fn per_joint_specs_and_missing_joints_hold() {
    let c = ctx(2);
    let r = Reference::parse("step:0.5|seq:hold;step:-0.3@2", &c).unwrap();
    assert_eq!(at(&r, 1.0), [0.5, 0.0]);
    assert_eq!(at(&r, 2.0), [0.5, -0.3]);
    let r = Reference::parse("step:0.5", &c).unwrap();
    assert_eq!(at(&r, 1.0), [0.5, 0.0]);
    // The second joint's move uses its own rate limit (1.5 rad/s): T = 15·1/(8·1.5) = 1.25 s.
    let r = Reference::parse("move:1|move:1", &c).unwrap();
    assert!((r.end_time() - 15.0 / (8.0 * 0.5)).abs() < 1e-12);
    let j = r.joint_refs().unwrap();
    assert!((j[1].end_time() - 1.25).abs() < 1e-12);
}

#[test]
fn min_jerk_respects_both_limits_and_reaches_the_target() {
    let mut rng = Rng(42);
    for _ in 0..300 {
        let d = rng.uniform(-3.0, 3.0);
        let vmax = rng.uniform(0.05, 2.0);
        let amax = if rng.below(3) == 0 {
            None
        } else {
            Some(rng.uniform(0.05, 5.0))
        };
        let t_end = min_jerk_duration(d, vmax, amax);
        let (mut vpk, mut apk) = (0.0f64, 0.0f64);
        for k in 0..=2000 {
            let (_, v, a) = min_jerk(d, t_end, t_end * k as f64 / 2000.0);
            vpk = vpk.max(v.abs());
            apk = apk.max(a.abs());
        }
        assert!(vpk <= vmax * (1.0 + 1e-12), "v {vpk} > {vmax}");
        if let Some(am) = amax {
            assert!(apk <= am * (1.0 + 1e-12), "a {apk} > {am}");
        }
        // The binding limit is reached (to the sampling resolution): the move is not slower
        // than it has to be.
        let tight_v = vpk >= vmax * (1.0 - 1e-6);
        let tight_a = amax.is_some_and(|am| apk >= am * (1.0 - 1e-3));
        assert!(
            tight_v || tight_a,
            "neither limit binds: v {vpk}/{vmax}, a {apk}/{amax:?}"
        );
        assert_eq!(min_jerk(d, t_end, t_end).0, d);
        assert_eq!(min_jerk(d, t_end, 2.0 * t_end + 1.0), (d, 0.0, 0.0));
        assert_eq!(min_jerk(d, t_end, 0.0), (0.0, 0.0, 0.0));
    }
}

#[test]
fn parsed_move_keeps_the_rate_limit_by_finite_differences() {
    let c = ctx(1);
    let r = Reference::parse("seq:move:0.8@0.5;move:-0.4,0.3,0.6@4", &c).unwrap();
    let dt = 1e-3;
    let mut prev = at(&r, 0.0)[0];
    for k in 1..12000 {
        let t = k as f64 * dt;
        let x = at(&r, t)[0];
        let vmax = if t < 4.0 { 0.5 } else { 0.3 };
        assert!((x - prev).abs() / dt <= vmax * (1.0 + 1e-9), "t = {t}");
        prev = x;
    }
    assert_eq!(at(&r, 3.99), [0.8]);
    assert_eq!(at(&r, 100.0), [-0.4]);
    match r.joint_refs().unwrap()[0].segments[1].shape {
        Shape::Move { vmax, amax, .. } => assert_eq!((vmax, amax), (0.3, Some(0.6))),
        other => panic!("{other:?}"),
    }
}

#[test]
fn garbage_specs_are_rejected_with_messages() {
    let c = ctx(2);
    let cases = [
        ("", "empty reference spec"),
        ("   ", "empty reference spec"),
        ("jump:1", "unknown shape \"jump\""),
        ("step", "step takes 1 argument(s), got 0"),
        ("step:", "step target: \"\" is not a number"),
        ("step:abc", "\"abc\" is not a number"),
        ("step:1,2", "step takes 1 argument(s), got 2"),
        ("step:nan", "out of range"),
        ("step:inf", "out of range"),
        ("step:1e7", "out of range"),
        ("step:1@-2", "start time -2 s must be ≥ 0"),
        ("step:1@x", "start time after '@'"),
        ("step:1@1@2", "start time after '@'"),
        ("sine:0.3", "sine takes 2 argument(s), got 1"),
        ("sine:0.3,0", "sine frequency: 0 must be > 0"),
        ("square:0.3,-1", "square frequency: -1 must be > 0"),
        ("move:0.5,0", "move velocity limit: 0 must be > 0"),
        ("move:0.5,1,2,3", "move takes 1 to 3 arguments, got 4"),
        ("ramp:0,1", "ramp rate must be non-zero"),
        ("seq:step:1;step:2", "segment 2 needs a start time"),
        (
            "seq:step:1@2;step:2@1",
            "segment 2 starts at 1 s, not after segment 1 at 2 s",
        ),
        (
            "seq:step:1@0;seq:step:2@1",
            "seq is allowed only at the start",
        ),
        ("seq:", "empty segment"),
        (
            "step:1|step:2|step:3",
            "3 joint specs joined with '|', but the artifact has 2",
        ),
        ("step:1|", "joint 2, segment 1: empty segment"),
        ("table:", "table needs a file"),
        (
            "table:missing.csv",
            "cannot read table \"missing.csv\": no such file",
        ),
        ("table:bad.csv", "columns"),
    ];
    for (spec, want) in cases {
        let e = Reference::parse(spec, &c).expect_err(spec).to_string();
        assert!(e.contains(want), "{spec:?}: {e}");
        assert!(e.starts_with(&format!("reference spec {spec:?}")), "{e}");
    }
    let c1 = ctx(1);
    let e = Reference::parse("table:bad.csv", &c1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 3: time 0 s does not increase"), "{e}");
}

#[test]
fn tables_interpolate_linearly_and_hold_at_the_ends() {
    let c = ctx(1);
    let r = Reference::parse("table:ok.csv", &c).unwrap();
    assert_eq!(at(&r, -1.0), [0.0]);
    assert_eq!(at(&r, 0.25), [0.25]);
    assert_eq!(at(&r, 2.0), [0.5]);
    assert_eq!(at(&r, 5.0), [0.0]);
    assert_eq!(r.end_time(), 3.0);
    let two = Reference::from_csv("# comment\n\n0, 0, 1\n2, 1, -1\n", 2).unwrap();
    assert_eq!(at(&two, 1.0), [0.5, 0.0]);
    for (text, want) in [
        ("", "no data rows"),
        ("t,a\n", "no data rows"),
        ("t,a,b\n0,1\n", "header has 3 columns, expected 2"),
        ("0,1,2\n", "line 1: 3 columns, expected 2"),
        ("0,1\n1,x\n", "line 2: column 2: \"x\" is not a number"),
        ("0,1\n1,inf\n", "line 2: column 2: inf is not finite"),
        ("1,1\n0.5,0\n", "line 2: time 0.5 s does not increase"),
    ] {
        let e = Reference::from_csv(text, 1).unwrap_err().to_string();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}

/// A random valid spec from the grammar.
fn random_valid(rng: &mut Rng, joints: usize) -> String {
    let num = |rng: &mut Rng, lo: f64, hi: f64| format!("{:.3}", rng.uniform(lo, hi));
    let shape = |rng: &mut Rng| match rng.below(6) {
        0 => "hold".to_string(),
        1 => format!("step:{}", num(rng, -1.0, 1.0)),
        2 => format!("ramp:{},{}", num(rng, 0.01, 1.0), num(rng, -1.0, 1.0)),
        3 => format!("sine:{},{}", num(rng, -0.5, 0.5), num(rng, 0.01, 3.0)),
        4 => format!("square:{},{}", num(rng, -0.5, 0.5), num(rng, 0.01, 3.0)),
        _ => format!(
            "move:{},{},{}",
            num(rng, -1.0, 1.0),
            num(rng, 0.01, 1.0),
            num(rng, 0.01, 3.0)
        ),
    };
    let joint = |rng: &mut Rng| {
        if rng.below(2) == 0 {
            shape(rng)
        } else {
            let n = 1 + rng.below(4);
            let mut t = 0.0;
            (0..n)
                .map(|_| {
                    t += rng.uniform(0.1, 3.0);
                    format!("{}@{t:.3}", shape(rng))
                })
                .collect::<Vec<_>>()
                .join(";")
        }
    };
    (0..joints)
        .map(|_| {
            let j = joint(rng);
            if j.contains('@') {
                format!("seq:{j}")
            } else {
                j
            }
        })
        .collect::<Vec<_>>()
        .join("|")
}

#[test]
fn random_valid_specs_parse_and_sample_finite_values() {
    let mut rng = Rng(2024);
    for joints in 1..=2 {
        let c = ctx(joints);
        for _ in 0..500 {
            let spec = random_valid(&mut rng, joints);
            let r = Reference::parse(&spec, &c).unwrap_or_else(|e| panic!("{spec}: {e}"));
            for _ in 0..20 {
                let v = at(&r, rng.uniform(-1.0, 30.0));
                assert!(v.iter().all(|x| x.is_finite()), "{spec}: {v:?}");
            }
        }
    }
}

#[test]
fn random_garbage_and_mutated_specs_never_panic() {
    let alphabet: Vec<char> = "stepramsinquovehldbl:;,|@.-+0123456789eEnaNif xyz\u{e9}\u{2212}"
        .chars()
        .collect();
    let mut rng = Rng(99);
    let c = ctx(2);
    let (mut ok, mut err) = (0, 0);
    for i in 0..4000 {
        let spec: String = if i % 2 == 0 {
            let len = rng.below(30);
            (0..len)
                .map(|_| alphabet[rng.below(alphabet.len())])
                .collect()
        } else {
            let mut s: Vec<char> = random_valid(&mut rng, 2).chars().collect();
            for _ in 0..1 + rng.below(3) {
                let k = rng.below(s.len() + 1);
                match rng.below(3) {
                    0 if k < s.len() => {
                        s.remove(k);
                    }
                    1 => s.insert(k, alphabet[rng.below(alphabet.len())]),
                    _ if k < s.len() => s[k] = alphabet[rng.below(alphabet.len())],
                    _ => {}
                }
            }
            s.into_iter().collect()
        };
        match std::panic::catch_unwind(|| Reference::parse(&spec, &c)) {
            Ok(Ok(r)) => {
                ok += 1;
                for t in [0.0, 0.5, 3.0, 1e3] {
                    assert!(at(&r, t).iter().all(|x| x.is_finite()), "{spec:?}");
                }
            }
            Ok(Err(e)) => {
                err += 1;
                assert!(!e.to_string().is_empty());
            }
            Err(_) => panic!("parser panicked on {spec:?}"),
        }
    }
    assert!(
        ok > 100 && err > 1000,
        "ok {ok}, err {err}: the generator covers both"
    );
}

#[test]
fn shaper_clamps_and_rate_limits() {
    let (lo, hi, rate, ts) = ([-1.0, -0.5], [1.0, 2.0], [0.5, 2.0], 0.01);
    let mut s = ReferenceShaper::new(&lo, &hi, &rate, ts);
    s.reset(&[0.2, 5.0]);
    assert_eq!(s.last(), &[0.2, 2.0]);
    let mut rng = Rng(8);
    let mut out = [0.0; 2];
    let mut prev = [0.2, 2.0];
    for _ in 0..5000 {
        let r = [
            rng.uniform(-3.0, 3.0),
            if rng.below(10) == 0 {
                f64::NAN
            } else {
                rng.uniform(-3.0, 3.0)
            },
        ];
        s.shape(&r, &mut out);
        for j in 0..2 {
            assert!(out[j] >= lo[j] && out[j] <= hi[j]);
            assert!((out[j] - prev[j]).abs() <= rate[j] * ts * (1.0 + 1e-12));
            if r[j].is_nan() {
                assert_eq!(out[j], prev[j], "NaN holds");
            }
        }
        prev = out;
    }
    // A constant target is reached after |Δ|/(rate·ts) samples, then held exactly.
    s.reset(&[0.0, 0.0]);
    let mut n = 0;
    while out[0] != 0.75 && n < 1000 {
        s.shape(&[0.75, 0.0], &mut out);
        n += 1;
    }
    assert_eq!(n, 150);
}

/// A move may not ask for more acceleration than the rig's `safety.accel_max`, and
/// without its own limit it gets the rig's.
#[test]
fn a_move_beyond_the_rigs_acceleration_limit_is_refused_and_the_rigs_is_the_default() {
    let a = ctl::testing::ArtifactBuilder::new(2, 1, 2, 1).build();
    let mut env = model::load_rig(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../configs/rig1dof-horizontal.toml"
    )))
    .unwrap()
    .envelope();
    env.accel_max = vec![4.0];
    let ctx = ctl::ReferenceContext::for_rig(&a, &env);
    let e = ctl::Reference::parse("move:1.0,2.0,5.0", &ctx)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("exceeds the rig's 4 rad/s² (safety.accel_max)"),
        "{e}"
    );
    ctl::Reference::parse("move:1.0,2.0,3.0", &ctx).unwrap();
    // The default: a 2 rad move allowed 10 rad/s reaches the rig's 4 rad/s², never more.
    let r = ctl::Reference::parse("move:2.0,10.0", &ctx).unwrap();
    let h = 1e-3;
    let at = |t: f64| {
        let mut out = [0.0];
        r.sample(t, &mut out);
        out[0]
    };
    let v = |t: f64| (at(t + h) - at(t - h)) / (2.0 * h);
    let peak = (1..4000)
        .map(|k| ((v(k as f64 * h + h) - v(k as f64 * h - h)) / (2.0 * h)).abs())
        .fold(0.0, f64::max);
    assert!(peak <= 4.0 * 1.01 && peak > 3.5, "peak acceleration {peak}");
}
