//! The gain schedule packed for the real-time step, and its multilinear interpolation.
//!
//! Every grid point's matrices and vectors are stored back to back in one "pack" of fixed layout,
//! so interpolating the whole controller is one streaming pass over 2^k contiguous packs.
//!
//! Interpolation at s: on each axis, the cell index i is the largest with g_i ≤ s (s clamped to
//! the grid) and the weight w = (s − g_i)/(g_{i+1} − g_i) ∈ [0, 1); on the last grid value, or on
//! a one-value axis, w = 0 and the upper neighbour is not read. The 2^k corners are reduced with
//! nested lerps v = v_lo + w·(v_hi − v_lo), the last axis innermost. Hence: at a grid point the values are that
//! point's bits exactly; equal values at all corners give those values exactly; a function affine
//! in each axis is reproduced up to rounding.

use std::ops::Range;

use crate::artifact::{Artifact, AxisVar, GridPoint};
use crate::validate::{Dims, axis_joint};

/// Where each matrix lives inside a pack (all row-major).
#[derive(Debug, Clone)]
pub struct Layout {
    pub a_d: Range<usize>,
    pub b_d: Range<usize>,
    pub c_m: Range<usize>,
    pub c_c: Range<usize>,
    pub k_est: Range<usize>,
    pub k_c: Range<usize>,
    pub k_z: Range<usize>,
    pub n_x: Range<usize>,
    pub n_u: Range<usize>,
    pub x0: Range<usize>,
    pub u0: Range<usize>,
    pub y0: Range<usize>,
    pub len: usize,
}

impl Layout {
    pub fn new(d: Dims) -> Layout {
        let Dims { n, m, p, c, cz } = d;
        let mut at = 0;
        let mut take = |k: usize| {
            let r = at..at + k;
            at += k;
            r
        };
        let a_d = take(n * n);
        let b_d = take(n * m);
        let c_m = take(p * n);
        let c_c = take(2 * c * n);
        let k_est = take(n * p);
        let k_c = take(m * n);
        let k_z = take(m * cz);
        let n_x = take(n * c);
        let n_u = take(m * c);
        let x0 = take(n);
        let u0 = take(m);
        let y0 = take(p);
        Layout {
            a_d,
            b_d,
            c_m,
            c_c,
            k_est,
            k_c,
            k_z,
            n_x,
            n_u,
            x0,
            u0,
            y0,
            len: at,
        }
    }

    fn pack_into(&self, pt: &GridPoint, out: &mut Vec<f64>) {
        for part in [
            &pt.a_d.data,
            &pt.b_d.data,
            &pt.c_m.data,
            &pt.c_c.data,
            &pt.k_est.data,
            &pt.k_c.data,
            &pt.k_z.data,
            &pt.n_x.data,
            &pt.n_u.data,
            &pt.x0,
            &pt.u0,
            &pt.y0,
        ] {
            out.extend_from_slice(part);
        }
    }
}

/// Where a schedule axis takes its value from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisSource {
    /// The measurement channel carrying a joint angle.
    Measurement(usize),
    /// The payload set with `set_payload`.
    Payload,
}

/// One axis of the current cell: offsets (in points) of the lower and upper neighbour and weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sel {
    pub lo: usize,
    pub hi: usize,
    pub w: f64,
}

/// The packed schedule.
#[derive(Debug, Clone)]
pub struct Schedule {
    pub layout: Layout,
    /// All points' packs, point after point (row-major over the axes).
    pub packs: Vec<f64>,
    /// Grids of the axes and where each axis reads its value.
    pub grids: Vec<Vec<f64>>,
    pub sources: Vec<AxisSource>,
    /// Stride, in points, of each axis.
    pub strides: Vec<usize>,
}

impl Schedule {
    /// Pack a validated artifact.
    pub fn new(a: &Artifact, d: Dims) -> Schedule {
        let layout = Layout::new(d);
        let mut packs = Vec::with_capacity(layout.len * a.points.len());
        for pt in &a.points {
            layout.pack_into(pt, &mut packs);
        }
        let grids: Vec<Vec<f64>> = a.axes.iter().map(|ax| ax.grid.clone()).collect();
        let sources = a
            .axes
            .iter()
            .map(|ax| match (ax.var, axis_joint(ax.var)) {
                (AxisVar::Payload, _) | (_, None) => AxisSource::Payload,
                (_, Some(j)) => AxisSource::Measurement(a.joint_angle_measurement[j]),
            })
            .collect();
        let mut strides = vec![1; grids.len()];
        for k in (0..grids.len().saturating_sub(1)).rev() {
            strides[k] = strides[k + 1] * grids[k + 1].len();
        }
        Schedule {
            layout,
            packs,
            grids,
            sources,
            strides,
        }
    }

