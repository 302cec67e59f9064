//! I/O backends: the simulated rig and (feature `comedi`) a Comedi card. The loop sees only
//! [`Backend`]; the same controller runs against either.

#[cfg(feature = "comedi")]
pub mod comedi;
pub mod sim;

/// An I/O failure inside the loop: a plain value, cheap to return and to publish.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum IoFault {
    /// The device rejected or only partly completed a read.
    #[error("input read failed")]
    Read,
    /// The device rejected or only partly completed a write.
    #[error("output write failed")]
    Write,
    /// The device is gone (unplugged, driver unloaded).
    #[error("device vanished")]
    Vanished,
    /// A raw code at the limit of its range on input `channel` (index into the measurements).
    #[error("input {channel} saturated at the range limit")]
    Saturated { channel: u16 },
}

/// What the loop needs of a rig. Every method is called from the real-time thread and must not
/// allocate, lock or block beyond the device I/O itself.
pub trait Backend: Send {
    /// Number of measurements `read` fills (the artifact's measurement order).
    fn n_measurements(&self) -> usize;
    /// Number of actuator outputs `write` takes.
    fn n_outputs(&self) -> usize;
    /// Reads every sensor of this cycle, in SI units, into `y`.
    fn read(&mut self, y: &mut [f64]) -> Result<(), IoFault>;
    /// Writes the actuator voltages of this cycle. The simulated rig advances its plant by one
    /// period here (zero-order hold of `u`).
    fn write(&mut self, u: &[f64]) -> Result<(), IoFault>;
    /// Drives every actuator to its safe output (0 V). Called on every exit path; must be
    /// idempotent and must try every channel even if one fails.
    fn write_safe(&mut self) -> Result<(), IoFault>;
    /// `periods` whole periods went by without a cycle (an overrun; the loop skips them). A real
    /// rig moved on by itself under the held output; the simulated one advances its plant as far
    /// (at most [`MAX_ELAPSED_PERIODS`], which bounds the work), so that the plant's time keeps
    /// step with the controller's.
    fn elapse(&mut self, _periods: u64) {}
}

/// The most periods [`Backend::elapse`] catches up at once: a stall longer than this (100 ms at
/// 1 kHz, the supervisor's stall timeout) leaves a simulated plant behind the clock.
pub const MAX_ELAPSED_PERIODS: u64 = 100;
