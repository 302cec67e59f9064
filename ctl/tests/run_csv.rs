//! The run CSV's schema from an artifact, the strict header reader `rtd-log` uses, and the
//! writer's bookkeeping. (Reading and refusals of whole files are in design/tests/eval_run_csv.rs.)

use ctl::AxisVar;
use ctl::run::{Counts, Role, Run, RunError, RunRow, RunSchema, RunWriter};
use ctl::testing::ArtifactBuilder;

fn artifact_schema() -> RunSchema {
    let a = ArtifactBuilder::new(6, 2, 5, 2)
        .axis(AxisVar::Theta2, &[-1.0, 0.0, 1.0])
        .axis(AxisVar::Payload, &[0.0, 0.5])
        .build();
    RunSchema::from_artifact(&a)
}

#[test]
fn artifact_header_names_every_group_with_its_unit() {
    let s = artifact_schema();
    let h = s.header();
    assert!(
        h.starts_with("t [s],ref_theta_t1 [rad],ref_theta_t2 [rad],y0 [rad],"),
        "{h}"
    );
    assert!(h.contains(",u_u0 [V],u_u1 [V],xhat_x0 [1],"), "{h}");
    assert!(
        h.contains(",yc_theta_t1 [rad],yc_theta_t2 [rad],yc_omega_t1 [rad/s],yc_omega_t2 [rad/s],"),
        "{h}"
    );
    assert!(
        h.ends_with(
            ",sched_theta_b2 [rad],sched_payload [kg],fault [1],payload_est [kg],payload_conf [1]"
        ),
        "{h}"
    );
    assert_eq!(
        s.counts(),
        Counts {
            joints: 2,
            measurements: 5,
            inputs: 2,
            states: 6,
            controlled: 4,
            sched: 2
        }
    );
}

#[test]
fn artifact_header_reads_back_as_the_same_schema_and_the_same_text() {
    let s = artifact_schema();
    let h = s.header();
    let back = RunSchema::from_header(&h, "schema").unwrap();
    assert_eq!(back, s);
    assert_eq!(back.header(), h);
    // With the line end a transport may keep.
    assert_eq!(
        RunSchema::from_header(&format!("{h}\r\n"), "schema").unwrap(),
        s
    );
}

#[test]
fn from_header_refuses_what_the_writer_would_not_write() {
    let s = artifact_schema();
    let h = s.header();
    // An input column among the measurements: the lenient reader takes it, the strict one
    // does not (the logger writes rows in the writer's column order).
    let moved = h.replacen("y4 [rad],u_u0 [V]", "u_u0 [V],y4 [rad]", 1);
    assert_ne!(moved, h);
    assert_eq!(Run::parse(&moved, "x").unwrap().schema, s);
    match RunSchema::from_header(&moved, "rig/schema") {
        Err(RunError::NotCanonical {
            path,
            column,
            found,
            expected,
        }) => {
            assert_eq!(path, "rig/schema");
            assert_eq!(column, 8);
            assert_eq!(found, "u_u0 [V]");
            assert_eq!(expected, "y4 [rad]");
        }
        other => panic!("{other:?}"),
    }
    // Columns the writer does not know are refused with the reader's own errors.
    let dup = h.replacen("y1 [rad]", "y0 [rad]", 1);
    assert!(matches!(
        RunSchema::from_header(&dup, "p"),
        Err(RunError::Duplicate { column: 5, .. })
    ));
    assert!(RunSchema::from_header("t [s],fault [1]", "p").is_err());
    assert!(RunSchema::from_header("", "p").is_err());
}

