//! Lookup tables with Simulink's default semantics (MODEL §10.2): linear interpolation,
//! linear extrapolation beyond the end breakpoints, binary search.

/// Index `i` of the segment [x_i, x_{i+1}] used for `x` (the end segments extrapolate).
#[inline]
fn segment(breaks: &[f64], x: f64) -> usize {
    let last = breaks.len() - 2;
    // partition_point: first index whose breakpoint exceeds x.
    breaks.partition_point(|&b| b <= x).saturating_sub(1).min(last)
}

/// y(x) by linear interpolation/extrapolation. Breakpoints strictly increasing, len ≥ 2.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1 {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Table1 {
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        assert!(x.len() >= 2 && x.len() == y.len(), "validated table");
        Table1 { x, y }
    }

    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let i = segment(&self.x, x);
        let t = (x - self.x[i]) / (self.x[i + 1] - self.x[i]);
        self.y[i] + t * (self.y[i + 1] - self.y[i])
    }

    pub fn x(&self) -> &[f64] {
        &self.x
    }
    pub fn y(&self) -> &[f64] {
        &self.y
    }
}

/// z(x, y) by bilinear interpolation/extrapolation; `z[i][j]` belongs to (x_i, y_j).
#[derive(Debug, Clone, PartialEq)]
pub struct Table2 {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

impl Table2 {
    pub fn new(x: Vec<f64>, y: Vec<f64>, z: &[Vec<f64>]) -> Self {
        assert!(x.len() >= 2 && y.len() >= 2 && z.len() == x.len(), "validated table");
        let flat: Vec<f64> = z.iter().flat_map(|row| row.iter().copied()).collect();
        assert_eq!(flat.len(), x.len() * y.len(), "validated table");
        Table2 { x, y, z: flat }
    }

    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        let i = segment(&self.x, x);
        let j = segment(&self.y, y);
        let tx = (x - self.x[i]) / (self.x[i + 1] - self.x[i]);
        let ty = (y - self.y[j]) / (self.y[j + 1] - self.y[j]);
        let n = self.y.len();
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
    fn bilinear_matches_hand_value() {
        let t = Table2::new(vec![0.0, 2.0], vec![0.0, 10.0], &[vec![1.0, 3.0], vec![5.0, 7.0]]);
        // z = 1 + 2x + 0.2y
        assert!((t.eval(1.0, 5.0) - 4.0).abs() < 1e-12);
        assert!((t.eval(3.0, 20.0) - 11.0).abs() < 1e-12);
    }
}
