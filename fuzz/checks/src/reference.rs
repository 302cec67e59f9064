//! Reference-spec parser: text → [`ctl::Reference::parse`] (the spec grammar and, for
//! `table:`, the CSV table) → sampling → [`ctl::ReferenceShaper`].
//!
//! Input layout: a leading context byte, then the spec, then (after the first newline) the text
//! a `table:` spec reads as its file. Context bytes `1`–`4`: 1 or 2 joints (`1`, `3`: one),
//! without (`1`, `2`) or with (`3`, `4`) an acceleration limit for moves; any other byte is
//! taken as `1`. Seeds read naturally: `2move:0.5|seq:hold;step:-0.3@2`.
//!
//! Invariants: a refused spec gets a [`ctl::CtlError::Spec`] error quoting it (cut to 80
//! characters) in a message of at most 1 KB; an accepted one
//! has one reference per joint, finite values at all times, table values interpolated within
//! their neighbours, moves within their velocity and acceleration limits, a constant value
//! after its end time; shaped, it stays in the joint range and within the rate limit.

use ctl::reference::{Shape, Table, min_jerk};
use ctl::{CtlError, Reference, ReferenceContext, ReferenceShaper};
use std::cell::RefCell;

/// Sampling period of the shaper, s.
const TS: f64 = 1e-3;
/// Joint ranges of the context, rad.
const JOINT_MIN: [f64; 2] = [-1.5, -2.0];
const JOINT_MAX: [f64; 2] = [1.5, 2.0];
const RATE_MAX: [f64; 2] = [2.0, 1.5];
const ACCEL_MAX: [f64; 2] = [4.0, 3.0];

thread_local! {
    /// The text a `table:` spec reads (the part of the input after the first newline).
    static TABLE: RefCell<String> = const { RefCell::new(String::new()) };
}

fn read_table(_path: &str) -> std::io::Result<String> {
    let t = TABLE.with(|t| t.borrow().clone());
    if t.is_empty() {
        Err(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            "no table in the input",
        ))
    } else {
        Ok(t)
    }
}

/// The context a leading byte selects (see the module doc).
pub fn context(byte: u8) -> ReferenceContext {
    let (joints, accel) = match byte {
        b'2' => (2, false),
        b'3' => (1, true),
        b'4' => (2, true),
        _ => (1, false),
    };
    ReferenceContext {
        joints,
        initial: vec![0.1, -0.2][..joints].to_vec(),
        rate_max: RATE_MAX[..joints].to_vec(),
        accel_max: accel.then(|| ACCEL_MAX[..joints].to_vec()),
        read_file: read_table,
    }
}

/// Check one input.
pub fn check(data: &[u8]) {
    let Some((&ctx_byte, rest)) = data.split_first() else {
        return;
    };
    let Some(text) = crate::text(rest) else {
        return;
    };
    let (spec, table) = text.split_once('\n').unwrap_or((text, ""));
    TABLE.with(|t| *t.borrow_mut() = table.to_string());
    let ctx = context(ctx_byte);
    let _ = parse_and_sample(spec, &ctx);
    if let Ok(tab) = Table::parse_csv(table, ctx.joints) {
        table_within_rows(&tab);
    }
}

/// Between two rows, a table's value lies between theirs (and is finite).
pub fn table_within_rows(tab: &Table) {
    let nj = tab.joints;
    let mut out = [f64::NAN; 2];
    for (k, w) in tab.times.windows(2).enumerate() {
        for f in [0.0, 0.25, 0.5, 0.999] {
            let t = w[0] * (1.0 - f) + w[1] * f;
            if !(t >= w[0] && t < w[1]) {
                continue; // rounds onto a row
            }
            tab.sample(t, &mut out[..nj]);
            for (j, &v) in out[..nj].iter().enumerate() {
                let (a, b) = (tab.values[k * nj + j], tab.values[(k + 1) * nj + j]);
                assert!(
                    v.is_finite() && v >= a.min(b) && v <= a.max(b),
                    "table r{j}({t}) = {v} outside [{a}, {b}]"
                );
            }
        }
    }
}

