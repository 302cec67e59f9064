//! The ω²(θ_b2, m_p) table of the held-joint mode: a row over the payloads at an elbow angle, and
//! the lookups between ω² and mass along a row (fixed-size loops over the table's length).

/// The table's row of ω² over the payloads at elbow angle `theta` (linear interpolation between
/// rows, clamped to the θ_b2 grid; the only row when `thetas` is empty) into `out`.
pub fn table_row(table: &[f64], np: usize, thetas: &[f64], theta: f64, out: &mut [f64]) {
    let rows = thetas.len().max(1);
    let (mut i, mut w) = (0, 0.0);
    if rows > 1 {
        let t = theta.clamp(thetas[0], thetas[rows - 1]);
        while i + 2 < rows && thetas[i + 1] <= t {
            i += 1;
        }
        w = (t - thetas[i]) / (thetas[i + 1] - thetas[i]);
    }
    let i1 = (i + 1).min(rows - 1);
    for (k, o) in out.iter_mut().enumerate().take(np) {
        *o = (1.0 - w) * table[i * np + k] + w * table[i1 * np + k];
    }
}

/// Payload (kg) at ω² by linear interpolation in the table (ω² decreasing), clamped to its ends,
/// and the local slope d m_p / d ω².
pub fn payload_at(omega2: &[f64], payload: &[f64], w2: f64) -> (f64, f64) {
    let last = omega2.len() - 1;
    let mut i = 0;
    while i + 1 < last && omega2[i + 1] >= w2 {
        i += 1;
    }
    let slope = (payload[i + 1] - payload[i]) / (omega2[i + 1] - omega2[i]);
    if w2 >= omega2[0] {
        (payload[0], slope)
    } else if w2 <= omega2[last] {
        (payload[last], slope)
    } else {
        (payload[i] + slope * (w2 - omega2[i]), slope)
    }
}

/// ω² at a payload by linear interpolation (payload increasing), clamped to the table.
pub fn omega2_at(omega2: &[f64], payload: &[f64], kg: f64) -> f64 {
    let last = payload.len() - 1;
    let kg = kg.clamp(payload[0], payload[last]);
    let mut i = 0;
    while i + 1 < last && payload[i + 1] <= kg {
        i += 1;
    }
    let w = (kg - payload[i]) / (payload[i + 1] - payload[i]);
    omega2[i] + w * (omega2[i + 1] - omega2[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_lookups_are_inverse_and_clamped() {
        let w2 = [400.0, 250.0, 160.0, 100.0];
        let kg = [0.0, 0.1, 0.2, 0.3];
        for m in [0.0, 0.05, 0.1, 0.17, 0.3] {
            let (back, _) = payload_at(&w2, &kg, omega2_at(&w2, &kg, m));
            assert!((back - m).abs() < 1e-12, "{m} -> {back}");
        }
        assert_eq!(payload_at(&w2, &kg, 1e4).0, 0.0);
        assert_eq!(payload_at(&w2, &kg, 1.0).0, 0.3);
        assert_eq!(omega2_at(&w2, &kg, -1.0), 400.0);
    }

    /// Rows over θ_b2 are interpolated linearly and clamped to the grid; without θ_b2 the one
    /// row is returned as it is.
    #[test]
    fn table_rows_interpolate_between_angles() {
        let table = [400.0, 100.0, 300.0, 60.0, 200.0, 20.0];
        let mut out = [0.0; 2];
        table_row(&table, 2, &[-1.0, 0.0, 1.0], 0.5, &mut out);
        assert_eq!(out, [250.0, 40.0]);
        table_row(&table, 2, &[-1.0, 0.0, 1.0], -3.0, &mut out);
        assert_eq!(out, [400.0, 100.0]);
        table_row(&table, 2, &[-1.0, 0.0, 1.0], 1.0, &mut out);
        assert_eq!(out, [200.0, 20.0]);
        table_row(&table[..2], 2, &[], 0.7, &mut out);
        assert_eq!(out, [400.0, 100.0]);
    }
}
