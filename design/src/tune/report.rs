//! What `design tune` prints: the best candidates (weights, each goal's worst value, score), the
//! Pareto front of tracking error against effort, and the same as JSON.

use super::judge::{EFFORT_METRIC, EFFORT_WEIGHT, TRACKING_METRIC, Verdict};
use super::{Candidate, Tuned};
use serde_json::{Value, json};

/// How many of the best candidates the table shows.
pub const TABLE_ROWS: usize = 8;

/// The candidates that ran every scenario, best first (ties: the earlier one).
pub fn ranked(t: &Tuned) -> Vec<&Candidate> {
    let mut c: Vec<&Candidate> = t
        .result
        .candidates
        .iter()
        .filter(|c| c.judgement.complete())
        .collect();
    c.sort_by(|a, b| {
        a.judgement
            .score
            .total_cmp(&b.judgement.score)
            .then(a.index.cmp(&b.index))
    });
    c
}

/// The complete candidates on the Pareto front of (tracking error, effort), by effort.
pub fn pareto(t: &Tuned) -> Vec<(&Candidate, f64, f64)> {
    let pts: Vec<(&Candidate, f64, f64)> = ranked(t)
        .into_iter()
        .filter_map(|c| c.judgement.tracking_effort().map(|(a, b)| (c, a, b)))
        .collect();
    let mut front: Vec<(&Candidate, f64, f64)> = pts
        .iter()
        .filter(|(_, a, b)| {
            !pts.iter()
                .any(|(_, a2, b2)| a2 <= a && b2 <= b && (a2 < a || b2 < b))
        })
        .copied()
        .collect();
    front.sort_by(|x, y| x.2.total_cmp(&y.2).then(x.0.index.cmp(&y.0.index)));
    front.dedup_by(|x, y| x.1 == y.1 && x.2 == y.2);
    front
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("undef".into(), |v| format!("{v:.3e}"))
}

/// The human report.
pub fn text(t: &Tuned) -> String {
    let names: Vec<String> = t.space.params.iter().map(|p| p.name()).collect();
    let goals: Vec<(String, f64)> = t
        .problem
        .goals
        .entries()
        .into_iter()
        .map(|(k, b)| (k.to_string(), b))
        .collect();
    let cands = &t.result.candidates;
    let cut = cands
        .iter()
        .filter(|c| c.judgement.verdict == Verdict::Cut)
        .count();
    let failed = cands
        .iter()
        .filter(|c| {
            matches!(
                c.judgement.verdict,
                Verdict::Faulted { .. } | Verdict::Unsynthesisable { .. }
            )
        })
        .count();
    let scen: Vec<String> = t
        .problem
        .scenarios
        .iter()
        .map(|s| format!("{} {:.3} kg", s.name, s.plant_payload))
        .collect();
    let mut s = format!(
        "tuned {} for {}: {} candidates in {} iterations, {:.1} s ({} cut short, {} unstable or faulted)\n",
        t.problem.design_path,
        t.problem.plant.name,
        cands.len(),
        t.result.iterations,
        t.elapsed.as_secs_f64(),
        cut,
        failed
    );
    s += &format!(
        "judged on: {} modes per link, sensor noise (seed {}), reference {}, {} s; scenarios: {}\n",
        t.problem.plant.fidelity.modes_per_link,
        t.problem.seed,
        t.problem.reference,
        t.problem.duration,
        scen.join(", ")
    );
    s += &format!(
        "score: the worst over scenarios of value/goal (≤ 1: that goal met) + {EFFORT_WEIGHT} × worst RMS input / limit\n\n"
    );
    // The table of the best few, and the start.
    let mut head = format!("{:>8} ", "#");
    for n in &names {
        head += &format!("{n:>10} ");
    }
    let widths: Vec<usize> = goals
        .iter()
        .map(|(g, b)| format!("{g}≤{b}").chars().count().max(10))
        .collect();
    for ((g, b), w) in goals.iter().zip(&widths) {
        head += &format!("{:>w$} ", format!("{g}≤{b}"));
    }
    head += &format!("{:>10}\n", "score");
    s += &head;
    let row = |c: &Candidate, tag: &str| {
        let mut r = format!("{:>8} ", format!("{tag}{}", c.index));
        for v in &c.values {
            r += &format!("{v:>10.3e} ");
        }
        let worst = c.judgement.worst_goals();
        for ((g, _), w) in goals.iter().zip(&widths) {
            let v = worst.iter().find(|x| &x.goal == g).and_then(|x| x.value);
            r += &format!("{:>w$} ", fmt(v));
        }
        r += &format!("{:>10.4}\n", c.judgement.score);
        r
    };
    let best = t.best();
    for c in ranked(t).into_iter().take(TABLE_ROWS) {
        s += &row(c, if c.index == best.index { "*" } else { "" });
    }
    let start = t.start();
    s += &if start.judgement.complete() {
        row(start, "start #")
    } else {
        format!(
            "start {}: score {:.4} ({})\n",
            start.index,
            start.judgement.score,
            verdict_text(&start.judgement.verdict)
        )
    };
    // The Pareto view.
    let front = pareto(t);
    if !front.is_empty() {
        s += &format!(
            "\nPareto front: worst {TRACKING_METRIC} against worst {EFFORT_METRIC} (over scenarios)\n"
        );
        s += &format!(
            "{:>5} {:>14} {:>18} {:>10}\n",
            "#", EFFORT_METRIC, TRACKING_METRIC, "score"
        );
        for (c, tr, ef) in &front {
            s += &format!(
                "{:>5} {:>14.4e} {:>18.4e} {:>10.4}\n",
                c.index, ef, tr, c.judgement.score
            );
        }
    }
    s += &format!(
        "\nbest #{}: score {:.4} (start {:.4}); goals {}\n",
        best.index,
        best.judgement.score,
        start.judgement.score,
        if best.judgement.goals_met() {
            "met in every scenario"
        } else {
            "NOT all met"
        }
    );
    let v = &t.validation;
    s += &format!(
        "on fresh sensor noise (seed {}): best {:.4}, start {:.4}\n",
        v.seed, v.best.score, v.start.score
    );
    for n in &t.space.notes {
        s += &format!("note: {n}\n");
    }
    s
}