/// Parse `spec` in `ctx`; check the invariants of the verdict. Returns it.
pub fn parse_and_sample(spec: &str, ctx: &ReferenceContext) -> Result<Reference, CtlError> {
    let r = Reference::parse(spec, ctx);
    match &r {
        Ok(r) => accepted(r, ctx),
        Err(CtlError::Spec { spec: s, message }) => {
            let quoted = model::files::cut(spec, model::files::QUOTE_CHARS);
            assert_eq!(s, &quoted, "the error quotes another spec");
            assert!(!message.is_empty(), "spec error without a message");
            let msg = r.as_ref().err().map(|e| e.to_string()).unwrap_or_default();
            assert!(msg.len() <= 1024, "a {}-byte message: {msg}", msg.len());
        }
        Err(other) => panic!("Reference::parse returned a non-spec error: {other}"),
    }
    r
}

/// The times a reference is sampled at: a fixed spread, each segment's start, and the end.
fn times(r: &Reference) -> Vec<f64> {
    let mut t = vec![0.0, 1e-3, 0.25, 0.5, 1.0, 2.5, 10.0, 100.0, 1e4];
    for j in r.joint_refs().unwrap_or(&[]) {
        for s in &j.segments {
            t.extend([s.t0, s.t0 + 1e-3, s.t0 + s.duration * 0.5]);
        }
    }
    let end = r.end_time();
    t.extend([end, end + 1.0]);
    // A run lasts less than 1e12 s; beyond, an unbounded ramp may overflow, as it should.
    t.retain(|t| (0.0..=MAX_T).contains(t));
    t
}

/// The longest time a reference is sampled at, s.
const MAX_T: f64 = 1e12;

fn accepted(r: &Reference, ctx: &ReferenceContext) {
    let nj = ctx.joints;
    assert_eq!(r.joints(), nj);
    let mut out = [f64::NAN; 2];
    for t in times(r) {
        r.sample(t, &mut out[..nj]);
        assert!(out[..nj].iter().all(|v| v.is_finite()), "r({t}) = {out:?}");
    }
    let end = r.end_time();
    assert!(!end.is_nan(), "end time {end}");
    // (A table may end before 0, when all its times are negative.)
    if end.abs() < MAX_T {
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        r.sample(end + 1e-6 * (1.0 + end), &mut a[..nj]);
        r.sample(end + 1e6, &mut b[..nj]);
        assert_eq!(a, b, "the reference changes after its end time {end}");
    }
    for j in r.joint_refs().unwrap_or(&[]) {
        for s in &j.segments {
            moves_within_limits(s);
        }
    }
    shaped(r, ctx);
}

/// A minimum-jerk move's peak velocity and acceleration respect the limits it was built with.
fn moves_within_limits(s: &ctl::reference::Segment) {
    let Shape::Move { target, vmax, amax } = s.shape else {
        return;
    };
    let d = target - s.start;
    for k in 0..=20 {
        let (_, v, a) = min_jerk(d, s.duration, s.duration * f64::from(k) / 20.0);
        assert!(v.abs() <= vmax * (1.0 + 1e-9), "move velocity {v} > {vmax}");
        if let Some(am) = amax {
            assert!(a.abs() <= am * (1.0 + 1e-9), "move acceleration {a} > {am}");
        }
    }
}

/// Shaped, the reference stays in range and within the rate limit.
fn shaped(r: &Reference, ctx: &ReferenceContext) {
    let nj = ctx.joints;
    let mut sh = ReferenceShaper::new(&JOINT_MIN[..nj], &JOINT_MAX[..nj], &RATE_MAX[..nj], TS);
    sh.reset(&ctx.initial);
    let mut prev: Vec<f64> = sh.last().to_vec();
    let (mut raw, mut out) = ([0.0; 2], [0.0; 2]);
    for k in 0..400u32 {
        // Dense at first, then sparse, so that late segments are reached too.
        let t = if k < 200 {
            f64::from(k) * TS
        } else {
            f64::from(k - 199) * 0.25
        };
        r.sample(t, &mut raw[..nj]);
        sh.shape(&raw[..nj], &mut out[..nj]);
        for j in 0..nj {
            let v = out[j];
            assert!(v >= JOINT_MIN[j] && v <= JOINT_MAX[j], "shaped r{j} = {v}");
            let step = (v - prev[j]).abs();
            assert!(
                step <= RATE_MAX[j] * TS * (1.0 + 1e-9),
                "shaped step {step}"
            );
            prev[j] = v;
        }
    }
}
