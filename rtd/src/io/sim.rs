//! The simulated rig backend (`--sim RIG.toml`): `model`'s nonlinear plant behind simulated
//! converters, advanced by one period per [`Backend::write`] (zero-order hold of u, fixed-step
//! RK4 inside [`model::sim::SimRig::write`]), with the rig's sensor noise and ADC/DAC
//! quantisation. Allocation-free after [`SimBackend::new`].

use super::{Backend, IoFault};
use crate::looping::SafeOutput;
use model::sim::SimRig;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The simulated rig as a [`Backend`].
#[derive(Debug)]
pub struct SimBackend {
    rig: SimRig,
    dt: f64,
    zeros: Vec<f64>,
    /// The output the DAC holds (the last one written).
    held: Vec<f64>,
    forced: Arc<SimSafe>,
}

/// The supervisor's path to the simulated actuators: once forced, every later write applies
/// 0 V (the simulated amplifier is switched off), whatever the loop asks.
#[derive(Debug, Default)]
pub struct SimSafe(AtomicBool);

impl SafeOutput for SimSafe {
    fn force_safe(&self) -> Result<(), IoFault> {
        self.0.store(true, Ordering::Release);
        Ok(())
    }
}

impl SimSafe {
    pub fn is_forced(&self) -> bool {
        self.0.load(Ordering::Acquire)
    }
}

impl SimBackend {
    /// A backend advancing `rig` by `period_s` per write.
    pub fn new(rig: SimRig, period_s: f64) -> Self {
        let n = rig.n_inputs();
        SimBackend {
            rig,
            dt: period_s,
            zeros: vec![0.0; n],
            held: vec![0.0; n],
            forced: Arc::new(SimSafe::default()),
        }
    }

    /// Loads the rig file and builds the plant with noise seed `seed`.
    pub fn open(
        path: &std::path::Path,
        seed: u64,
        period_s: f64,
    ) -> Result<Self, Box<model::ModelError>> {
        let rig = model::config::load_rig(path).map_err(Box::new)?;
        Ok(Self::new(
            SimRig::new(&rig, seed).map_err(Box::new)?,
            period_s,
        ))
    }

    /// The handle the supervisor uses to force the safe output.
    pub fn safe_handle(&self) -> Arc<SimSafe> {
        self.forced.clone()
    }

    pub fn rig(&self) -> &SimRig {
        &self.rig
    }

    pub fn rig_mut(&mut self) -> &mut SimRig {
        &mut self.rig
    }
}

impl Backend for SimBackend {
    fn n_measurements(&self) -> usize {
        self.rig.measurements().len()
    }

    fn n_outputs(&self) -> usize {
        self.rig.n_inputs()
    }

    fn read(&mut self, y: &mut [f64]) -> Result<(), IoFault> {
        if y.len() != self.n_measurements() {
            return Err(IoFault::Read);
        }
        self.rig.read(y);
        Ok(())
    }

    fn write(&mut self, u: &[f64]) -> Result<(), IoFault> {
        if u.len() != self.zeros.len() {
            return Err(IoFault::Write);
        }
        if self.forced.is_forced() {
            self.held.copy_from_slice(&self.zeros);
        } else {
            self.held.copy_from_slice(u);
        }
        self.rig.write(&self.held, self.dt);
        Ok(())
    }

    fn write_safe(&mut self) -> Result<(), IoFault> {
        // dt = 0: set the DAC to 0 V without advancing the plant.
        self.held.fill(0.0);
        self.rig.write(&self.zeros, 0.0);
        Ok(())
    }

    fn elapse(&mut self, periods: u64) {
        if self.forced.is_forced() {
            self.held.fill(0.0);
        }
        // Period by period: the plant moves exactly as the skipped writes of the held output
        // would have moved it (one long write would take other substeps).
        for _ in 0..periods.min(super::MAX_ELAPSED_PERIODS) {
            self.rig.write(&self.held, self.dt);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/rig1dof-horizontal.toml")
    }

    /// Skipped periods advance the plant under the held output, as the real rig would move on:
    /// after a write and 3 skipped periods it is where 4 writes of the same output take it.
    #[test]
    fn elapsed_periods_advance_the_plant_under_the_held_output() {
        let dt = 1e-3;
        let mut a = SimBackend::open(&rig(), 3, dt).unwrap();
        let mut b = SimBackend::open(&rig(), 3, dt).unwrap();
        a.write(&[2.0]).unwrap();
        a.elapse(3);
        for _ in 0..4 {
            b.write(&[2.0]).unwrap();
        }
        assert!((a.rig().time() - 4.0 * dt).abs() < 1e-15);
        let (xa, xb) = (a.rig().state(), b.rig().state());
        let scale = xb.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 1e-6, "the motor moved");
        for (p, q) in xa.iter().zip(xb) {
            assert!((p - q).abs() <= 1e-9 * scale, "{xa:?} vs {xb:?}");
        }
        // Capped: a long stall catches up MAX_ELAPSED_PERIODS at most.
        a.elapse(10_000);
        let expected = (4 + super::super::MAX_ELAPSED_PERIODS) as f64 * dt;
        assert!((a.rig().time() - expected).abs() < 1e-12);
        // After the safe output, the plant coasts at 0 V.
        a.write_safe().unwrap();
        assert!(a.held.iter().all(|&v| v == 0.0));
    }
}
