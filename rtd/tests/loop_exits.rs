//! Every way out of the loop ends with the safe output as the last output: duration end, a
//! fault from the law, an I/O error on read or write, a stop command, a stall detected by the
//! supervisor. Real clock, 1 ms period, normal priority, runs of ≤ 0.5 s.

mod loop_common;

use loop_common::*;
use rtd::looping::{LoopConfig, Monotonic, Outcome, RtLoop, SafeOutput, Shared};
use rtd::state::{State, StopReason, fault};
use rtd::supervisor::{Supervisor, SupervisorConfig};
use rtd::telemetry::{Command, CommandKind, EventKind};
use std::sync::Arc;
use std::time::Duration;

const P: u64 = 1_000_000;

fn go(plant: Plant, law: &mut Pd, cfg: LoopConfig, tel: &mut RecTel, shared: &Shared) -> Outcome {
    let mut plant = plant;
    let mut lp = RtLoop::new(cfg, 2, 1);
    lp.run(&mut Monotonic, &mut plant, law, tel, shared, &mut ())
}

fn cfg(cycles: u64) -> LoopConfig {
    let mut c = LoopConfig::new(P);
    c.max_cycles = Some(cycles);
    // A loaded CI machine may overrun now and then; these tests are not about that.
    c.overrun.max_consecutive = 0;
    c.overrun.max_per_second = 0;
    c
}

fn nonzero_writes(log: &Log) -> usize {
    log.lock()
        .unwrap()
        .iter()
        .filter(|o| matches!(o, Op::Write(u) if u[0] != 0.0))
        .count()
}

#[test]
fn end_of_duration_writes_the_safe_output_last() {
    let log = new_log();
    let (mut tel, shared) = (RecTel::default(), Shared::default());
    let out = go(
        Plant::new(1e-3, log.clone()),
        &mut Pd::new(),
        cfg(50),
        &mut tel,
        &shared,
    );
    assert_eq!(
        (out.final_state, out.stop, out.cycles),
        (State::Safe, StopReason::Duration, 50)
    );
    assert_eq!(last_output(&log), Some(Op::WriteSafe));
    assert_eq!(
        nonzero_writes(&log),
        50,
        "the controller drove the plant every cycle"
    );
    // States went idle → armed → running → stopping → safe, each announced.
    let states: Vec<u32> = tel
        .events_of(EventKind::StateChanged)
        .iter()
        .map(|e| e.state)
        .collect();
    let want = [State::Armed, State::Running, State::Stopping, State::Safe].map(|s| s as u32);
    assert_eq!(states, want);
    // The last sample shows the safe state and zero output.
    let s = tel.samples.lock().unwrap();
    assert_eq!(s.len(), 51);
    assert_eq!((s[50].state, s[50].u[0]), (State::Safe as u8, 0.0));
    assert!(
        s.windows(2).all(|w| w[1].t_ns > w[0].t_ns),
        "time must increase, the final sample too"
    );
    assert!(
        s.windows(2).all(|w| w[1].seq == w[0].seq + 1),
        "sequence numbers must be contiguous"
    );
}

#[test]
fn a_fault_from_the_law_faults_and_writes_the_safe_output_last() {
    let log = new_log();
    let (mut tel, shared) = (RecTel::default(), Shared::default());
    let mut law = Pd::new();
    law.fail_at = Some(20);
    let out = go(
        Plant::new(1e-3, log.clone()),
        &mut law,
        cfg(1000),
        &mut tel,
        &shared,
    );
    assert_eq!(
        (out.final_state, out.fault, out.cycles),
        (State::Fault, fault::JOINT_OUT_OF_RANGE, 19)
    );
    assert_eq!(last_output(&log), Some(Op::WriteSafe));
    // The failing step's output was never written.
    assert_eq!(nonzero_writes(&log), 19);
    assert_eq!(tel.events_of(EventKind::Fault).len(), 1);
}

