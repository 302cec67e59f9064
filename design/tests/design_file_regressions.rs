//! Design files the `design_config` fuzz check (fuzz/, RELIABILITY.md "Fuzzing") found
//! mishandled, each refused now with an error that names the field.

use design::synth::Design;
use design::synth::design_file::MAX_AXIS_POINTS;

const HUGE: &str = include_str!("../../fuzz/regressions/design_config/points-huge.toml");

/// `points = 1e15` allocated the whole grid (8 PB) before anything checked it: the process
/// aborted on the failed allocation instead of naming the field.
#[test]
fn huge_points_is_refused_before_allocating() {
    let m = Design::parse(HUGE, "huge.toml").unwrap_err().to_string();
    assert!(m.contains("schedule.axes[0]"), "{m}");
    assert!(m.contains("points = 1000000000000000"), "{m}");
    assert!(m.contains(&format!("points ≤ {MAX_AXIS_POINTS}")), "{m}");
}

#[test]
fn points_up_to_the_bound_still_build_the_grid() {
    let text = HUGE.replace(
        "points = 1000000000000000",
        &format!("points = {MAX_AXIS_POINTS}"),
    );
    let d = Design::parse(&text, "max.toml").unwrap();
    let grid = &d.axes.unwrap()[0].grid;
    assert_eq!(grid.len(), MAX_AXIS_POINTS);
    assert_eq!((grid[0], grid[MAX_AXIS_POINTS - 1]), (0.0, 0.5));
    let over = HUGE.replace(
        "points = 1000000000000000",
        &format!("points = {}", MAX_AXIS_POINTS + 1),
    );
    assert!(Design::parse(&over, "over.toml").is_err());
}
