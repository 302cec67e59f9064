//! The units of the arm's coordinate and state names (`theta_b1`, `q1_2`, `w2_3`, `s2_3` and
//! their rates `d…`), for the columns of run files: the names are this crate's, so is the rule.

/// The unit of a generalised coordinate's name, `None` for a name the arm does not make.
fn coordinate_unit(name: &str) -> Option<&'static str> {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let indexed = |s: &str| {
        s.split_once('_')
            .is_some_and(|(a, b)| digits(a) && digits(b))
    };
    if name.strip_prefix("theta_b").is_some_and(digits) {
        return Some("rad");
    }
    let (kind, rest) = name.split_at_checked(1)?;
    match kind {
        _ if !indexed(rest) => None,
        // Modal amplitude (dimensionless: the basis functions carry the metres), FEM deflection,
        // FEM slope.
        "q" => Some("1"),
        "w" => Some("m"),
        "s" => Some("rad"),
        _ => None,
    }
}

/// The unit of a state's name (a coordinate or its rate `d<coordinate>`), `None` for a name the
/// arm does not make.
pub fn state_unit(name: &str) -> Option<String> {
    if let Some(u) = coordinate_unit(name) {
        return Some(u.to_string());
    }
    let rate = coordinate_unit(name.strip_prefix('d')?)?;
    Some(if rate == "1" {
        "1/s".into()
    } else {
        format!("{rate}/s")
    })
}

#[cfg(test)]
mod tests {
    use super::state_unit;

    #[test]
    fn every_kind_of_state_has_its_unit() {
        for (name, unit) in [
            ("theta_b1", "rad"),
            ("dtheta_b2", "rad/s"),
            ("q1_2", "1"),
            ("dq2_1", "1/s"),
            ("w1_3", "m"),
            ("dw1_3", "m/s"),
            ("s2_10", "rad"),
            ("ds2_10", "rad/s"),
        ] {
            assert_eq!(state_unit(name).as_deref(), Some(unit), "{name}");
        }
        for other in ["x0", "d_u1", "theta", "q1", "qa_1", "dd", ""] {
            assert_eq!(state_unit(other), None, "{other}");
        }
    }
}
