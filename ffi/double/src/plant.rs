//! The simulated rig behind the card (board file `[plant]`): every output list that writes the
//! rig's DACs advances `model`'s nonlinear plant by `dt` with those voltages held, and every
//! input list samples its sensors once, so that an unmodified `rtd --comedi` closes the loop
//! around `model::sim::SimRig` through the C ABI.
//!
//! The channel map is the rig file's own `[io]` section, inverted: an input with
//! y = scale·v + offset is fed v = (y − offset)/scale volts; an output's DAC volts v reach the
//! plant as u = scale·v + offset.

use std::collections::HashMap;
use std::path::Path;

use model::sim::SimRig;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// The rig file (model tables and `[io]`), relative to the working directory.
    pub rig: String,
    /// Plant time per output list, s (the controller's period).
    pub dt: f64,
    #[serde(default = "one")]
    pub seed: u64,
}

fn one() -> u64 {
    1
}

#[derive(Deserialize)]
struct RigIo {
    io: IoMap,
}

#[derive(Deserialize)]
struct IoMap {
    inputs: Vec<Chan>,
    outputs: Vec<Chan>,
}

#[derive(Deserialize)]
struct Chan {
    subdevice: u32,
    channel: u32,
    #[serde(default = "unit")]
    scale: f64,
    #[serde(default)]
    offset: f64,
}

fn unit() -> f64 {
    1.0
}

pub struct Plant {
    sim: SimRig,
    dt: f64,
    /// (subdevice, channel) of an analog input → (measurement index, scale, offset).
    inputs: HashMap<(u32, u32), (usize, f64, f64)>,
    /// (subdevice, channel) of an analog output → (plant input index, scale, offset).
    outputs: HashMap<(u32, u32), (usize, f64, f64)>,
    y: Vec<f64>,
    u: Vec<f64>,
}

impl Plant {
    pub fn new(cfg: &PlantConfig) -> Result<Plant, String> {
        let path = Path::new(&cfg.rig);
        let rig = model::config::load_rig(path).map_err(|e| format!("plant.rig: {e}"))?;
        let sim = SimRig::new(&rig, cfg.seed).map_err(|e| format!("plant.rig: {e}"))?;
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", cfg.rig))?;
        let io: RigIo = toml::from_str(&text).map_err(|e| format!("{}: [io]: {e}", cfg.rig))?;
        let n_y = sim.measurements().len();
        if io.io.inputs.len() != n_y || io.io.outputs.len() != sim.n_inputs() {
            return Err(format!(
                "{}: [io] has {} inputs and {} outputs, the plant {n_y} and {}",
                cfg.rig,
                io.io.inputs.len(),
                io.io.outputs.len(),
                sim.n_inputs()
            ));
        }
        if !(cfg.dt.is_finite() && cfg.dt > 0.0) {
            return Err(format!("plant.dt: {} is not a positive time", cfg.dt));
        }
        let map = |v: &[Chan]| {
            v.iter()
                .enumerate()
                .map(|(i, c)| ((c.subdevice, c.channel), (i, c.scale, c.offset)))
                .collect()
        };
        Ok(Plant {
            y: vec![0.0; n_y],
            u: sim.u_hold().to_vec(),
            inputs: map(&io.io.inputs),
            outputs: map(&io.io.outputs),
            sim,
            dt: cfg.dt,
        })
    }

    /// Samples the sensors (once per input list).
    pub fn sample(&mut self) {
        self.sim.read(&mut self.y);
    }

    /// The volts an analog input sees now, if it is one of the rig's.
    pub fn volts(&self, key: (u32, u32)) -> Option<f64> {
        self.inputs
            .get(&key)
            .map(|&(i, scale, offset)| (self.y[i] - offset) / scale)
    }

    /// Records the volts written to an analog output, if it is one of the rig's.
    pub fn drive(&mut self, key: (u32, u32), volts: f64) -> bool {
        match self.outputs.get(&key) {
            Some(&(j, scale, offset)) => {
                self.u[j] = scale * volts + offset;
                true
            }
            None => false,
        }
    }

    /// Advances the plant by one period with the last voltages held.
    pub fn step(&mut self) {
        self.sim.write(&self.u, self.dt);
    }
}
