//! Design config parser: text → [`design::synth::Design::parse`].
//!
//! Invariants: a refused file gets a short error (at most [`MAX_MESSAGE`] bytes: long values are
//! cut) naming the file and, for a value error, the field; an accepted one holds only what
//! validation promises (a period `rtd` runs, in [1e-5, 1] s, at most 1024 grid points, finite weights
//! ≥ 0 with r > 0 and some q_i > 0 under integral action, a positive or symmetric process
//! noise, 1 to 3 distinct axes with finite, strictly increasing grids, payloads ≥ 0, finite
//! limits with u_max > 0 and rate_max > 0).

use design::synth::design_file::LimitSpec;
use design::synth::{Design, PerItem, ProcessNoise, SynthError};

/// The name the fuzzed text goes by in messages.
pub const ORIGIN: &str = "fuzz-design.toml";

/// Check one input.
pub fn check(data: &[u8]) {
    let Some(text) = crate::text(data) else {
        return;
    };
    let _ = parse(text);
}

/// Parse `text` as a design file; check the invariants of the verdict. Returns it.
pub fn parse(text: &str) -> Result<Design, SynthError> {
    let verdict = Design::parse(text, ORIGIN);
    match &verdict {
        Ok(d) => accepted(d, text),
        Err(e) => refused(e),
    }
    verdict
}

/// Longest error message: the file, the field, a value cut to 80 characters, what is expected.
pub const MAX_MESSAGE: usize = 1024;

fn refused(e: &SynthError) {
    let msg = e.to_string();
    assert!(
        msg.len() <= MAX_MESSAGE,
        "a {}-byte message: {msg}",
        msg.len()
    );
    assert!(msg.starts_with(ORIGIN), "names no file: {msg}");
    match e {
        SynthError::Parse { message, .. } => assert!(!message.is_empty(), "{msg}"),
        SynthError::Field { field, .. } => {
            assert!(!field.is_empty(), "names no field: {msg}");
            assert!(msg.contains(field.as_str()), "{msg}");
        }
        other => panic!("Design::parse returned a non-parse error: {other}"),
    }
}

fn values(p: &PerItem) -> &[f64] {
    match p {
        PerItem::Scalar(v) => std::slice::from_ref(v),
        PerItem::List(v) => v,
    }
}

fn all(p: &PerItem, ok: impl Fn(f64) -> bool, what: &str) {
    let v = values(p);
    assert!(
        !v.is_empty() && v.iter().all(|&x| x.is_finite() && ok(x)),
        "{what}: {v:?}"
    );
}

fn accepted(d: &Design, text: &str) {
    assert_eq!(d.text, text);
    assert!(
        (ctl::validate::TS_MIN..=ctl::validate::TS_MAX).contains(&d.ts),
        "ts {}",
        d.ts
    );
    all(&d.q_p, |v| v >= 0.0, "q_p");
    all(&d.q_v, |v| v >= 0.0, "q_v");
    all(&d.q_i, |v| v >= 0.0, "q_i");
    all(&d.r, |v| v > 0.0, "r");
    all(&d.q_d, |v| v > 0.0, "q_d");
    if d.integral {
        assert!(
            values(&d.q_i).iter().any(|&v| v > 0.0),
            "integral without q_i"
        );
    }
    if let Some(r_v) = &d.r_v {
        all(r_v, |v| v > 0.0, "r_v");
    }
    match &d.q_w {
        ProcessNoise::Velocity(q) => assert!(q.is_finite() && *q > 0.0, "q_w {q}"),
        ProcessNoise::Full(m) => {
            let n = m.len();
            assert!(n > 0);
            for (i, row) in m.iter().enumerate() {
                assert_eq!(row.len(), n, "q_w not square");
                for (j, &v) in row.iter().enumerate() {
                    assert!(v.is_finite() && v == m[j][i], "q_w[{i}][{j}] = {v}");
                }
            }
        }
    }
    if let Some(axes) = &d.axes {
        assert!((1..=3).contains(&axes.len()), "{} axes", axes.len());
        let points: usize = axes.iter().map(|a| a.grid.len()).product();
        assert!(
            points <= ctl::validate::MAX_GRID_POINTS,
            "{points} grid points accepted"
        );
        for (i, ax) in axes.iter().enumerate() {
            assert!(axes[..i].iter().all(|o| o.var != ax.var), "axis twice");
            let g = &ax.grid;
            assert!(!g.is_empty() && g.iter().all(|v| v.is_finite()), "{g:?}");
            assert!(g.windows(2).all(|w| w[0] < w[1]), "not increasing: {g:?}");
            if ax.var == ctl::AxisVar::Payload {
                assert!(g[0] >= 0.0, "negative payload {g:?}");
            }
        }
    }
    limits(&d.limits);
}

fn limits(l: &LimitSpec) {
    for (p, positive) in [
        (&l.u_min, false),
        (&l.u_max, true),
        (&l.joint_min, false),
        (&l.joint_max, false),
        (&l.rate_max, true),
    ] {
        if let Some(p) = p {
            all(p, |v| !positive || v > 0.0, "limit");
        }
    }
    for v in [&l.y_min, &l.y_max].into_iter().flatten() {
        assert!(v.iter().all(|x| x.is_finite()), "{v:?}");
    }
}
