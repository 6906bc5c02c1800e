//! The feature axes the limbic fields live on: an axis maps cells to a quantity (arousal,
//! valence, performance, reward), a Gaussian input is written as the product of one profile per
//! axis (two short rows of exps instead of one per cell), and a field's peak is read back in the
//! axes' units.

use serde::{Deserialize, Serialize};

/// `cells` cells spread evenly from `min` (cell 0) to `max` (the last cell).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The quantity at the first cell.
    pub min: f32,
    /// The quantity at the last cell.
    pub max: f32,
    /// Cells along the axis (at least 2).
    pub cells: usize,
}

impl Axis {
    /// An axis from `min` to `max` over `cells` cells.
    pub const fn new(min: f32, max: f32, cells: usize) -> Self {
        Self { min, max, cells }
    }

    /// Whether the axis is usable: finite, increasing, two cells or more.
    pub fn is_valid(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.max > self.min && self.cells >= 2
    }

    /// The quantity per cell.
    pub fn step(&self) -> f32 {
        (self.max - self.min) / (self.cells - 1) as f32
    }

    /// The quantity at cell `i`.
    pub fn at(&self, i: usize) -> f32 {
        self.min + i as f32 * self.step()
    }

    /// The quantity at a fractional cell position.
    pub fn at_position(&self, x: f32) -> f32 {
        self.min + x * self.step()
    }

    /// `v` scaled to [-1, 1] over the axis (unclamped).
    pub fn centred(&self, v: f32) -> f32 {
        2.0 * (v - self.min) / (self.max - self.min) - 1.0
    }

    /// `out[i] = exp(-(at(i) - centre)^2 / 2 sigma^2)`, sigma in the axis's units (> 0).
    pub fn gaussian(&self, centre: f32, sigma: f32, out: &mut [f32]) {
        let s2 = 2.0 * sigma * sigma;
        for (i, o) in out.iter_mut().enumerate().take(self.cells) {
            let d = self.at(i) - centre;
            *o = (-d * d / s2).exp();
        }
    }
}

/// The largest value of a row-major `rows` x `cols` field and where it is: (value, row, col).
/// The first of equal maxima wins; a NaN never does. In lanes, so the compiler vectorises it.
pub fn peak(values: &[f32], cols: usize) -> (f32, usize, usize) {
    const L: usize = 16;
    let mut lanes = [f32::NEG_INFINITY; L];
    let chunks = values.chunks_exact(L);
    let rest = chunks.remainder();
    for c in chunks {
        for (m, &v) in lanes.iter_mut().zip(c) {
            *m = if v > *m { v } else { *m };
        }
    }
    let best = lanes
        .iter()
        .chain(rest)
        .fold(f32::NEG_INFINITY, |m, &v| if v > m { v } else { m });
    // the first chunk that holds it, then the place in the chunk
    let at = values
        .chunks(L)
        .position(|c| c.iter().fold(false, |hit, &v| hit | (v == best)))
        .and_then(|k| {
            let chunk = &values[k * L..(k * L + L).min(values.len())];
            chunk.iter().position(|&v| v == best).map(|i| k * L + i)
        })
        .unwrap_or(0);
    let cols = cols.max(1);
    (best, at / cols, at % cols)
}

/// The centre of mass (row, col, fractional) of the non-negative `weights` of a row-major
/// field within `radius` cells (a square) of `(row, col)`: the place of the peak there, not
/// pulled towards another one elsewhere. `None` when they sum to nothing.
pub fn centroid_near(
    weights: &[f32],
    cols: usize,
    (row, col): (usize, usize),
    radius: usize,
) -> Option<(f32, f32)> {
    let cols = cols.max(1);
    let rows = weights.len() / cols;
    let (r0, r1) = (row.saturating_sub(radius), (row + radius + 1).min(rows));
    let (c0, c1) = (col.saturating_sub(radius), (col + radius + 1).min(cols));
    let (mut total, mut rows_sum, mut cols_sum) = (0.0f32, 0.0f32, 0.0f32);
    for r in r0..r1 {
        let (mut row_total, mut row_cols) = (0.0f32, 0.0f32);
        for (c, &w) in weights[r * cols + c0..r * cols + c1].iter().enumerate() {
            let w = w.max(0.0);
            row_total += w;
            row_cols += w * (c0 + c) as f32;
        }
        total += row_total;
        rows_sum += row_total * r as f32;
        cols_sum += row_cols;
    }
    (total > 0.0).then(|| (rows_sum / total, cols_sum / total))
}

