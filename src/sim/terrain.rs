//! The ground: two 1-D grids along the track holding rut height and the soil properties the
//! wheels have left behind (MODEL §6). Indices here are 0-based: grid point `j` lies at
//! x = j·Δ (MODEL's 1-based j minus one).

/// Soil properties of one grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Rut surface height z_g [m] (0 = undisturbed ground).
    pub height_m: f64,
    pub unit_weight_n_m3: f64,
    pub cohesion_pa: f64,
    pub shear_modulus_m: f64,
}

/// Multipass constants (MODEL §6.2, the paper's Table 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultipassConstants {
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
}

/// Raised when a wheel or tine leaves the grid (the reference's array bounds, MODEL §2.7).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("position x = {x_m:.3} m is outside the ground grid (0 to {length_m:.2} m)")]
pub struct OffGrid {
    pub x_m: f64,
    pub length_m: f64,
}

/// One ground grid with the index written last.
/// The grid holds the points up to the last one written; those beyond are still
/// the virgin soil and take no memory, so that a run (and each copy of one, see
/// `run::Settled`) holds only the ground it has passed.
#[derive(Debug, Clone)]
pub struct GroundGrid {
    cells: Vec<Cell>,
    /// The number of points.
    points: usize,
    virgin: Cell,
    resolution_m: f64,
    last_written: usize,
}

/// The soil written at one pass over a point (MODEL §6.2 step 2).
fn pass_cell(virgin: &Cell, height_m: f64, slip: f64, passes: f64, k: &MultipassConstants) -> Cell {
    // Multipass factor Φ = (1 − e^(−|s|/k1))·k2 (P-35…P-37).
    let phi = (1.0 - super::fastmath::exp(-slip.abs() / k.k1)) * k.k2;
    let raise = 1.0 + phi + k.k3 * passes;
    Cell {
        height_m,
        unit_weight_n_m3: virgin.unit_weight_n_m3 * raise,
        cohesion_pa: virgin.cohesion_pa * raise,
        shear_modulus_m: virgin.shear_modulus_m * (1.0 - phi - k.k3 * passes),
    }
}

/// sum += times·c, field by field (height, unit weight, cohesion, shear modulus).
#[inline(always)]
fn add(sum: &mut [f64; 4], c: &Cell, times: f64) {
    sum[0] += times * c.height_m;
    sum[1] += times * c.unit_weight_n_m3;
    sum[2] += times * c.cohesion_pa;
    sum[3] += times * c.shear_modulus_m;
}

fn lerp(a: &Cell, b: &Cell, t: f64) -> Cell {
    let f = |x: f64, y: f64| x + t * (y - x);
    Cell {
        height_m: f(a.height_m, b.height_m),
        unit_weight_n_m3: f(a.unit_weight_n_m3, b.unit_weight_n_m3),
        cohesion_pa: f(a.cohesion_pa, b.cohesion_pa),
        shear_modulus_m: f(a.shear_modulus_m, b.shear_modulus_m),
    }
}

impl GroundGrid {
    /// A flat, uniform grid of `points` points; `initial_index` plays the reference's `index_init`.
    pub fn new(points: usize, resolution_m: f64, virgin: Cell, initial_index: usize) -> Self {
        GroundGrid {
            cells: Vec::new(),
            points,
            virgin,
            resolution_m,
            last_written: initial_index,
        }
    }

    pub fn len(&self) -> usize {
        self.points
    }

    pub fn is_empty(&self) -> bool {
        self.points == 0
    }

    /// Point `j` (< `len()`).
    #[inline]
    fn at(&self, j: usize) -> Cell {
        self.cells.get(j).copied().unwrap_or(self.virgin)
    }

    /// Point `j` (< `len()`) to write, the virgin points up to it stored first.
    #[inline]
    fn at_mut(&mut self, j: usize) -> &mut Cell {
        if j >= self.cells.len() {
            // Room doubles as the run goes on, but never beyond the whole grid.
            if j >= self.cells.capacity() {
                let room = (2 * (j + 1)).max(64).min(self.points).max(j + 1);
                self.cells.reserve_exact(room - self.cells.len());
            }
            self.cells.resize(j + 1, self.virgin);
        }
        &mut self.cells[j]
    }