    /// The cell of axis `k` at value `s` (clamped to the grid); returns the clamped value too.
    pub fn select(&self, k: usize, s: f64) -> (Sel, f64) {
        let g = &self.grids[k];
        let last = g.len() - 1;
        let s = s.max(g[0]).min(g[last]);
        let mut i = 0;
        while i < last && g[i + 1] <= s {
            i += 1;
        }
        let stride = self.strides[k];
        if i == last {
            (
                Sel {
                    lo: i * stride,
                    hi: i * stride,
                    w: 0.0,
                },
                s,
            )
        } else {
            let w = (s - g[i]) / (g[i + 1] - g[i]);
            (
                Sel {
                    lo: i * stride,
                    hi: (i + 1) * stride,
                    w,
                },
                s,
            )
        }
    }
}

/// Multilinear interpolation of packs of length `len` stored back to back in `src`, one cell per
/// axis in `sel`, into `out` (`len` values).
///
/// Axes with w = 0 (on a grid value, or one-value axes) are dropped first, so they cost nothing
/// and reduce exactly. The remaining 2^k corners (k ≤ 3) are combined in one pass per element
/// with nested lerps v_lo + w·(v_hi − v_lo), the last axis innermost.
pub fn interpolate(src: &[f64], len: usize, sel: &[Sel], out: &mut [f64]) {
    let mut base = 0;
    let mut eff = [(0usize, 0.0f64); 3];
    let mut k = 0;
    for a in sel {
        base += a.lo;
        if a.w != 0.0 && a.hi != a.lo && k < 3 {
            eff[k] = (a.hi - a.lo, a.w);
            k += 1;
        }
    }
    let pack = |offset: usize| &src[(base + offset) * len..(base + offset + 1) * len];
    let out = &mut out[..len];
    match k {
        0 => out.copy_from_slice(pack(0)),
        1 => {
            let ((d0, w0), p0) = (eff[0], pack(0));
            let p1 = pack(d0);
            for j in 0..len {
                out[j] = p0[j] + w0 * (p1[j] - p0[j]);
            }
        }
        2 => {
            let ((d0, w0), (d1, w1)) = (eff[0], eff[1]);
            let (p00, p01, p10, p11) = (pack(0), pack(d1), pack(d0), pack(d0 + d1));
            for j in 0..len {
                let a = p00[j] + w1 * (p01[j] - p00[j]);
                let b = p10[j] + w1 * (p11[j] - p10[j]);
                out[j] = a + w0 * (b - a);
            }
        }
        _ => {
            let ((d0, w0), (d1, w1), (d2, w2)) = (eff[0], eff[1], eff[2]);
            let p = [
                pack(0),
                pack(d2),
                pack(d1),
                pack(d1 + d2),
                pack(d0),
                pack(d0 + d2),
                pack(d0 + d1),
                pack(d0 + d1 + d2),
            ];
            for j in 0..len {
                let a = p[0][j] + w2 * (p[1][j] - p[0][j]);
                let b = p[2][j] + w2 * (p[3][j] - p[2][j]);
                let c = p[4][j] + w2 * (p[5][j] - p[4][j]);
                let d = p[6][j] + w2 * (p[7][j] - p[6][j]);
                let ab = a + w1 * (b - a);
                let cd = c + w1 * (d - c);
                out[j] = ab + w0 * (cd - ab);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::ArtifactBuilder;

    #[test]
    fn select_picks_the_cell_and_never_reads_past_the_grid() {
        let a = ArtifactBuilder::new(1, 1, 1, 1)
            .axis(AxisVar::Payload, &[0.0, 0.5, 2.0])
            .build();
        let s = Schedule::new(&a, Dims::of(&a));
        let cases = [
            (-1.0, 0, 1, 0.0, 0.0),
            (0.0, 0, 1, 0.0, 0.0),
            (0.25, 0, 1, 0.5, 0.25),
            (0.5, 1, 2, 0.0, 0.5),
            (1.25, 1, 2, 0.5, 1.25),
            (2.0, 2, 2, 0.0, 2.0),
            (7.0, 2, 2, 0.0, 2.0),
        ];
        for (x, lo, hi, w, clamped) in cases {
            let (sel, c) = s.select(0, x);
            assert_eq!((sel.lo, sel.hi, sel.w, c), (lo, hi, w, clamped), "at {x}");
        }
    }
}