/// A COSIVINA preset (made for a 100-cell field: kernel widths 5 and 10 cells) with its kernel
/// widths scaled to a field of `cells` cells per axis, so that a plane keeps the same interaction
/// widths in its own units whatever its resolution.
pub fn scaled_preset(
    preset: bica_neural::field::FieldParams,
    cells: usize,
) -> bica_neural::field::FieldParams {
    let k = (cells.max(2) - 1) as f32 / 100.0;
    let mut p = preset;
    p.kernel.excitation.sigma *= k;
    p.kernel.inhibition.sigma *= k;
    p
}

/// `field` shaped as a square plane of `cells` x `cells` with zero borders (the limbic planes
/// are bounded axes, not rings).
pub fn square_plane(
    field: bica_neural::field::FieldParams,
    cells: usize,
) -> bica_neural::field::FieldParams {
    bica_neural::field::FieldParams {
        rows: cells,
        cols: cells,
        border: bica_neural::field::Border::Zero,
        ..field
    }
}

/// How far from a field's maximum its peak's centroid looks: three excitation widths (cells).
pub fn centroid_reach(field: &bica_neural::field::FieldParams) -> usize {
    (3.0 * field.kernel.excitation.sigma).ceil().max(1.0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_axis_maps_cells_to_its_quantity() {
        let a = Axis::new(-1.0, 1.0, 101);
        assert!(a.is_valid());
        assert_eq!(a.at(0), -1.0);
        assert_eq!(a.at(50), 0.0);
        assert!((a.at(100) - 1.0).abs() < 1e-6);
        assert_eq!(a.centred(0.5), 0.5);
        let r = Axis::new(0.0, 4.0, 101);
        assert_eq!(r.centred(2.0), 0.0);
        assert_eq!(r.centred(0.0), -1.0);
        assert!(!Axis::new(1.0, 1.0, 10).is_valid());
        assert!(!Axis::new(0.0, 1.0, 1).is_valid());
        assert!(!Axis::new(f32::NAN, 1.0, 10).is_valid());
    }

    #[test]
    fn the_gaussian_profile_peaks_at_its_centre() {
        let a = Axis::new(0.0, 1.0, 11);
        let mut g = vec![0.0; 11];
        a.gaussian(0.3, 0.1, &mut g);
        assert!((g[3] - 1.0).abs() < 1e-6);
        // one sigma away: e^(-1/2)
        assert!((g[4] - (-0.5f32).exp()).abs() < 1e-6);
        assert!((g[2] - g[4]).abs() < 1e-6);
    }

    #[test]
    fn the_peak_is_found_with_its_row_and_column() {
        let mut f = vec![0.0; 12];
        f[7] = 3.0;
        f[9] = f32::NAN;
        assert_eq!(peak(&f, 4), (3.0, 1, 3));
        assert_eq!(peak(&[1.0, 1.0], 2), (1.0, 0, 0));
    }

    #[test]
    fn the_peak_is_found_in_long_fields_too() {
        // past the lanes, with a remainder, a tie (the first wins) and NaNs
        let mut f: Vec<f32> = (0..1003).map(|i| (i % 7) as f32).collect();
        f[500] = 9.0;
        f[900] = 9.0;
        f[3] = f32::NAN;
        assert_eq!(peak(&f, 10), (9.0, 50, 0));
        f[1002] = 10.0;
        assert_eq!(peak(&f, 10), (10.0, 100, 2));
        assert_eq!(peak(&[f32::NAN; 3], 3).0, f32::NEG_INFINITY);
    }

    #[test]
    fn the_centroid_weighs_the_positive_cells_near_the_peak() {
        // 2 x 3: weight 1 at (0, 0), 3 at (1, 2), negatives ignored
        let w = [1.0, -5.0, 0.0, 0.0, 0.0, 3.0];
        let (r, c) = centroid_near(&w, 3, (1, 2), 5).unwrap();
        assert!(
            (r - 0.75).abs() < 1e-6 && (c - 1.5).abs() < 1e-6,
            "{r}, {c}"
        );
        // a radius of 0 sees the peak's cell alone; a radius of 1 leaves out (0, 0)
        assert_eq!(centroid_near(&w, 3, (1, 2), 0), Some((1.0, 2.0)));
        assert_eq!(centroid_near(&w, 3, (1, 2), 1), Some((1.0, 2.0)));
        assert_eq!(centroid_near(&[0.0, -1.0], 2, (0, 0), 3), None);
    }
}
