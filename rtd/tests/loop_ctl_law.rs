//! The loop's control law is `ctl`'s: `CtlLaw` (allocation-free, used by rtd) produces the
//! same voltages, bit for bit, as `ctl::Runner` (used by `design simulate`) on the same
//! measurements, including a reference command half-way.

use rtd::looping::{CtlLaw, Law};
use rtd::telemetry::{Command, CommandKind};

fn artifact() -> ctl::Artifact {
    let b = ctl::testing::ArtifactBuilder::new(4, 1, 3, 1).ts(1e-3);
    let mut l = b.default_limits();
    l.y_min = vec![-1e3; 3];
    l.y_max = vec![1e3; 3];
    b.limits(l)
        .point(|_, g| {
            for (i, v) in g.k_est.data.iter_mut().enumerate() {
                *v = 0.02 * (i as f64 + 1.0);
            }
            for (i, v) in g.k_c.data.iter_mut().enumerate() {
                *v = 0.3 / (i as f64 + 1.0);
            }
            g.n_u.data[0] = 0.7;
            g.n_x.data[0] = 1.0;
            g.k_z.data[0] = -0.01;
        })
        .build()
}

#[test]
fn ctl_law_and_ctl_runner_give_identical_voltages() {
    let a = artifact();
    let ctx = ctl::ReferenceContext::from_artifact(&a);
    let spec = "seq:move:0.5@0;sine:0.1,2@0.3";
    let mut law = CtlLaw::new(&a, ctl::Reference::parse(spec, &ctx).unwrap()).unwrap();
    let mut runner = ctl::Runner::new(&a, ctl::Reference::parse(spec, &ctx).unwrap()).unwrap();
    // A deterministic pseudo-random measurement sequence (an LCG), the same for both.
    let mut seed = 12345u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.2
    };
    let (mut u1, mut u2) = ([0.0], [0.0]);
    let mut moved = 0;
    for k in 0..600 {
        let t = k as f64 * a.ts;
        let y = [next() + 0.3 * t, next(), next()];
        if k == 0 {
            law.start(&y);
            runner.start(&y);
        }
        if k == 400 {
            law.command(&Command::new(
                CommandKind::Reference,
                7,
                [-0.2, 0.0, 0.0, 0.0],
            ))
            .unwrap();
            runner.set_target(&[-0.2]).unwrap();
        }
        let r1 = law.step(t, &y, &mut u1);
        let r2 = runner.step(t, &y, &mut u2).map_err(|f| f.bit());
        assert_eq!(r1, r2, "step {k}");
        assert_eq!(
            u1[0].to_bits(),
            u2[0].to_bits(),
            "step {k}: {} vs {}",
            u1[0],
            u2[0]
        );
        assert_eq!(law.reference(), runner.reference());
        moved += (u1[0] != 0.0) as usize;
    }
    assert!(
        moved > 500,
        "the comparison must exercise a non-trivial control"
    );
}

/// The operator's payload commands reach the controller: an override fixes the scheduled
/// payload, a release hands it back to the online estimator (which then moves it, rate-limited,
/// towards its estimate), and the sample carries the estimate and its confidence.
#[test]
fn payload_override_and_release_reach_the_estimator() {
    let masses: Vec<f64> = (0..9).map(|k| 0.05 * k as f64).collect();
    let table: Vec<f64> = masses.iter().map(|m| 400.0 * 0.05 / (0.05 + m)).collect();
    let mut est = ctl::testing::payload_estimation(2, &[1], &masses, &table, 1e-3);
    est.start = 0.1;
    let mut a = artifact();
    a.axes = vec![ctl::Axis {
        var: ctl::AxisVar::Payload,
        grid: vec![0.0, 0.4],
    }];
    let mut p1 = a.points[0].clone();
    a.points[0].at = vec![0.0];
    p1.at = vec![0.4];
    a.points.push(p1);
    a.payload_estimator = Some(est);
    let ctx = ctl::ReferenceContext::from_artifact(&a);
    let mut law = CtlLaw::new(&a, ctl::Reference::parse("hold", &ctx).unwrap()).unwrap();
    let mut u = [0.0];
    let y = [0.0, 0.0, 0.0];
    law.start(&y);
    law.step(0.0, &y, &mut u).unwrap();
    assert_eq!(
        law.controller().payload(),
        0.1,
        "starts at the nominal payload"
    );
    law.command(&Command::new(
        CommandKind::PayloadOverride,
        1,
        [0.3, 0.0, 0.0, 0.0],
    ))
    .unwrap();
    law.step(1e-3, &y, &mut u).unwrap();
    assert_eq!(law.controller().payload(), 0.3);
    assert!(law.controller().payload_overridden());
    law.command(&Command::new(CommandKind::PayloadRelease, 2, [0.0; 4]))
        .unwrap();
    assert!(!law.controller().payload_overridden());
    law.step(2e-3, &y, &mut u).unwrap();
    // No excitation yet: confidence 0, so the released payload is held where it was.
    assert_eq!(law.controller().payload(), 0.3);
    let mut s = rtd::telemetry::Sample::zeroed();
    law.fill(&mut s);
    assert_eq!(s.payload_est, law.controller().payload_estimate());
    assert_eq!(s.payload_conf, law.controller().payload_confidence());
}
