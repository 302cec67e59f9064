//! Telemetry command decoder and validator: raw bytes → [`Command`]s (as a foreign client puts
//! them into shared memory) → [`rtd::telemetry::validate`] → the action the loop takes
//! ([`rtd::looping::CtlLaw`]'s `command`/`start`, then a controller step).
//!
//! The input is a stream of 40-byte records in the documented `#[repr(C)]` layout of
//! `FlexarmCommandV1`: `kind` u32, `id` u32, `args` 4 × f64, little-endian (the first 64 are
//! used; a short tail is ignored). The controller is a hand-built 2-joint artifact with a
//! θ_b2 × payload schedule.
//!
//! Invariants: a validated command has a known kind, finite arguments, used arguments inside
//! the controller's limits and unused ones 0, and the controller accepts it; a rejection's
//! reason is true of the command and fits the event text. Whatever the commands, and even if
//! unvalidated commands reached the law, every step gives finite voltages within the limits or
//! a fault with all outputs at 0 V, and the shaped reference stays in the joint range.

use ctl::testing::ArtifactBuilder;
use ctl::{Artifact, AxisVar, Mat, Reference};
use rtd::looping::{CtlLaw, Law};
use rtd::telemetry::{
    Command, CommandKind, CommandLimits, Event, EventKind, LoopState, Rejection, validate,
};
use std::sync::OnceLock;

/// Size of one command record, bytes.
pub const RECORD: usize = 40;
/// Most commands taken from one input.
pub const MAX_COMMANDS: usize = 64;

/// Decode one record (see the module doc for the layout).
pub fn decode(b: &[u8; RECORD]) -> Command {
    let u32_at = |k: usize| u32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
    let f64_at = |k: usize| {
        let mut w = [0u8; 8];
        w.copy_from_slice(&b[k..k + 8]);
        f64::from_le_bytes(w)
    };
    Command {
        kind: u32_at(0),
        id: u32_at(4),
        args: [f64_at(8), f64_at(16), f64_at(24), f64_at(32)],
    }
}

/// Encode a command as a record (for seeds and tests).
pub fn encode(c: &Command) -> [u8; RECORD] {
    let mut b = [0u8; RECORD];
    b[0..4].copy_from_slice(&c.kind.to_le_bytes());
    b[4..8].copy_from_slice(&c.id.to_le_bytes());
    for (k, a) in c.args.iter().enumerate() {
        b[8 + 8 * k..16 + 8 * k].copy_from_slice(&a.to_le_bytes());
    }
    b
}

/// The controller the commands act on: 2 joints, u within ±10 V, joints within ±1.5 and
/// ±2.0 rad, a payload axis 0..0.5 kg; gains that saturate on large references.
pub fn artifact() -> Artifact {
    let b = ArtifactBuilder::new(4, 2, 4, 2)
        .axis(AxisVar::Theta2, &[-1.0, 1.0])
        .axis(AxisVar::Payload, &[0.0, 0.5])
        .point(|at, pt| {
            let g = 1.0 + at[1];
            pt.k_c = Mat::from_rows(&[&[0.5 * g, 0.0, 0.1, 0.0], &[0.0, 0.4 * g, 0.0, 0.1]]);
            pt.n_u = Mat::from_rows(&[&[20.0, 0.0], &[0.0, 20.0]]);
            pt.n_x = Mat::from_rows(&[&[1.0, 0.0], &[0.0, 1.0], &[0.0, 0.0], &[0.0, 0.0]]);
        });
    let mut l = b.default_limits();
    l.joint_min = vec![-1.5, -2.0];
    l.joint_max = vec![1.5, 2.0];
    l.rate_max = vec![1.0, 1.5];
    b.limits(l).build()
}

struct Fixture {
    law: CtlLaw,
    limits: CommandLimits,
    a: Artifact,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let a = artifact();
        let hold = Reference::parse("hold|hold", &ctl::ReferenceContext::from_artifact(&a))
            .expect("hold parses");
        Fixture {
            law: CtlLaw::new(&a, hold).expect("the fixture artifact is valid"),
            limits: CommandLimits::from_artifact(&a),
            a,
        }
    })
}

