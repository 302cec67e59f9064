//! What stands between loading the controller (step 1) and opening the backend (step 2): the
//! rig's and the device's locks ([`super::owner`]) and the latch ([`super::latch`]); and, when
//! the run is over, what its end leaves in the latch.

use super::latch::{self, Kind, Latch, Record, Running};
use super::{DaemonError, DaemonOptions, Plant, RunSummary, owner};

/// The locks and the run marker, held from before the backend is opened to the end.
pub(super) struct Guard {
    _claim: owner::Claim,
    running: Running,
    rig: String,
    reset: String,
}

/// Takes the locks, then refuses a held rig (writing only the safe output), else marks the run.
pub(super) fn begin(opts: &DaemonOptions, rig: &str) -> Result<Guard, DaemonError> {
    let claim = owner::claim(&opts.lock_dir, rig, opts.plant.device())?;
    let l = Latch::new(&opts.state_dir, rig);
    let reset = latch::reset_command(&opts.state_dir, &opts.lock_dir, rig);
    if let Some(record) = l.held()? {
        return Err(DaemonError::Held {
            rig: rig.to_string(),
            kept: l.latch_path(),
            safe: hold_safe(&opts.plant),
            record: Box::new(record),
            reset,
        });
    }
    Ok(Guard {
        _claim: claim,
        running: l.begin()?,
        rig: rig.to_string(),
        reset,
    })
}

impl Guard {
    /// Records how the run ended: a fault, a stall or a dead loop thread latch; anything else
    /// (a safe stop, a start-up refusal before the loop ran) clears the marker. A latch that
    /// cannot be written leaves the marker, so the next start is held all the same.
    pub(super) fn end(self, result: &Result<RunSummary, DaemonError>) {
        let rec = match result {
            Ok(s) if s.outcome.fault != 0 => Some(Record::now(
                &self.rig,
                Kind::Fault,
                crate::state::fault::describe(s.outcome.fault),
                s.outcome.fault,
                s.outcome.cycles,
            )),
            Err(e @ (DaemonError::Stalled(_) | DaemonError::LoopDied(_))) => {
                Some(Record::now(&self.rig, Kind::Stall, e.to_string(), 0, 0))
            }
            _ => None,
        };
        let done = match &rec {
            Some(r) => self.running.latch(r).map(|path| {
                tracing::error!(
                    "fault latched in {}: the next start is held until `{}`",
                    path.display(),
                    self.reset
                );
            }),
            None => self.running.clean(),
        };
        if let Err(e) = done {
            tracing::error!("{e}: the next start is held as after a crash");
        }
    }
}

/// A held start drives nothing but the safe output: a card that kept a crashed run's last
/// voltage gets 0 V (opening the Comedi backend checks the map and writes the safe output,
/// dropping it writes it again); a simulated rig has nothing to hold.
fn hold_safe(plant: &Plant) -> String {
    match plant {
        Plant::Sim(_) => "simulated rig: no output to hold".into(),
        Plant::Comedi { dev, rig } => match comedi_safe(dev, rig) {
            Ok(()) => format!("the safe output was written to {}", dev.display()),
            Err(e) => format!("the safe output could not be written: {e}"),
        },
    }
}

#[cfg(feature = "comedi")]
fn comedi_safe(dev: &std::path::Path, rig: &std::path::Path) -> Result<(), String> {
    let text = model::files::read_bounded_string(rig, model::files::MAX_CONFIG_BYTES, "rig file")
        .map_err(|e| e.to_string())?;
    let io = crate::io::comedi::IoConfig::from_rig_toml(&text, rig).map_err(|e| e.to_string())?;
    crate::io::comedi::open(dev, &io)
        .map(drop)
        .map_err(|e| e.to_string())
}

#[cfg(not(feature = "comedi"))]
fn comedi_safe(_: &std::path::Path, _: &std::path::Path) -> Result<(), String> {
    Err("rtd was built without the `comedi` feature".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daemon::RtOptions;
    use std::path::PathBuf;

    fn opts(tag: &str) -> DaemonOptions {
        let d = std::env::temp_dir().join(format!("rtd-guard-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        DaemonOptions {
            controller: PathBuf::from("ctl.bin"),
            plant: Plant::Sim(PathBuf::from("rig.toml")),
            reference: "hold".into(),
            seed: 1,
            plant_payload: None,
            foreign_controller: false,
            feedforward: None,
            rt: RtOptions::default(),
            state_dir: d.join("state"),
            lock_dir: d.join("lock"),
        }
    }

    #[test]
    fn a_stall_or_a_dead_loop_latches_a_start_up_refusal_does_not() {
        let o = opts("ends");
        let held = |o: &DaemonOptions| Latch::new(&o.state_dir, "r").held().unwrap();
        begin(&o, "r")
            .unwrap()
            .end(&Err(DaemonError::Period { ts: 0.0 }));
        assert_eq!(held(&o), None, "refused before the loop: nothing latched");
        begin(&o, "r")
            .unwrap()
            .end(&Err(DaemonError::Stalled("forced".into())));
        let rec = held(&o).expect("a stall latches");
        assert_eq!(rec.kind, Kind::Stall);
        assert!(rec.reason.contains("the loop stalled"), "{}", rec.reason);
        // Held now: the next begin refuses, naming the reason and the reset.
        match begin(&o, "r") {
            Err(e @ DaemonError::Held { .. }) => {
                let m = e.to_string();
                assert!(
                    m.contains("is held: stall at") && m.contains("rtd reset --rig r"),
                    "{m}"
                );
            }
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("not held"),
        }
        Latch::new(&o.state_dir, "r").clear().unwrap();
        begin(&o, "r")
            .unwrap()
            .end(&Err(DaemonError::LoopDied("panicked".into())));
        assert_eq!(held(&o).map(|r| r.kind), Some(Kind::Stall));
        let _ = std::fs::remove_dir_all(o.state_dir.parent().unwrap());
    }
}
