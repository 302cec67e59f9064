//! Commands from a client on `flexarm/<rig>/command`: valid ones reach the loop, invalid ones
//! are answered with a CommandRejected event and never forwarded.

mod telemetry_common;

use iceoryx2::prelude::*;
use rtd::telemetry::{self, Command, CommandKind, Event, EventKind, services};
use std::time::Duration;
use telemetry_common::*;

#[test]
fn invalid_commands_are_rejected_with_events_and_never_forwarded() {
    let rig = RigGuard::new("cmd");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let events = services::open::<Event>(&node, &rig.0, "events")
        .unwrap()
        .unwrap();
    let events = events.subscriber_builder().create().unwrap();
    let cmd = services::open::<Command>(&node, &rig.0, "command")
        .unwrap()
        .unwrap();
    let client = cmd.publisher_builder().create().unwrap();

    let nan = f64::NAN;
    let sent = [
        (Command::new(CommandKind::Start, 1, [0.0; 4]), true),
        (
            Command {
                kind: 42,
                id: 2,
                args: [0.0; 4],
            },
            false,
        ),
        (
            Command::new(CommandKind::Reference, 3, [nan, 0.0, 0.0, 0.0]),
            false,
        ),
        (
            Command::new(CommandKind::Reference, 4, [0.0, 2.5, 0.0, 0.0]),
            false,
        ),
        (
            Command::new(CommandKind::Reference, 5, [1.0, -1.0, 0.0, 0.0]),
            true,
        ),
        (
            Command::new(CommandKind::PayloadOverride, 6, [9.0, 0.0, 0.0, 0.0]),
            false,
        ),
        (
            Command::new(CommandKind::PayloadOverride, 7, [0.3, 0.0, 0.0, 0.0]),
            true,
        ),
        (
            Command::new(CommandKind::Stop, 8, [0.0, 0.0, f64::INFINITY, 0.0]),
            false,
        ),
        (Command::new(CommandKind::Stop, 9, [0.0; 4]), true),
    ];
    for (c, _) in &sent {
        client.send_copy(*c).unwrap();
    }

    let mut answers = Vec::new();
    let mut forwarded = Vec::new();
    let all = wait_until(Duration::from_secs(3), || {
        while let Some(e) = events.receive().unwrap() {
            answers.push(*e.payload());
        }
        while let Some(c) = rt.poll_command() {
            forwarded.push(c);
        }
        answers.len() >= sent.len()
    });
    assert!(all, "only {} answers: {answers:?}", answers.len());

    let valid: Vec<u32> = sent
        .iter()
        .filter(|(_, ok)| *ok)
        .map(|(c, _)| c.id)
        .collect();
    assert_eq!(
        forwarded.iter().map(|c| c.id).collect::<Vec<_>>(),
        valid,
        "exactly the valid ones, in order"
    );
    assert_eq!(forwarded[1].args[..2], [1.0, -1.0]);
    for (c, ok) in &sent {
        let a = answers
            .iter()
            .find(|e| e.command_id == c.id)
            .expect("every command answered");
        let want = if *ok {
            EventKind::CommandAccepted
        } else {
            EventKind::CommandRejected
        };
        assert_eq!(
            EventKind::from_code(a.kind),
            Some(want),
            "command {}: {}",
            c.id,
            a.reason_str()
        );
    }
    let reason = |id: u32| {
        answers
            .iter()
            .find(|e| e.command_id == id)
            .unwrap()
            .reason_str()
            .into_owned()
    };
    assert!(
        reason(2).contains("unknown command kind 42"),
        "{}",
        reason(2)
    );
    assert!(reason(3).contains("not finite"), "{}", reason(3));
    assert!(
        reason(4).contains("joint 1: 2.5 rad outside shaped range [-2, 2]"),
        "{}",
        reason(4)
    );
    assert!(
        reason(6).contains("payload 9 kg outside [0, 0.5]"),
        "{}",
        reason(6)
    );
    let stats = thread.shutdown().unwrap();
    assert_eq!((stats.commands_accepted, stats.commands_rejected), (4, 5));
}

#[test]
fn events_from_the_loop_and_from_non_rt_threads_are_published() {
    let rig = RigGuard::new("events");
    let (thread, mut rt) = telemetry::start(&config(&rig.0)).unwrap();
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let sub = services::open::<Event>(&node, &rig.0, "events")
        .unwrap()
        .unwrap()
        .subscriber_builder()
        .create()
        .unwrap();
    let long = "é".repeat(40); // 80 bytes: cut at a character boundary
    assert!(rt.push_event(Event::new(
        EventKind::StateChanged,
        telemetry::LoopState::Running,
        0,
        7,
        "armed -> running"
    )));
    assert!(thread.event_sender().send(Event::new(
        EventKind::Info,
        telemetry::LoopState::Running,
        0,
        8,
        &long
    )));
    let mut got = Vec::new();
    assert!(wait_until(Duration::from_secs(2), || {
        while let Some(e) = sub.receive().unwrap() {
            got.push(*e.payload());
        }
        got.len() >= 2
    }));
    assert_eq!(got[0].reason_str(), "armed -> running");
    assert_eq!(got[0].seq, 7);
    assert_eq!(got[0].state, telemetry::LoopState::Running as u32);
    assert_eq!(
        got[1].reason_str(),
        "é".repeat(32),
        "64 bytes = 32 two-byte characters"
    );
    let stats = thread.shutdown().unwrap();
    assert_eq!(stats.events_published, 2);
}
