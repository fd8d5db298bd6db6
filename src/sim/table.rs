//! Lookup tables with Simulink's default semantics (MODEL §10.2): linear interpolation,
//! linear extrapolation beyond the end breakpoints, binary search.

/// Breakpoints with a bucket index for O(1) segment search: bucket `b` of a uniform grid over
/// [x_0, x_last] stores the segment that contains its left edge, and the search walks on from
/// there (at most a few steps, since buckets are no wider than the narrowest segment allows).
#[derive(Debug, Clone, PartialEq)]
struct Breaks {
    x: Vec<f64>,
    /// 1/(x_{i+1} − x_i) of each segment.
    inv_width: Vec<f64>,
    /// The ends of the x each segment is used for: x_i and x_{i+1}, but −∞ for the first and +∞
    /// for the last, which extrapolate.
    lower: Vec<f64>,
    upper: Vec<f64>,
    bucket_start: Vec<usize>,
    inv_bucket: f64,
}

impl Breaks {
    fn new(x: Vec<f64>) -> Self {
        let n = x.len();
        let span = x[n - 1] - x[0];
        let buckets = (4 * n).min(4096);
        let inv_bucket = buckets as f64 / span;
        let bucket_start = (0..buckets)
            .map(|b| {
                let edge = x[0] + b as f64 / inv_bucket;
                x.partition_point(|&v| v <= edge)
                    .saturating_sub(1)
                    .min(n - 2)
            })
            .collect();
        let inv_width = x.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        let mut lower = x[..n - 1].to_vec();
        let mut upper = x[1..].to_vec();
        lower[0] = f64::NEG_INFINITY;
        upper[n - 2] = f64::INFINITY;
        Breaks {
            x,
            inv_width,
            lower,
            upper,
            bucket_start,
            inv_bucket,
        }
    }

    /// Index `i` of the segment [x_i, x_{i+1}] used for `x` (the end segments extrapolate).
    #[inline]
    fn segment(&self, x: f64) -> usize {
        let last = self.x.len() - 2;
        let u = (x - self.x[0]) * self.inv_bucket;
        if u.is_nan() || u < 0.0 {
            return 0; // below the table, or NaN
        }
        let b = (u as usize).min(self.bucket_start.len() - 1);
        let mut i = self.bucket_start[b];
        while i < last && x >= self.x[i + 1] {
            i += 1;
        }
        i
    }

    /// The segment `i` for `x` and the position t = (x − x_i)/(x_{i+1} − x_i) in it.
    #[cfg(test)]
    fn locate(&self, x: f64) -> (usize, f64) {
        let i = self.segment(x);
        (i, (x - self.x[i]) * self.inv_width[i])
    }

    /// The segment and position of `locate`, trying the segment `hint` first (one used for a nearby x) and leaving the
    /// segment found in it: the same segment as the search finds.
    #[inline(always)]
    fn locate_from(&self, x: f64, hint: &mut usize) -> (usize, f64) {
        let h = *hint;
        let fits = h < self.lower.len() && x >= self.lower[h] && x < self.upper[h];
        let i = if fits { h } else { self.segment(x) };
        *hint = i;
        (i, (x - self.x[i]) * self.inv_width[i])
    }
}

/// y(x) by linear interpolation/extrapolation. Breakpoints strictly increasing, len ≥ 2.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1 {
    x: Breaks,
    y: Vec<f64>,
}

impl Table1 {
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        assert!(x.len() >= 2 && x.len() == y.len(), "validated table");
        Table1 {
            x: Breaks::new(x),
            y,
        }
    }

    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        self.eval_from(x, &mut 0)
    }

    /// `eval`, trying the segment in `hint` first and leaving the one used there.
    #[inline(always)]
    pub fn eval_from(&self, x: f64, hint: &mut usize) -> f64 {
        let (i, t) = self.x.locate_from(x, hint);
        self.y[i] + t * (self.y[i + 1] - self.y[i])
    }

    pub fn x(&self) -> &[f64] {
        &self.x.x
    }
    pub fn y(&self) -> &[f64] {
        &self.y
    }
}

