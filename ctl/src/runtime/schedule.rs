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
    pub ff_x: Range<usize>,
    pub ff_u: Range<usize>,
    pub x0: Range<usize>,
    pub u0: Range<usize>,
    pub y0: Range<usize>,
    pub len: usize,
}

impl Layout {
    pub fn new(d: Dims) -> Layout {
        let Dims { n, m, p, c, cz, k } = d;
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
        let ff_x = take(n * k * c);
        let ff_u = take(m * k * c);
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
            ff_x,
            ff_u,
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
            &pt.ff_x.data,
            &pt.ff_u.data,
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
    let (base, eff, k) = effective(sel);
    let pack = |offset: usize| &src[(base + offset) * len..(base + offset + 1) * len];
    let out = &mut out[..len];
    match k {
        0 => out.copy_from_slice(pack(0)),
        // Zipped slices of equal length: no bounds checks, and the loops vectorise (the same
        // IEEE operations per element, so the same bits).
        1 => {
            let ((d0, w0), p0) = (eff[0], pack(0));
            let p1 = pack(d0);
            for ((o, &v0), &v1) in out.iter_mut().zip(p0).zip(p1) {
                *o = v0 + w0 * (v1 - v0);
            }
        }
        2 => {
            let ((d0, w0), (d1, w1)) = (eff[0], eff[1]);
            let (p00, p01, p10, p11) = (pack(0), pack(d1), pack(d0), pack(d0 + d1));
            for ((((o, &v00), &v01), &v10), &v11) in
                out.iter_mut().zip(p00).zip(p01).zip(p10).zip(p11)
            {
                let a = v00 + w1 * (v01 - v00);
                let b = v10 + w1 * (v11 - v10);
                *o = a + w0 * (b - a);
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
            for (j, o) in out.iter_mut().enumerate() {
                let v = |c: usize| p[c][j];
                let a = v(0) + w2 * (v(1) - v(0));
                let b = v(2) + w2 * (v(3) - v(2));
                let c = v(4) + w2 * (v(5) - v(4));
                let d = v(6) + w2 * (v(7) - v(6));
                let ab = a + w1 * (b - a);
                let cd = c + w1 * (d - c);
                *o = ab + w0 * (cd - ab);
            }
        }
    }
}

/// The base point (in points) of the cell and its axes with a non-zero weight, outermost first:
/// (offset in points of the upper neighbour, weight), and how many there are (≤ 3).
fn effective(sel: &[Sel]) -> (usize, [(usize, f64); 3], usize) {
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
    (base, eff, k)
}

/// The two faces of the current cell across its outermost effective axis, each already reduced
/// over the inner axes (the `ab` and `cd` of [`interpolate`]), and the cell and inner weights
/// they were reduced for.
///
/// With two or more effective axes, [`interpolate_cached`] reuses them while only the outermost
/// weight changes — the shipped 2DOF schedule (θ_b2 × payload) moves θ_b2 every sample and the
/// payload rarely — so a step costs one lerp per value instead of three (seven with three axes).
/// The values are the same operations on the same operands as in [`interpolate`], so the same
/// bits; on a change of cell or inner weight the faces are recomputed (the bounded worst case:
/// [`interpolate`]'s work plus two stores per value).
#[derive(Debug, Clone)]
pub struct FaceCache {
    key: Option<FaceKey>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// What the faces depend on: the cell base, the outer axis' offset and the inner axes (offset,
/// weight bits).
#[derive(Debug, Clone, Copy, PartialEq)]
struct FaceKey {
    base: usize,
    d0: usize,
    inner: [(usize, u64); 2],
    k: usize,
}

impl FaceCache {
    /// Buffers for packs of length `len` (allocates; call at construction).
    pub fn new(len: usize) -> FaceCache {
        FaceCache {
            key: None,
            lo: vec![0.0; len],
            hi: vec![0.0; len],
        }
    }
}

/// [`interpolate`] with the inner-axis reduction kept in `cache` (same result, bit for bit).
pub fn interpolate_cached(
    src: &[f64],
    len: usize,
    sel: &[Sel],
    cache: &mut FaceCache,
    out: &mut [f64],
) {
    let (base, eff, k) = effective(sel);
    if k < 2 {
        interpolate(src, len, sel, out);
        return;
    }
    let mut inner = [(0usize, 0u64); 2];
    for (slot, &(d, w)) in inner.iter_mut().zip(&eff[1..k]) {
        *slot = (d, w.to_bits());
    }
    let (d0, w0) = eff[0];
    let key = FaceKey { base, d0, inner, k };
    let (lo, hi) = (&mut cache.lo[..len], &mut cache.hi[..len]);
    if cache.key != Some(key) {
        let pack = |offset: usize| &src[(base + offset) * len..(base + offset + 1) * len];
        for (face, o) in [(&mut *lo, 0), (&mut *hi, d0)] {
            if k == 2 {
                let w1 = eff[1].1;
                let (p0, p1) = (pack(o), pack(o + eff[1].0));
                for ((f, &v0), &v1) in face.iter_mut().zip(p0).zip(p1) {
                    *f = v0 + w1 * (v1 - v0);
                }
            } else {
                let ((d1, w1), (d2, w2)) = (eff[1], eff[2]);
                let (p00, p01, p10, p11) = (pack(o), pack(o + d2), pack(o + d1), pack(o + d1 + d2));
                for ((((f, &v00), &v01), &v10), &v11) in
                    face.iter_mut().zip(p00).zip(p01).zip(p10).zip(p11)
                {
                    let a = v00 + w2 * (v01 - v00);
                    let b = v10 + w2 * (v11 - v10);
                    *f = a + w1 * (b - a);
                }
            }
        }
        cache.key = Some(key);
    }
    for ((o, &a), &b) in out[..len].iter_mut().zip(&*lo).zip(&*hi) {
        *o = a + w0 * (b - a);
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

    /// The cached interpolation gives `interpolate`'s bits over a walk that moves the outer
    /// weight, the inner weights, the cell, and lands on grid values (dropped axes).
    #[test]
    fn cached_interpolation_is_bit_identical_to_the_direct_one() {
        let (len, dims) = (7, [3usize, 4, 3]);
        let points: usize = dims.iter().product();
        let src: Vec<f64> = (0..points * len)
            .map(|i| ((i * 7919) % 1013) as f64 / 97.0 - 5.0)
            .collect();
        let strides = [dims[1] * dims[2], dims[2], 1];
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for axes in 1..=3 {
            let mut cache = FaceCache::new(len);
            let mut held = [Sel {
                lo: 0,
                hi: 0,
                w: 0.0,
            }; 3];
            for step in 0..400 {
                for (a, slot) in held.iter_mut().enumerate().take(axes) {
                    // The outer axis moves every step, the inner ones now and then.
                    if a == 0 || step % 17 == 0 || next() % 9 == 0 {
                        let i = (next() % (dims[a] as u64 - 1)) as usize;
                        let w = match next() % 5 {
                            0 => 0.0,
                            _ => (next() % 1000) as f64 / 1000.0,
                        };
                        *slot = Sel {
                            lo: i * strides[a],
                            hi: (i + 1) * strides[a],
                            w,
                        };
                    }
                }
                let sel = &held[..axes];
                let (mut want, mut got) = (vec![0.0; len], vec![0.0; len]);
                interpolate(&src, len, sel, &mut want);
                interpolate_cached(&src, len, sel, &mut cache, &mut got);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "axes {axes}, step {step}, {sel:?}");
            }
        }
    }
}
