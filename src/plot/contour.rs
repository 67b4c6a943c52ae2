//! Zero level curves of a sampled field by marching squares, for the boundaries and singularity curves.

/// A field sampled on a regular grid: `values[i * ny + j]` at `(x0 + i dx, y0 + j dy)`; NaN = undefined.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// Row-major values (`x` index outer).
    pub values: &'a [f64],
    /// Samples along `x`.
    pub nx: usize,
    /// Samples along `y`.
    pub ny: usize,
    /// First `x`.
    pub x0: f64,
    /// `x` spacing.
    pub dx: f64,
    /// First `y`.
    pub y0: f64,
    /// `y` spacing.
    pub dy: f64,
}

/// A straight piece of a level curve, `(x, y)` end points.
pub type Segment = [(f64, f64); 2];

/// Segments of the curve `field = 0`, linearly interpolated along cell edges. Cells with an undefined
/// corner are skipped; saddle cells are resolved by the mean of their corners.
pub fn zero_contour(field: &Field) -> Vec<Segment> {
    let Field { values, nx, ny, x0, dx, y0, dy } = *field;
    let at = |i: usize, j: usize| values[i * ny + j];
    let mut out = Vec::new();
    for i in 0..nx.saturating_sub(1) {
        for j in 0..ny.saturating_sub(1) {
            // Corners counter-clockwise from (i, j); edge k runs from corner k to corner k + 1.
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let v = corners.map(|(a, b)| at(a, b));
            if v.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let positive = v.map(|x| x > 0.0);
            let crossing = |k: usize| -> Option<(f64, f64)> {
                let m = (k + 1) % 4;
                if positive[k] == positive[m] {
                    return None;
                }
                let t = v[k] / (v[k] - v[m]);
                let (a, b) = (corners[k], corners[m]);
                let x = x0 + dx * (a.0 as f64 + t * (b.0 as f64 - a.0 as f64));
                let y = y0 + dy * (a.1 as f64 + t * (b.1 as f64 - a.1 as f64));
                Some((x, y))
            };
            let e: [Option<(f64, f64)>; 4] = [crossing(0), crossing(1), crossing(2), crossing(3)];
            let points: Vec<(f64, f64)> = e.iter().flatten().copied().collect();
            match points.len() {
                2 => out.push([points[0], points[1]]),
                4 => {
                    let centre_positive = v.iter().sum::<f64>() / 4.0 > 0.0;
                    let [Some(p0), Some(p1), Some(p2), Some(p3)] = e else { unreachable!() };
                    if centre_positive == positive[0] {
                        // Corners 0 and 2 are joined through the centre: cut off corners 1 and 3.
                        out.push([p0, p1]);
                        out.push([p2, p3]);
                    } else {
                        out.push([p3, p0]);
                        out.push([p1, p2]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_contour_lies_on_the_circle() {
        let (n, r) = (41, 0.6);
        let h = 2.0 / (n - 1) as f64;
        let mut values = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (-1.0 + i as f64 * h, -1.0 + j as f64 * h);
                values[i * n + j] = x * x + y * y - r * r;
            }
        }
        let f = Field { values: &values, nx: n, ny: n, x0: -1.0, dx: h, y0: -1.0, dy: h };
        let segs = zero_contour(&f);
        // Roughly 2 pi r / h cells are crossed.
        assert!(segs.len() > 50 && segs.len() < 100, "{}", segs.len());
        for s in &segs {
            for (x, y) in s {
                assert!(((x * x + y * y).sqrt() - r).abs() < h * h, "({x}, {y})");
            }
        }
        // Undefined corners drop their cells: no curve where the field is NaN.
        let half: Vec<f64> =
            values.iter().enumerate().map(|(k, v)| if k / n < n / 2 { f64::NAN } else { *v }).collect();
        let segs = zero_contour(&Field { values: &half, ..f });
        assert!(segs.iter().flatten().all(|(x, _)| *x >= -h));
    }
}
