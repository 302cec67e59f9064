//! `ctl.bin` loader: bytes → [`ctl::from_bytes`] (header, CRC, postcard, validate) →
//! [`ctl::Controller::new`] → a few steps.
//!
//! Random bytes rarely carry a valid header and CRC-32C, so every input is tried twice: as it is
//! (exercising the header checks), and with bytes 0..24 replaced by a correct header for the
//! rest (exercising the postcard decoder and [`ctl::validate()`]). A seed that is a real
//! `ctl.bin` is unchanged by the re-framing.
//!
//! Invariants: an accepted file re-encodes to exactly its bytes (one artifact, one encoding)
//! and builds a controller, with at most `MAX_GRID_POINTS` points and a period `rtd` runs
//! (`TS_MIN..=TS_MAX`); each step either gives finite voltages within
//! `limits.u_min..u_max` or a fault with all outputs at 0 V. A re-framed input is never refused
//! for its framing.

use ctl::{Artifact, Controller, CtlError, FORMAT_VERSION, HEADER_LEN, MAGIC};

/// Check one input (both as it is and re-framed).
pub fn check(data: &[u8]) {
    let _ = load_and_run(data);
    if let Some(framed) = reframe(data)
        && let Err(e) = load_and_run(&framed)
    {
        assert!(
            matches!(e, CtlError::Decode(_) | CtlError::Invalid(_)),
            "a correctly framed body was refused for its framing: {e}"
        );
    }
}

/// `data` with its first [`HEADER_LEN`] bytes replaced by a valid header for the rest.
pub fn reframe(data: &[u8]) -> Option<Vec<u8>> {
    let body = data.get(HEADER_LEN..)?;
    let mut out = Vec::with_capacity(data.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32c::crc32c(body).to_le_bytes());
    out.extend_from_slice(body);
    Some(out)
}

/// Load `bytes`; if accepted, check the invariants. Returns the loader's verdict.
pub fn load_and_run(bytes: &[u8]) -> Result<(), CtlError> {
    let a = match ctl::from_bytes(bytes) {
        Ok(a) => a,
        Err(e) => {
            assert!(!e.to_string().is_empty(), "empty error message");
            return Err(e);
        }
    };
    assert!(
        a.points.len() <= ctl::validate::MAX_GRID_POINTS,
        "{} grid points accepted",
        a.points.len()
    );
    assert!(
        (ctl::validate::TS_MIN..=ctl::validate::TS_MAX).contains(&a.ts),
        "ts = {} accepted",
        a.ts
    );
    let again = ctl::to_bytes(&a).expect("a loaded artifact must re-encode");
    assert!(
        again == bytes,
        "a loaded artifact re-encodes to other bytes ({} vs {})",
        again.len(),
        bytes.len()
    );
    let mut c = Controller::new(&a).expect("a loaded artifact must build a controller");
    run_steps(&a, &mut c);
    // The daemon's re-certification of what it loaded: a verdict with a reason, never a panic;
    // an accepted certificate is the recomputed one, below 1 everywhere.
    match ctl::verify::recertify(&a) {
        Ok(r) => assert!(r.grid_rho < 1.0 && r.midpoint_rho < 1.0 && r.checked >= a.points.len()),
        Err(e) => assert!(e.to_string().starts_with("certificate: "), "{e}"),
    }
    Ok(())
}

/// A few steps at the operating point of the first grid point (moved into the limits).
fn run_steps(a: &Artifact, c: &mut Controller) {
    let l = &a.limits;
    let mut y: Vec<f64> = a.points[0]
        .y0
        .iter()
        .zip(l.y_min.iter().zip(&l.y_max))
        .map(|(&v, (&lo, &hi))| v.clamp(lo, hi))
        .collect();
    for (j, &k) in a.joint_angle_measurement.iter().enumerate() {
        y[k] = y[k].clamp(l.joint_min[j], l.joint_max[j]);
    }
    let r: Vec<f64> = (l.joint_min.iter().zip(&l.joint_max))
        .map(|(&lo, &hi)| 0.0f64.clamp(lo, hi))
        .collect();
    let mut u = vec![f64::NAN; a.inputs.len()];
    for _ in 0..3 {
        match c.step(&y, &r, &mut u) {
            Ok(()) => {
                for (i, &v) in u.iter().enumerate() {
                    assert!(
                        v.is_finite() && v >= l.u_min[i] && v <= l.u_max[i],
                        "u[{i}] = {v} outside [{}, {}]",
                        l.u_min[i],
                        l.u_max[i]
                    );
                }
            }
            Err(f) => assert!(
                u.iter().all(|&v| v == 0.0),
                "fault {f} left a non-safe output {u:?}"
            ),
        }
    }
}
