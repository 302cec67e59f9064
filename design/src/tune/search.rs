//! The search: an adaptive coordinate (compass) search in log₁₀-weights, deterministic, its polls
//! judged in parallel.
//!
//! From the incumbent x with step h (decades), every iteration polls x ± h·e_i for each tuned
//! coordinate i (inside the box of [`super::space::MAX_DECADES`]), all at once on `threads`
//! threads (`std::thread::scope`), each cut short at the incumbent's score. The best poll that is
//! strictly better becomes the incumbent and h doubles (up to [`MAX_STEP`]); if none is, h halves.
//! The search stops when h falls below the final step, or when the budget of candidates
//! (syntheses) is spent.
//!
//! Deterministic: a poll's judgement depends only on its point, the cut (the incumbent's score,
//! fixed for the whole iteration) and the scenario order (the incumbent's), never on which
//! thread ran it or when; ties go to the earlier poll. Points already judged are not judged
//! again (a cut judgement stays valid: the incumbent's score only falls).

use super::TuneError;
use super::judge::{Judgement, Problem, Verdict, judge};
use super::space::Space;
use serde::Serialize;
use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The largest step, decades.
pub const MAX_STEP: f64 = 2.0;

/// How to search.
#[derive(Debug, Clone)]
pub struct SearchSpec {
    /// Most candidates judged (each one synthesis and up to one run per scenario).
    pub budget: usize,
    /// First step, decades.
    pub step: f64,
    /// The search ends when the step falls below this, decades.
    pub final_step: f64,
    pub threads: usize,
}

impl Default for SearchSpec {
    fn default() -> Self {
        SearchSpec {
            budget: 400,
            step: 1.0,
            final_step: 0.1,
            threads: 2,
        }
    }
}

/// One judged candidate.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// Order of judgement (0: the starting design).
    pub index: usize,
    /// Its point, log₁₀ of the values.
    #[serde(skip)]
    pub x: Vec<f64>,
    /// The values written to its design file, one per tuned parameter.
    pub values: Vec<f64>,
    pub judgement: Judgement,
}

/// Every candidate in the order judged, and the index of the best.
#[derive(Debug, Clone)]
pub struct SearchResult {
    pub candidates: Vec<Candidate>,
    pub best: usize,
    pub iterations: usize,
    /// The step when the search ended, decades.
    pub final_step: f64,
}

fn key(x: &[f64]) -> Vec<i64> {
    x.iter().map(|v| (v * 1e6).round() as i64).collect()
}

/// The order of the scenarios for candidates polled around `incumbent`: its worst first.
fn order(problem: &Problem, incumbent: &Judgement) -> Vec<usize> {
    let mut order: Vec<usize> = (0..problem.scenarios.len()).collect();
    let worst = |i: usize| {
        incumbent
            .scenarios
            .iter()
            .find(|s| s.index == i)
            .map_or(f64::NEG_INFINITY, |s| s.violation)
    };
    // Stable: equal ones keep the problem's order.
    order.sort_by(|&a, &b| worst(b).total_cmp(&worst(a)));
    order
}

/// Judges `points` on `threads` threads; results in the order of `points`.
fn judge_all(
    problem: &Problem,
    space: &Space,
    points: &[Vec<f64>],
    cut: f64,
    order: &[usize],
    threads: usize,
) -> Result<Vec<Judgement>, TuneError> {
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<Result<Judgement, TuneError>>>> =
        points.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, points.len().max(1)) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(x) = points.get(i) else { break };
                    let r = space
                        .text(x)
                        .and_then(|(_, design)| judge(problem, &design, cut, order));
                    *results[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                }
            });
        }
    });
    results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or(Err(TuneError::Worker))
        })
        .collect()
}

/// Searches from the design's own weights.
pub fn search(
    problem: &Problem,
    space: &Space,
    spec: &SearchSpec,
) -> Result<SearchResult, TuneError> {
    if spec.budget == 0 {
        return Err(TuneError::Budget);
    }
    let x0 = space.start();
    let all: Vec<usize> = (0..problem.scenarios.len()).collect();
    let start = judge_all(
        problem,
        space,
        std::slice::from_ref(&x0),
        f64::INFINITY,
        &all,
        1,
    )?;
    let mut candidates = vec![Candidate {
        index: 0,
        values: space.values(&x0),
        x: x0.clone(),
        judgement: start.into_iter().next().ok_or(TuneError::Worker)?,
    }];
    let mut seen: HashMap<Vec<i64>, usize> = HashMap::new();
    seen.insert(key(&x0), 0);
    let (mut best, mut h, mut iterations) = (0usize, spec.step, 0usize);
    while h >= spec.final_step && candidates.len() < spec.budget {
        iterations += 1;
        let x = candidates[best].x.clone();
        let mut polls: Vec<Vec<f64>> = Vec::new();
        for i in 0..x.len() {
            for sign in [1.0, -1.0] {
                let mut p = x.clone();
                p[i] += sign * h;
                let p = space.clamp(&p);
                if !seen.contains_key(&key(&p)) && !polls.iter().any(|q| key(q) == key(&p)) {
                    polls.push(p);
                }
            }
        }
        polls.truncate(spec.budget - candidates.len());
        let incumbent = &candidates[best].judgement;
        let cut = incumbent.score;
        let order = order(problem, incumbent);
        let judged = judge_all(problem, space, &polls, cut, &order, spec.threads)?;
        let mut improved = None;
        for (p, j) in polls.into_iter().zip(judged) {
            let index = candidates.len();
            seen.insert(key(&p), index);
            let better = j.verdict != Verdict::Cut
                && j.score < improved.map_or(cut, |k: usize| candidates[k].judgement.score);
            candidates.push(Candidate {
                index,
                values: space.values(&p),
                x: p,
                judgement: j,
            });
            if better {
                improved = Some(index);
            }
        }
        match improved {
            Some(k) => {
                best = k;
                h = (2.0 * h).min(MAX_STEP);
            }
            None => h /= 2.0,
        }
    }
    Ok(SearchResult {
        candidates,
        best,
        iterations,
        final_step: h,
    })
}
