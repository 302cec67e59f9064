//! Step 1 of the start-up: the controller is loaded and verified against the rig file the daemon
//! was started with, before anything touches an actuator (`ctl::verify`: the certificate
//! recomputed from the artifact's own matrices, the rig's identity and envelope).

use super::{DaemonError, DaemonOptions, Plant};

/// The artifact, verified, and the rig; an operator override is logged here.
pub fn load_verified(
    opts: &DaemonOptions,
) -> Result<(ctl::Artifact, ctl::verify::Verified, model::Rig), DaemonError> {
    let controller_err = |source: ctl::CtlError| DaemonError::Controller {
        path: opts.controller.clone(),
        source: Box::new(source),
    };
    let art = ctl::load(&opts.controller).map_err(controller_err)?;
    let rig_path = match &opts.plant {
        Plant::Sim(p) => p,
        Plant::Comedi { rig, .. } => rig,
    };
    let rig = model::config::load_rig(rig_path).map_err(|source| DaemonError::Rig {
        path: rig_path.clone(),
        source: Box::new(source),
    })?;
    let ovr = ctl::verify::Override {
        foreign_controller: opts.foreign_controller,
    };
    let verified = ctl::verify::verify(&art, Some(&rig), ovr).map_err(controller_err)?;
    for note in &verified.notes {
        tracing::warn!("{}: {note}", opts.controller.display());
    }
    Ok((art, verified, rig))
}