fn verdict_text(v: &Verdict) -> String {
    match v {
        Verdict::Complete => "complete".into(),
        Verdict::Cut => "cut short".into(),
        Verdict::Unsynthesisable { why } => format!("does not synthesise: {why}"),
        Verdict::Faulted {
            scenario,
            t,
            fault_word,
        } => format!("faulted in {scenario} at {t:.3} s (fault word {fault_word:#x})"),
    }
}

fn candidate_json(t: &Tuned, c: &Candidate) -> Value {
    let weights: serde_json::Map<String, Value> = t
        .space
        .params
        .iter()
        .zip(&c.values)
        .map(|(p, v)| (p.name(), json!(v)))
        .collect();
    json!({
        "index": c.index,
        "weights": weights,
        "score": c.judgement.score,
        "verdict": c.judgement.verdict,
        "goals": c.judgement.worst_goals(),
        "scenarios": c.judgement.scenarios,
    })
}

/// The JSON report.
pub fn json(t: &Tuned, output: &str) -> String {
    let best = t.best();
    json!({
        "output": output,
        "rig": t.problem.plant.name,
        "design": t.problem.design_path,
        "reference": t.problem.reference,
        "duration_s": t.problem.duration,
        "seed": t.problem.seed,
        "plant_modes_per_link": t.problem.plant.fidelity.modes_per_link,
        "scenarios": t.problem.scenarios,
        "params": t.space.params.iter().map(|p| p.name()).collect::<Vec<_>>(),
        "candidates": t.result.candidates.len(),
        "iterations": t.result.iterations,
        "time_s": t.elapsed.as_secs_f64(),
        "start": candidate_json(t, t.start()),
        "best": candidate_json(t, best),
        "goals_met": best.judgement.goals_met(),
        "validation": {
            "seed": t.validation.seed,
            "start_score": t.validation.start.score,
            "best_score": t.validation.best.score,
            "best_goals_met": t.validation.best.goals_met(),
        },
        "top": ranked(t).into_iter().take(TABLE_ROWS).map(|c| candidate_json(t, c)).collect::<Vec<_>>(),
        "pareto": pareto(t).into_iter().map(|(c, tr, ef)| json!({
            "index": c.index, TRACKING_METRIC: tr, EFFORT_METRIC: ef, "score": c.judgement.score,
        })).collect::<Vec<_>>(),
        "notes": t.space.notes,
    })
    .to_string()
}