/// Check one input.
pub fn check(data: &[u8]) {
    let f = fixture();
    let mut law = f.law.clone();
    let mut raw_law = f.law.clone();
    let y = [0.0; 4];
    law.start(&y);
    raw_law.start(&y);
    let mut u = [f64::NAN; 2];
    let records = data.chunks_exact(RECORD).take(MAX_COMMANDS);
    for (i, rec) in records.enumerate() {
        let c = decode(rec.try_into().expect("chunks_exact"));
        match validate(&c, &f.limits) {
            Ok(kind) => {
                accepted(&c, kind, &f.limits);
                act(&mut law, &c, kind, &y);
            }
            Err(r) => rejected(&c, r),
        }
        // The loop acts only on validated commands; the law must stay safe even without that.
        if let Some(kind) = c.kind() {
            let _ = raw_law.command(&c);
            if kind == CommandKind::Start {
                raw_law.start(&y);
            }
        }
        let t = i as f64 * f.a.ts;
        step_is_safe(&mut law, t, &y, &mut u, &f.a);
        step_is_safe(&mut raw_law, t, &y, &mut u, &f.a);
    }
}

/// What the loop does with a validated command (`RtLoop::command`): start, stop, or the law's.
fn act(law: &mut CtlLaw, c: &Command, kind: CommandKind, y: &[f64]) {
    match kind {
        CommandKind::Start => law.start(y),
        CommandKind::Stop => {}
        _ => {
            if let Err(why) = law.command(c) {
                panic!("the law refused validated {c:?}: {why}");
            }
        }
    }
}

fn accepted(c: &Command, kind: CommandKind, l: &CommandLimits) {
    assert_eq!(CommandKind::from_code(c.kind), Some(kind));
    assert!(c.args.iter().all(|a| a.is_finite()), "{c:?}");
    let used = match kind {
        CommandKind::Reference => {
            for j in 0..l.n_j {
                let v = c.args[j];
                assert!(v >= l.joint_min[j] && v <= l.joint_max[j], "{c:?}");
            }
            l.n_j
        }
        CommandKind::PayloadOverride => {
            assert!(
                c.args[0] >= l.payload_min && c.args[0] <= l.payload_max,
                "{c:?}"
            );
            1
        }
        _ => 0,
    };
    assert!(
        c.args[used..].iter().all(|&a| a == 0.0),
        "unused args: {c:?}"
    );
}

/// The rejection is true of the command, and its text fits an event.
fn rejected(c: &Command, r: Rejection) {
    match r {
        Rejection::UnknownKind(k) => assert!(k == c.kind && c.kind().is_none()),
        Rejection::NotFinite { arg, .. } => assert!(!c.args[arg].is_finite()),
        Rejection::ReferenceRange {
            joint,
            value,
            min,
            max,
        } => assert!(value == c.args[joint] && !(value >= min && value <= max)),
        Rejection::PayloadRange { value, min, max } => {
            assert!(value == c.args[0] && !(value >= min && value <= max))
        }
        Rejection::UnusedArg { arg, value, .. } => assert!(value == c.args[arg] && value != 0.0),
    }
    let mut e = Event::new(EventKind::CommandRejected, LoopState::Running, 0, 0, "");
    e.set_reason_fmt(format_args!("{r}"));
    assert!(
        !e.reason_str().is_empty(),
        "empty rejection reason for {c:?}"
    );
}

fn step_is_safe(law: &mut CtlLaw, t: f64, y: &[f64], u: &mut [f64; 2], a: &Artifact) {
    let l = &a.limits;
    match law.step(t, y, u) {
        Ok(()) => {
            for (i, &v) in u.iter().enumerate() {
                assert!(
                    v.is_finite() && v >= l.u_min[i] && v <= l.u_max[i],
                    "u = {u:?}"
                );
            }
        }
        Err(word) => assert!(u.iter().all(|&v| v == 0.0), "fault {word:#x}, u = {u:?}"),
    }
    for (j, &r) in law.reference().iter().enumerate() {
        assert!(
            r >= l.joint_min[j] && r <= l.joint_max[j],
            "shaped r{j} = {r}"
        );
    }
}
