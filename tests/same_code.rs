//! The claim that simulation and experiment run the same code: for the same seed, the daemon's
//! loop against the simulated rig (`rtd --sim … --fast`) and `design simulate` compute identical
//! control sequences, bit for bit.

use flexarm_tests::{config, synthesise};
use rtd::daemon::{RtOptions, run_with_port};
use rtd::io::sim::SimBackend;
use rtd::looping::{CtlLaw, OverrunPolicy, TelemetryPort};
use rtd::telemetry::{Command, Event, Sample};
use std::sync::{Arc, Mutex};

/// Records every sample the loop publishes.
struct Recorder(Arc<Mutex<Vec<Sample>>>);

impl TelemetryPort for Recorder {
    fn push_sample(&mut self, s: &Sample) -> bool {
        self.0.lock().unwrap().push(*s);
        true
    }
    fn push_event(&mut self, _: Event) -> bool {
        true
    }
    fn poll_command(&mut self) -> Option<Command> {
        None
    }
}

#[test]
fn rtd_fast_and_design_simulate_compute_identical_control_sequences() {
    let rig_file = "rig1dof-horizontal.toml";
    let art = synthesise(rig_file, "design-1dof.toml");
    let (spec, seed, duration) = ("seq:move:0.4@0.05;step:-0.1@0.6", 7, 1.0);
    let ctx = ctl::ReferenceContext::from_artifact(&art);
    let reference = || ctl::Reference::parse(spec, &ctx).unwrap();

    // design simulate
    let rig = model::load_rig(&config(rig_file)).unwrap();
    let sim_spec = design::simulate::SimSpec::new(duration, seed);
    let (run, summary) =
        design::simulate::simulate_to_run(&rig, &art, reference(), &sim_spec).unwrap();
    assert_eq!(summary.faults, 0);
    let u_sim = run.column("u_u1").expect("input column").to_vec();

    // rtd --sim --fast, through the daemon's own start-up and loop
    let backend = SimBackend::open(&config(rig_file), seed, art.ts).unwrap();
    let law = CtlLaw::new(&art, reference()).unwrap();
    let samples = Arc::new(Mutex::new(Vec::new()));
    let opts = RtOptions {
        duration: Some(duration),
        fast: true,
        cpu: None,
        priority: 80,
        allow_non_rt: true,
        stats_json: None,
        telemetry_rig: None,
        overrun: OverrunPolicy::default(),
        ..RtOptions::default()
    };
    let port: Box<dyn TelemetryPort> = Box::new(Recorder(samples.clone()));
    let detail = "simulated rig".to_string();
    run_with_port(
        &art,
        law,
        backend,
        None,
        detail,
        vec![],
        &opts,
        (),
        Some(port),
    )
    .unwrap();
    let samples = samples.lock().unwrap();
    // The samples of the running state, in order (the loop ends with one safe sample).
    let u_rtd: Vec<f64> = samples
        .iter()
        .filter(|s| s.state == rtd::telemetry::LoopState::Running as u8)
        .map(|s| s.u[0])
        .collect();

    let n = u_sim.len().min(u_rtd.len());
    assert!(
        n >= 990,
        "rtd ran {} cycles, design simulate {}",
        u_rtd.len(),
        u_sim.len()
    );
    assert!(
        u_sim[..n].iter().any(|u| u.abs() > 0.1),
        "the move must drive the motor"
    );
    for k in 0..n {
        assert_eq!(
            u_sim[k].to_bits(),
            u_rtd[k].to_bits(),
            "sample {k}: {} vs {}",
            u_sim[k],
            u_rtd[k]
        );
    }
}