    fn off_grid(&self, x_m: f64) -> OffGrid {
        OffGrid {
            x_m,
            length_m: (self.points - 1) as f64 * self.resolution_m,
        }
    }

    /// Grid index of x with MATLAB rounding (half away from zero), checked against the bounds.
    fn index_round(&self, x_m: f64) -> Result<usize, OffGrid> {
        let j = (x_m / self.resolution_m).round();
        if !(j >= 0.0 && (j as usize) < self.points) {
            return Err(self.off_grid(x_m));
        }
        Ok(j as usize)
    }

    /// Writes one pass at the exit point (x_e, z_e) and fills the gap to the point written last
    /// by linear interpolation (MODEL §6.2 steps 2–5). Returns the updated range `lo..=hi`.
    pub fn write_pass(&mut self, exit_x_m: f64, cell: Cell) -> Result<(usize, usize), OffGrid> {
        let j = self.index_round(exit_x_m)?;
        let prev = self.last_written;
        *self.at_mut(j) = cell;
        let mut lo = j;
        if j > prev + 1 {
            let gap = j - prev - 1;
            let a = self.at(prev);
            for i in 1..=gap {
                self.cells[prev + i] = lerp(&a, &cell, i as f64 / (gap + 1) as f64);
            }
            lo = prev + 1;
        }
        self.last_written = j;
        Ok((lo, j))
    }

    /// Mean of the cells whose points round into [x_lo, x_hi] (MODEL §6.3), lower end floored at 0.
    pub fn mean_round(&self, x_lo: f64, x_hi: f64) -> Result<Cell, OffGrid> {
        let lo = self.index_round(x_lo.max(0.0))?;
        let hi = self.index_round(x_hi.max(0.0))?;
        Ok(self.mean(lo, hi))
    }

    /// Mean height and cohesion at a tine tip: points ⌊x/Δ⌋ and ⌈x/Δ⌉ (MODEL §6.4 step 3).
    pub fn mean_at_tip(&self, x_m: f64) -> Result<Cell, OffGrid> {
        let u = (x_m / self.resolution_m).max(0.0);
        let (lo, hi) = (u.floor() as usize, u.ceil() as usize);
        if !x_m.is_finite() || hi >= self.points {
            return Err(self.off_grid(x_m));
        }
        Ok(self.mean(lo, hi))
    }

    fn mean(&self, lo: usize, hi: usize) -> Cell {
        let n = hi + 1 - lo;
        let stored = &self.cells[lo.min(self.cells.len())..(hi + 1).min(self.cells.len())];
        let beyond = n - stored.len();
        // Four running sums, point j into sum j mod 4: the additions of one sum then wait on
        // each other a quarter as long as in one sum over all (a rear-tire mean spans 64 points).
        let mut sums = [[0.0; 4]; 4];
        let chunks = stored.chunks_exact(4);
        let rest = chunks.remainder();
        for chunk in chunks {
            for (sum, c) in sums.iter_mut().zip(chunk) {
                add(sum, c, 1.0);
            }
        }
        for (sum, c) in sums.iter_mut().zip(rest) {
            add(sum, c, 1.0);
        }
        // The virgin points after the stored ones.
        add(&mut sums[0], &self.virgin, beyond as f64);
        let [a, b, c, d] = sums;
        let total: [f64; 4] = std::array::from_fn(|k| (a[k] + b[k]) + (c[k] + d[k]));
        let n = n as f64;
        Cell {
            height_m: total[0] / n,
            unit_weight_n_m3: total[1] / n,
            cohesion_pa: total[2] / n,
            shear_modulus_m: total[3] / n,
        }
    }

    pub fn cell(&self, j: usize) -> Cell {
        assert!(j < self.points, "point {j} of {}", self.points);
        self.at(j)
    }
}

/// Where a wheel leaves the ground it passes: its exit point (MODEL §6.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExitPoint {
    pub x_m: f64,
    pub z_m: f64,
}

/// Both grids of MODEL §6: the rear-tire grid (first pass, under the front wheel) and the tine
/// grid (second pass).
#[derive(Debug, Clone)]
pub struct Terrain {
    pub rear: GroundGrid,
    pub tine: GroundGrid,
    virgin: Cell,
    multipass: MultipassConstants,
}

