//! Runs exported for the tools users analyse in: MATLAB and Octave (`.mat`, Level 5).
//!
//! A columnar format (Parquet, Arrow IPC) is not offered: the `arrow`/`parquet` crates would add
//! well over a hundred crates and minutes to every build for files that pandas and polars read
//! from the CSV in one call (`python/flexarm`'s `read_run` keeps the units); say so when a user
//! needs one.

pub mod mat;

use crate::run::Run;
use mat::Value;
use std::collections::HashSet;

/// A MATLAB field name for a column: its name when that is an identifier, else the name with
/// every other character replaced by `_` (and an `x` in front of a leading non-letter), cut to
/// [`mat::MAX_NAME`] and made unique with a numeric suffix.
fn field_name(name: &str, taken: &mut HashSet<String>) -> String {
    let mut f: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !f.starts_with(|c: char| c.is_ascii_alphabetic()) {
        f.insert(0, 'x');
    }
    f.truncate(mat::MAX_NAME);
    let mut unique = f.clone();
    let mut k = 2;
    while taken.contains(&unique) {
        let suffix = format!("_{k}");
        unique = format!(
            "{}{suffix}",
            &f[..f.len().min(mat::MAX_NAME - suffix.len())]
        );
        k += 1;
    }
    taken.insert(unique.clone());
    unique
}

/// The run as a MAT-file: `run` (a struct, one N×1 double field per column, `run.t` the time),
/// `units` (the same fields, each the column's unit as text), `columns` (the same fields, each the
/// column's name in the CSV) and `source` (the file it came from).
pub fn run_to_mat(run: &Run) -> Vec<u8> {
    let mut taken = HashSet::new();
    let fields: Vec<String> = run
        .columns
        .iter()
        .map(|c| field_name(&c.name, &mut taken))
        .collect();
    let each = |value: &dyn Fn(usize) -> Value| {
        Value::Struct(
            fields
                .iter()
                .enumerate()
                .map(|(i, f)| (f.clone(), value(i)))
                .collect(),
        )
    };
    let data = each(&|i| Value::Column(run.data[i].clone()));
    let units = each(&|i| Value::Text(run.columns[i].unit.clone()));
    let names = each(&|i| Value::Text(run.columns[i].name.clone()));
    mat::file(
        &format!("flexarm run {}", run.path),
        &[
            ("run".into(), data),
            ("units".into(), units),
            ("columns".into(), names),
            ("source".into(), Value::Text(run.path.clone())),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_names_are_identifiers_and_unique() {
        let mut taken = HashSet::new();
        let names: Vec<String> = ["t", "u_u1", "1st", "a-b", "a_b", &"long".repeat(20)]
            .iter()
            .map(|n| field_name(n, &mut taken))
            .collect();
        assert_eq!(names[..5], ["t", "u_u1", "x1st", "a_b", "a_b_2"]);
        assert!(names.iter().all(|n| mat::is_identifier(n)), "{names:?}");
    }
}
