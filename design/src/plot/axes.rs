//! Shared pieces of every chart: axis ranges, tick labels, patterned lines with legend entries.

use super::render::de;
use super::style::Pattern;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// A range with 5 % margin on both sides (and a unit-sized one for flat data).
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        0.1 * lo.abs().max(1e-6)
    };
    (lo - pad, hi + pad)
}

/// Tick labels for an axis spanning [lo, hi]: enough decimals for ~6 ticks, scientific
/// notation for very small or very large values, and never `-0`.
pub(crate) fn ticks(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let big = lo.abs().max(hi.abs());
    let sci = !(1e-2..1e5).contains(&big);
    let digits = (-(span / 6.0).log10().floor()).clamp(0.0, 9.0) as usize;
    move |v: &f64| {
        let v = if v.abs() < 1e-9 * span { 0.0 } else { *v };
        if v == 0.0 {
            "0".into()
        } else if sci {
            format!("{v:.1e}")
        } else {
            format!("{v:.digits$}")
        }
    }
}

/// Draw one line with its pattern and add its legend entry.
pub(crate) fn draw_line<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    points: Vec<(X::ValueType, Y::ValueType)>,
    colour: RGBColor,
    width: u32,
    pattern: Pattern,
    label: &str,
) -> Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
    X::ValueType: Clone + 'static,
    Y::ValueType: Clone + 'static,
{
    let shape = colour.stroke_width(width);
    let ann = match pattern {
        None => chart
            .draw_series(LineSeries::new(points, shape))
            .map_err(de)?,
        Some((dash, gap)) => chart
            .draw_series(DashedLineSeries::new(points, dash, gap, shape))
            .map_err(de)?,
    };
    let (dash, gap) = pattern.unwrap_or((30, 1));
    ann.label(label)
        .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], dash, gap, shape));
    Ok(())
}
