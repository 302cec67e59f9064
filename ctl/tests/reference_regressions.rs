//! Reference tables the `reference_spec` fuzz check (fuzz/, RELIABILITY.md "Fuzzing") found
//! mishandled, each refused now with a clear error.

use ctl::Reference;

/// Finite but huge values made the interpolation v0 + (v1 − v0)·w overflow: the table
/// `0,-1e308 / 1,1e308` sampled as NaN at t = 0 and ±∞ between the rows, a non-finite
/// reference that validated.
#[test]
fn table_values_beyond_the_spec_bound_are_refused() {
    for (text, line) in [
        ("0,-1e308\n1,1e308\n", "line 1"),
        ("0,0\n1e300,1\n", "line 2"),
        ("0,0\n1,1000000.5\n", "line 2"),
    ] {
        let m = Reference::from_csv(text, 1).unwrap_err().to_string();
        assert!(
            m.contains(line) && m.contains("out of range"),
            "{text:?}: {m}"
        );
    }
    // At the bound, the interpolation stays finite and between the rows.
    let r = Reference::from_csv("-1e6,-1e6\n1e6,1e6\n", 1).unwrap();
    let mut out = [f64::NAN];
    for t in [-1e6, -0.5, 0.0, 123.25, 999_999.0] {
        r.sample(t, &mut out);
        assert!((out[0] - t).abs() <= 1e-9 * 1e6, "r({t}) = {}", out[0]);
    }
}

/// The input kept in fuzz/regressions/reference_spec/ is refused through the spec parser too.
#[test]
fn table_overflow_regression_spec_is_refused() {
    let data = include_str!("../../fuzz/regressions/reference_spec/table-overflow");
    let (spec, table) = data[1..].split_once('\n').unwrap();
    assert!(Reference::from_csv(table, 1).is_err());
    assert_eq!(spec, "table:ref.csv");
}