/// z(x, y) by bilinear interpolation/extrapolation; `z[i][j]` belongs to (x_i, y_j).
#[derive(Debug, Clone, PartialEq)]
pub struct Table2 {
    x: Breaks,
    y: Breaks,
    z: Vec<f64>,
}

impl Table2 {
    pub fn new(x: Vec<f64>, y: Vec<f64>, z: &[Vec<f64>]) -> Self {
        assert!(
            x.len() >= 2 && y.len() >= 2 && z.len() == x.len(),
            "validated table"
        );
        let flat: Vec<f64> = z.iter().flat_map(|row| row.iter().copied()).collect();
        assert_eq!(flat.len(), x.len() * y.len(), "validated table");
        Table2 {
            x: Breaks::new(x),
            y: Breaks::new(y),
            z: flat,
        }
    }

    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        self.eval_from(x, y, &mut (0, 0))
    }

    /// `eval`, trying the segments in `hint` first and leaving the ones used there.
    #[inline(always)]
    pub fn eval_from(&self, x: f64, y: f64, hint: &mut (usize, usize)) -> f64 {
        let (i, tx) = self.x.locate_from(x, &mut hint.0);
        let (j, ty) = self.y.locate_from(y, &mut hint.1);
        let n = self.y.x.len();
        let z00 = self.z[i * n + j];
        let z01 = self.z[i * n + j + 1];
        let z10 = self.z[(i + 1) * n + j];
        let z11 = self.z[(i + 1) * n + j + 1];
        let a = z00 + ty * (z01 - z00);
        let b = z10 + ty * (z11 - z10);
        a + tx * (b - a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_extrapolates_linearly() {
        let t = Table1::new(vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 3.0]);
        assert_eq!(t.eval(0.5), 1.0);
        assert_eq!(t.eval(2.0), 2.5);
        assert_eq!(t.eval(5.0), 4.0); // last segment slope 0.5
        assert_eq!(t.eval(-1.0), -2.0); // first segment slope 2
        assert_eq!(t.eval(1.0), 2.0);
    }

    #[test]
    fn bucket_search_finds_the_same_segment_as_a_plain_search() {
        let x = vec![0.0, 75.0, 80.0, 85.0, 90.0, 200.0, 310.0];
        let b = Breaks::new(x.clone());
        for k in -50..4000 {
            let v = k as f64 * 0.0871;
            let plain = x
                .partition_point(|&p| p <= v)
                .saturating_sub(1)
                .min(x.len() - 2);
            assert_eq!(b.segment(v), plain, "x = {v}");
        }
        assert_eq!(b.segment(f64::NAN), 0);
    }

    #[test]
    fn a_hint_finds_the_same_segment_as_the_search() {
        let b = Breaks::new(vec![0.0, 75.0, 80.0, 85.0, 90.0, 200.0, 310.0]);
        for k in -50..4000 {
            let v = k as f64 * 0.0871;
            for h in 0..6 {
                let mut hint = h;
                assert_eq!(
                    b.locate_from(v, &mut hint),
                    b.locate(v),
                    "x = {v}, hint {h}"
                );
                assert_eq!(hint, b.segment(v));
            }
        }
        let mut hint = 3;
        assert_eq!(b.locate_from(f64::NAN, &mut hint).0, 0);
    }

    #[test]
    fn bilinear_matches_hand_value() {
        let t = Table2::new(
            vec![0.0, 2.0],
            vec![0.0, 10.0],
            &[vec![1.0, 3.0], vec![5.0, 7.0]],
        );
        // z = 1 + 2x + 0.2y
        assert!((t.eval(1.0, 5.0) - 4.0).abs() < 1e-12);
        assert!((t.eval(3.0, 20.0) - 11.0).abs() < 1e-12);
    }
}
