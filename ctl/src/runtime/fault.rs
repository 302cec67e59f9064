//! Faults the real-time step can report: plain `Copy` values, one bit each in the fault word.

/// Which slice handed to the controller had the wrong length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SliceKind {
    Measurements,
    Reference,
    Output,
    /// The state given to `init_state`.
    State,
    /// The integral state given to `init_state`.
    Integral,
}

/// Why a step refused to compute a control (it wrote the safe output, 0 V, instead).
///
/// The messages fit the 64 bytes of a telemetry event's reason.
///
/// Channel and joint numbers are 0-based indices into the artifact's `measurements` and joints;
/// [`crate::Controller::describe_fault`] turns them into names (off the real-time path).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Fault {
    /// A slice passed to `step` does not have the artifact's dimension.
    #[error("{slice:?} slice has {got} entries, expected {expected}")]
    WrongLength {
        slice: SliceKind,
        got: usize,
        expected: usize,
    },
    /// A measurement is NaN or ±∞.
    #[error("measurement channel {channel} is not finite ({value})")]
    NonFiniteMeasurement { channel: usize, value: f64 },
    /// A measurement is outside `limits.y_min..=limits.y_max`.
    #[error("measurement channel {channel} = {value} is outside its plausible range")]
    MeasurementOutOfRange { channel: usize, value: f64 },
    /// A measured joint angle is outside `limits.joint_min..=limits.joint_max`.
    #[error("joint {joint} angle {value} rad is outside the joint range")]
    JointOutOfRange { joint: usize, value: f64 },
    /// A reference value is NaN or ±∞.
    #[error("reference for joint {joint} is not finite ({value})")]
    NonFiniteReference { joint: usize, value: f64 },
    /// `set_payload` was given NaN or ±∞ (the payload was left unchanged).
    #[error("payload {value} kg is not finite")]
    NonFinitePayload { value: f64 },
    /// The estimate or the control became non-finite (overflow); the controller re-initialises.
    #[error("controller state became non-finite; estimator reset")]
    NonFiniteState,
    /// The joint has been further than its bound from the shaped reference for longer than
    /// the guard's time ([`crate::GuardLimits`]): the arm is not following.
    #[error("joint {joint} following error {error:.3} rad > {bound:.3} rad for {time:.3} s")]
    FollowingError {
        joint: usize,
        /// Shaped reference − measured angle, rad.
        error: f64,
        bound: f64,
        time: f64,
    },
    /// An input has been saturated on one side for `time` s while the largest joint error (that
    /// of `joint`) grew by `growth` rad, more than the reference moved: the loop diverges.
    #[error("diverging: saturated {time:.3} s, joint {joint} error {error:.3} rad (+{growth:.3})")]
    Divergence {
        joint: usize,
        error: f64,
        growth: f64,
        time: f64,
    },
}

/// Bits of the fault word ([`crate::Controller::fault_word`]), one per cause.
pub mod bits {
    pub const WRONG_LENGTH: u32 = 1 << 0;
    pub const NON_FINITE_MEASUREMENT: u32 = 1 << 1;
    pub const MEASUREMENT_OUT_OF_RANGE: u32 = 1 << 2;
    pub const JOINT_OUT_OF_RANGE: u32 = 1 << 3;
    pub const NON_FINITE_REFERENCE: u32 = 1 << 4;
    pub const NON_FINITE_PAYLOAD: u32 = 1 << 5;
    pub const NON_FINITE_STATE: u32 = 1 << 6;
    /// The following-error guard tripped ([`crate::GuardLimits`]).
    pub const FOLLOWING_ERROR: u32 = 1 << 7;
    /// The divergence guard tripped: sustained saturation with a growing error.
    pub const DIVERGENCE: u32 = 1 << 8;
}

impl Fault {
    /// This fault's bit in the fault word.
    pub fn bit(self) -> u32 {
        match self {
            Fault::WrongLength { .. } => bits::WRONG_LENGTH,
            Fault::NonFiniteMeasurement { .. } => bits::NON_FINITE_MEASUREMENT,
            Fault::MeasurementOutOfRange { .. } => bits::MEASUREMENT_OUT_OF_RANGE,
            Fault::JointOutOfRange { .. } => bits::JOINT_OUT_OF_RANGE,
            Fault::NonFiniteReference { .. } => bits::NON_FINITE_REFERENCE,
            Fault::NonFinitePayload { .. } => bits::NON_FINITE_PAYLOAD,
            Fault::NonFiniteState => bits::NON_FINITE_STATE,
            Fault::FollowingError { .. } => bits::FOLLOWING_ERROR,
            Fault::Divergence { .. } => bits::DIVERGENCE,
        }
    }
}
