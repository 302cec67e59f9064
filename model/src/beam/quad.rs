//! Composite Gauss–Legendre quadrature on [0, L].

const X4: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_3,
    0.339_981_043_584_856_3,
    0.861_136_311_594_052_6,
];
const W4: [f64; 4] = [
    0.347_854_845_137_453_9,
    0.652_145_154_862_546_1,
    0.652_145_154_862_546_1,
    0.347_854_845_137_453_9,
];

/// Nodes and weights of `segments` equal 4-point Gauss–Legendre rules over [0, length]: exact for
/// polynomials up to degree 7 on each segment (so for products of two cubic Hermite functions when the
/// segments are the finite elements).
pub fn composite_gauss4(length: f64, segments: usize) -> Vec<(f64, f64)> {
    let h = length / segments as f64;
    let mut out = Vec::with_capacity(4 * segments);
    for s in 0..segments {
        let mid = (s as f64 + 0.5) * h;
        for k in 0..4 {
            out.push((mid + 0.5 * h * X4[k], 0.5 * h * W4[k]));
        }
    }
    out
}
