//! `cargo bench -p design --bench dare_table`: median time and residual of one DARE per rig-like
//! fixture, and of the full default 2DOF schedule, one JSON object per line (read by
//! dare_vs_scipy.py, which times scipy on the same matrices).

mod common;

use std::time::Instant;

fn median_us(mut f: impl FnMut(), reps: usize) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn main() {
    // `cargo bench` passes `--bench`; nothing else to parse.
    for case in common::rig_cases() {
        let d = design::lti::dare(&case.a, &case.b, &case.q, &case.r).unwrap();
        let residual = design::lti::dare_residual(&case.a, &case.b, &case.q, &case.r, &d.x);
        let us = median_us(
            || {
                drop(std::hint::black_box(
                    design::lti::dare(&case.a, &case.b, &case.q, &case.r).unwrap(),
                ))
            },
            200,
        );
        println!(
            "{{\"name\":\"{}\",\"n\":{},\"time_us\":{us:.2},\"residual\":{residual:.3e},\"iterations\":{}}}",
            case.name,
            case.a.nrows(),
            d.iterations
        );
    }
    let design = design::synth::Design::load(&common::config("design-2dof.toml")).unwrap();
    let rig = common::config("rig2dof-horizontal.toml");
    let mut points = 0;
    let mut checked = 0;
    let us = median_us(
        || {
            let s = design::synth::synth_rig(&rig, &design).unwrap();
            points = s.grid_size;
            checked = s.checked;
        },
        7,
    );
    println!(
        "{{\"name\":\"schedule_2dof_horizontal\",\"points\":{points},\"checked\":{checked},\"time_us\":{us:.0}}}"
    );
}