#[test]
fn io_errors_on_read_and_on_write_fault_with_their_bit() {
    for (read_at, write_at, bit) in [
        (Some(7), None, fault::IO_READ),
        (None, Some(9), fault::IO_WRITE),
    ] {
        let log = new_log();
        let (mut tel, shared) = (RecTel::default(), Shared::default());
        let mut plant = Plant::new(1e-3, log.clone());
        plant.read_fault_at = read_at;
        plant.write_fault_at = write_at;
        let out = go(plant, &mut Pd::new(), cfg(1000), &mut tel, &shared);
        assert_eq!((out.final_state, out.fault), (State::Fault, bit));
        assert_eq!(last_output(&log), Some(Op::WriteSafe));
        let ev = tel.events_of(EventKind::Fault);
        assert!(
            ev[0].reason_str().contains("failed"),
            "{}",
            ev[0].reason_str()
        );
    }
}

#[test]
fn a_stop_command_stops_and_a_start_command_leaves_armed() {
    let log = new_log();
    let (mut tel, shared) = (RecTel::default(), Shared::default());
    let mut c = cfg(10_000);
    c.autostart = false;
    {
        let mut q = tel.commands.lock().unwrap();
        q.push_back((10, Command::new(CommandKind::Start, 1, [0.0; 4])));
        q.push_back((10, Command::new(CommandKind::Start, 2, [0.0; 4]))); // not armed any more
        q.push_back((30, Command::new(CommandKind::Stop, 3, [0.0; 4])));
    }
    let out = go(
        Plant::new(1e-3, log.clone()),
        &mut Pd::new(),
        c,
        &mut tel,
        &shared,
    );
    assert_eq!(
        (out.final_state, out.stop),
        (State::Safe, StopReason::Command)
    );
    let ops = log.lock().unwrap().clone();
    let writes: Vec<f64> = ops
        .iter()
        .filter_map(|o| {
            if let Op::Write(u) = o {
                Some(u[0])
            } else {
                None
            }
        })
        .collect();
    // Armed for 10 cycles: safe output (0 V) written; then the controller.
    assert!(writes[..10].iter().all(|&u| u == 0.0));
    assert!(writes[10] != 0.0);
    assert_eq!(writes.len(), 30);
    assert_eq!(last_output(&log), Some(Op::WriteSafe));
    let rej = tel.events_of(EventKind::CommandRejected);
    assert_eq!(rej.len(), 1);
    assert_eq!(rej[0].command_id, 2);
}

#[test]
fn a_stall_is_detected_by_the_supervisor_which_forces_the_safe_output() {
    let log = new_log();
    let shared = Arc::new(Shared::default());
    let safe: Arc<dyn SafeOutput> = Arc::new(PlantSafe(log.clone()));
    let mut sc = SupervisorConfig::for_period(Duration::from_millis(1));
    sc.stall_timeout = Duration::from_millis(60);
    sc.watch_signals = false;
    sc.watchdog = None;
    let sup = Supervisor::spawn(shared.clone(), Some(safe), sc, None, Box::new(())).unwrap();
    let mut plant = Plant::new(1e-3, log.clone());
    plant.stall_at = Some((40, Duration::from_millis(400)));
    let mut tel = RecTel::default();
    let out = {
        let mut lp = RtLoop::new(cfg(100_000), 2, 1);
        lp.run(
            &mut Monotonic,
            &mut plant,
            &mut Pd::new(),
            &mut tel,
            &shared,
            &mut (),
        )
    };
    let rep = sup.stop();
    assert_eq!(rep.stall, Some(Some(true)));
    assert_eq!(
        (out.stop, out.final_state),
        (StopReason::Stall, State::Fault)
    );
    assert_eq!(
        out.cycles, 40,
        "the loop stopped in the cycle it stalled in"
    );
    assert_ne!(shared.fault() & fault::STALL, 0);
    let ops = log.lock().unwrap().clone();
    let forced = ops
        .iter()
        .position(|o| *o == Op::ForcedSafe)
        .expect("supervisor forced the safe output");
    // Nothing but reads and the safe output after the forced safe output.
    assert!(
        ops[forced + 1..]
            .iter()
            .all(|o| matches!(o, Op::Read | Op::WriteSafe)),
        "{:?}",
        &ops[forced..]
    );
    assert_eq!(last_output(&log), Some(Op::WriteSafe));
}