#[test]
fn writer_counts_rows_refuses_wrong_shapes_and_reads_back_exactly() {
    let s = artifact_schema();
    let mut w = RunWriter::new(Vec::new(), s.clone()).unwrap();
    let vals = [0.1, -1.0 / 3.0, 1e-300, 12345.678901234567, -0.0, 5e-324];
    for k in 0..20 {
        let v = |i: usize| vals[(i + k) % vals.len()] * (k as f64 + 1.0);
        w.write_row(&RunRow {
            t: k as f64 * 1e-3,
            refs: &[v(0), v(1)],
            unshaped: &[],
            y: &[v(0), v(1), v(2), v(3), v(4)],
            u: &[v(5), v(0)],
            xhat: &[v(1), v(2), v(3), v(4), v(5), v(0)],
            yc: &[v(1), v(2), v(3), v(4)],
            truth: &[],
            sched: &[v(5), v(0)],
            fault: k as u32,
            payload_est: v(1),
            payload_conf: v(2),
        })
        .unwrap();
    }
    let bad = w.write_row(&RunRow {
        t: 1.0,
        refs: &[0.0; 2],
        unshaped: &[],
        y: &[0.0; 4],
        u: &[0.0; 2],
        xhat: &[0.0; 6],
        yc: &[0.0; 4],
        truth: &[],
        sched: &[0.0; 2],
        fault: 0,
        payload_est: 0.0,
        payload_conf: 0.0,
    });
    assert!(
        matches!(
            bad,
            Err(RunError::RowShape {
                group: "measurements",
                found: 4,
                expected: 5
            })
        ),
        "{bad:?}"
    );
    assert_eq!(w.rows(), 20);
    w.flush().unwrap();
    let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
    assert_eq!(text.lines().count(), 21);
    let run = Run::parse(&text, "mem").unwrap();
    assert_eq!(run.schema, s);
    assert_eq!(run.len(), 20);
    let k = 13;
    let v = |i: usize| vals[(i + k) % vals.len()] * (k as f64 + 1.0);
    assert_eq!(run.column("xhat_x3").unwrap()[k].to_bits(), v(4).to_bits());
    assert_eq!(run.column("u_u0").unwrap()[k].to_bits(), v(5).to_bits());
    let (col, fault) = run.by_role(Role::Fault).unwrap();
    assert_eq!(col.name, "fault");
    assert_eq!(fault[k], k as f64);
}

/// A last line without its newline is a row the writer never finished: `Run::read`'s parser
/// leaves it out and names it; a whole file, or a header alone, reads as before.
#[test]
fn a_last_row_without_its_newline_is_left_out_and_named() {
    let h = "t [s],ref_theta1 [rad],fault [1],payload_est [kg],payload_conf [1]";
    let whole = format!("{h}\n0,1,0,0.1,1\n0.001,1,0,0.1,1\n");
    let run = Run::parse_whole_rows(&whole, "w.csv").unwrap();
    assert_eq!((run.len(), run.cut.clone()), (2, None));
    // Cut inside the third row's last number: kept, `0.` would read as a confidence of 0.
    let cut = format!("{whole}0.002,1,0,0.1,0.");
    let run = Run::parse_whole_rows(&cut, "c.csv").unwrap();
    assert_eq!(run.len(), 2);
    assert_eq!(run.cut, Some(ctl::run::CutRow { line: 4, bytes: 16 }));
    assert!(
        run.cut
            .unwrap()
            .warning("c.csv", 2)
            .starts_with("c.csv: line 4 (16 bytes) has no end of line"),
    );
    // Run::parse stays strict: the same text is a ragged or wrong row there, not silently cut.
    assert!(Run::parse(&format!("{whole}0.002,0"), "c.csv").is_err());
    // A header without its newline is still the header.
    let run = Run::parse_whole_rows(h, "h.csv").unwrap();
    assert_eq!((run.len(), run.cut), (0, None));
}

/// The controller time of every 1 ms sample of a day is the double nearest to its decimal
/// value, so run files carry `0.009`, not `0.009000000000000001` (and a simulated run's `t`
/// equals rtd-log's `t_ns / 1e9`).
#[test]
fn controller_time_is_the_nearest_double_to_the_decimal_time() {
    for k in (0..86_400_000u64).step_by(997) {
        let t = ctl::runner::controller_time(k * 1_000_000);
        let decimal: f64 = format!("{}.{:03}", k / 1000, k % 1000).parse().unwrap();
        assert_eq!(t, decimal, "sample {k}");
        assert!(
            t.to_string().len() <= (k / 1000).to_string().len() + 4,
            "{t}"
        );
    }
}
