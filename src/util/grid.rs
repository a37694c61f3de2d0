//! A scalar field sampled on the nodes of a regular grid, and its iso-lines by marching squares.

/// Values at the nodes (x0 + i·spacing, y0 + j·spacing), i < nx, j < ny, row by row from the
/// bottom (index j·nx + i).
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarGrid {
    pub x0: f64,
    pub y0: f64,
    pub spacing: f64,
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
}

/// A straight piece of an iso-line, from one point [x, y] to another.
pub type Segment = [[f64; 2]; 2];

impl ScalarGrid {
    /// The grid covering [x0, x1] × [y0, y1] at `spacing` (at least 2 × 2 nodes), each node's
    /// value given by `f(x, y)`.
    pub fn sample([x0, x1, y0, y1]: [f64; 4], spacing: f64, f: impl Fn(f64, f64) -> f64) -> Self {
        let count = |len: f64| ((len / spacing).floor() as usize + 1).max(2);
        let (nx, ny) = (count(x1 - x0), count(y1 - y0));
        let mut values = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                values.push(f(x0 + i as f64 * spacing, y0 + j as f64 * spacing));
            }
        }
        Self {
            x0,
            y0,
            spacing,
            nx,
            ny,
            values,
        }
    }

    fn at(&self, i: usize, j: usize) -> f64 {
        self.values[j * self.nx + i]
    }

    /// The iso-line `value = level` as segments, one or two per grid cell it crosses (marching
    /// squares with linear interpolation along the cell edges). A saddle cell (diagonal corners
    /// on the same side) is resolved by the cell's mean, so that the lines never cross.
    pub fn iso_segments(&self, level: f64) -> Vec<Segment> {
        let mut out = Vec::new();
        let s = self.spacing;
        for j in 0..self.ny.saturating_sub(1) {
            for i in 0..self.nx.saturating_sub(1) {
                // Corners counter-clockwise from the bottom left.
                let v = [
                    self.at(i, j),
                    self.at(i + 1, j),
                    self.at(i + 1, j + 1),
                    self.at(i, j + 1),
                ];
                if v.iter().any(|v| !v.is_finite()) {
                    continue;
                }
                let (x, y) = (self.x0 + i as f64 * s, self.y0 + j as f64 * s);
                let corner = [[x, y], [x + s, y], [x + s, y + s], [x, y + s]];
                // The point where edge k (corner k to corner k + 1) crosses the level.
                let cross = |k: usize| {
                    let (a, b) = (k, (k + 1) % 4);
                    let f = (level - v[a]) / (v[b] - v[a]);
                    [
                        corner[a][0] + f * (corner[b][0] - corner[a][0]),
                        corner[a][1] + f * (corner[b][1] - corner[a][1]),
                    ]
                };
                let above: Vec<bool> = v.iter().map(|&v| v >= level).collect();
                let crossed: Vec<usize> =
                    (0..4).filter(|&k| above[k] != above[(k + 1) % 4]).collect();
                match crossed.len() {
                    2 => out.push([cross(crossed[0]), cross(crossed[1])]),
                    4 => {
                        // Corners 0 and 2 on one side, 1 and 3 on the other: join so that the
                        // mean's side stays connected.
                        let centre_above = v.iter().sum::<f64>() / 4.0 >= level;
                        if centre_above == above[0] {
                            out.push([cross(0), cross(1)]);
                            out.push([cross(2), cross(3)]);
                        } else {
                            out.push([cross(3), cross(0)]);
                            out.push([cross(1), cross(2)]);
                        }
                    }
                    _ => {}
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_iso_line_lies_on_the_circle() {
        let r = 0.3;
        let grid = ScalarGrid::sample([-1.0, 1.0, -1.0, 1.0], 0.02, |x, y| {
            r - (x * x + y * y).sqrt()
        });
        assert_eq!((grid.nx, grid.ny), (101, 101));
        let segments = grid.iso_segments(0.0);
        // The circumference is 2πr ≈ 1.885: about 94 cells of 0.02 are crossed.
        let length: f64 = segments
            .iter()
            .map(|[a, b]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .sum();
        assert!(
            (length - 2.0 * std::f64::consts::PI * r).abs() < 0.01,
            "{length}"
        );
        for p in segments.iter().flatten() {
            let d = (p[0] * p[0] + p[1] * p[1]).sqrt();
            // A linear field's crossing is exact; the cone's is within the grid's curvature error.
            assert!((d - r).abs() < 1e-3, "{d}");
        }
    }

    #[test]
    fn a_flat_field_has_no_line_and_a_step_has_one() {
        let flat = ScalarGrid::sample([0.0, 1.0, 0.0, 1.0], 0.1, |_, _| 1.0);
        assert!(flat.iso_segments(0.5).is_empty());
        let step = ScalarGrid::sample([0.0, 1.0, 0.0, 1.0], 0.25, |_, y| 1.0 - y);
        let segments = step.iso_segments(0.5);
        assert_eq!(segments.len(), 4);
        for p in segments.iter().flatten() {
            assert!((p[1] - 0.5).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn saddles_give_two_separate_segments() {
        // Corners (0, 0) and (1, 1) wet, the other two dry.
        let mut g = ScalarGrid::sample([0.0, 1.0, 0.0, 1.0], 1.0, |_, _| 0.0);
        g.values = vec![1.0, 0.0, 0.0, 1.0];
        let segments = g.iso_segments(0.5);
        assert_eq!(segments.len(), 2);
        // The mean (0.5) counts as wet: the wet diagonal stays connected, and each segment cuts
        // off one dry corner, (1, 0) or (0, 1).
        let cuts_off = |[a, b]: [[f64; 2]; 2], corner: [f64; 2]| {
            let near =
                |p: [f64; 2]| (p[0] - corner[0]).abs() + (p[1] - corner[1]).abs() <= 0.5 + 1e-12;
            near(a) && near(b)
        };
        assert!(cuts_off(segments[0], [1.0, 0.0]) || cuts_off(segments[0], [0.0, 1.0]));
        assert!(cuts_off(segments[1], [1.0, 0.0]) || cuts_off(segments[1], [0.0, 1.0]));
    }
}