impl Terrain {
    pub fn new(
        points: usize,
        resolution_m: f64,
        virgin: Cell,
        multipass: MultipassConstants,
        rear_index: usize,
        tine_index: usize,
    ) -> Self {
        Terrain {
            rear: GroundGrid::new(points, resolution_m, virgin, rear_index),
            tine: GroundGrid::new(points, resolution_m, virgin, tine_index),
            virgin,
            multipass,
        }
    }

    /// One step of ground updates (MODEL §6.2 and §6.4 steps 1–2): the front wheel's first pass
    /// into the rear grid, the merge into the tine grid, and the second pass (with the rear
    /// wheel's slip) written at `second_pass_exit`.
    pub fn update(
        &mut self,
        front_exit: ExitPoint,
        front_slip: f64,
        second_pass_exit: ExitPoint,
        rear_slip: f64,
    ) -> Result<(), OffGrid> {
        let first = pass_cell(
            &self.virgin,
            front_exit.z_m,
            front_slip,
            1.0,
            &self.multipass,
        );
        let (lo, hi) = self.rear.write_pass(front_exit.x_m, first)?;
        // §6.4 step 1: the tine grid takes the rear grid's fresh points.
        for j in lo..=hi {
            *self.tine.at_mut(j) = self.rear.cells[j];
        }
        let second = pass_cell(
            &self.virgin,
            second_pass_exit.z_m,
            rear_slip,
            2.0,
            &self.multipass,
        );
        self.tine.write_pass(second_pass_exit.x_m, second)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn virgin() -> Cell {
        Cell {
            height_m: 0.0,
            unit_weight_n_m3: 15000.0,
            cohesion_pa: 3000.0,
            shear_modulus_m: 0.008,
        }
    }
    const K: MultipassConstants = MultipassConstants {
        k1: 0.1178,
        k2: 0.1672,
        k3: 0.0348,
    };

    #[test]
    fn pass_raises_density_and_lowers_k_by_the_multipass_factor() {
        // s = k1 ⇒ Φ = (1 − e⁻¹)·k2 = 0.105690…
        let c = pass_cell(&virgin(), -0.02, K.k1, 1.0, &K);
        let phi = (1.0 - (-1.0f64).exp()) * 0.1672;
        assert!((c.cohesion_pa - 3000.0 * (1.0 + phi + 0.0348)).abs() < 1e-9);
        assert!((c.shear_modulus_m - 0.008 * (1.0 - phi - 0.0348)).abs() < 1e-12);
        assert_eq!(c.height_m, -0.02);
    }

    #[test]
    fn gap_is_filled_linearly_between_writes() {
        let mut g = GroundGrid::new(100, 0.01, virgin(), 10);
        let a = Cell {
            height_m: -0.01,
            ..virgin()
        };
        g.write_pass(0.10, a).unwrap();
        let b = Cell {
            height_m: -0.05,
            ..virgin()
        };
        let (lo, hi) = g.write_pass(0.14, b).unwrap();
        assert_eq!((lo, hi), (11, 14));
        for (j, want) in [(11, -0.02), (12, -0.03), (13, -0.04), (14, -0.05)] {
            assert!((g.cell(j).height_m - want).abs() < 1e-12, "point {j}");
        }
        // Standing still rewrites only the point itself.
        assert_eq!(g.write_pass(0.14, a).unwrap(), (14, 14));
    }

    #[test]
    fn reads_round_like_matlab_and_reject_off_grid() {
        let mut g = GroundGrid::new(50, 0.01, virgin(), 0);
        g.write_pass(
            0.02,
            Cell {
                height_m: -0.04,
                ..virgin()
            },
        )
        .unwrap(); // fills 1, 2
        // window 0.006..0.031 rounds to points 1..3 (half away from zero): (−0.02 −0.04 + 0)/3
        let m = g.mean_round(0.006, 0.031).unwrap();
        assert!((m.height_m + 0.02).abs() < 1e-12);
        let t = g.mean_at_tip(0.015).unwrap(); // points 1 and 2
        assert!((t.height_m + 0.03).abs() < 1e-12);
        assert!(g.mean_round(0.3, 0.6).is_err());
    }
}
