//! Cavities: air enclosed by water, found on a grid of square cells. A cell is solid where the
//! walls fill half the kernel around its centre, water where the fluid fraction is at least 0.5
//! (the free surface's definition, as the probes draw it), air otherwise. Air connected, side by
//! side through air, to the open top is open air; every other connected patch of air is a
//! cavity. The bubble probe measures them; the `entrapped_air` effect gives them a pressure.

use super::kernel::Kernel;
use super::particles::{Fluid, Walls};
use glam::DVec2;

/// What a cell of an [`AirMap`] holds: a cavity's index, or one of these.
pub const SOLID: u32 = u32::MAX;
pub const WATER: u32 = u32::MAX - 1;
pub const OPEN_AIR: u32 = u32::MAX - 2;

/// Where the air is open to the atmosphere.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Opening {
    /// Through the region's top edge: an open tank, or the probe's region.
    Top,
    /// Nowhere: a closed tank, all of whose air is enclosed.
    Closed,
}

/// Square-ish cells over a rectangle, each labelled solid, water, open air or cavity k.
#[derive(Clone, Debug, PartialEq)]
pub struct AirMap {
    pub nx: usize,
    pub ny: usize,
    /// The region's lower-left corner [m].
    pub origin: DVec2,
    /// Cell sides [m]: the region's sides divided into whole cells.
    pub cell: DVec2,
    /// Per cell, row by row from the bottom: a cavity's index (0, 1, … in the order of the
    /// first cell of each, row by row), or [`SOLID`], [`WATER`], [`OPEN_AIR`].
    pub labels: Vec<u32>,
    /// How many cavities the labels number.
    pub cavities: usize,
}

/// The fluid and wall particles a map is made of, and the kernel that spreads them.
pub struct Spread<'a, K> {
    pub fluid: &'a Fluid,
    pub walls: &'a Walls,
    pub rho0: f64,
    pub kernel: K,
    /// The square of the kernel's support radius, (2h)² [m²].
    pub support2: f64,
}

impl<K: Kernel> Spread<'_, K> {
    /// Each particle's kernel-weighted volume summed onto the cell centres of `grid` within its
    /// support: (fluid, walls), a scatter over particles, far cheaper than a gather at every
    /// cell. In f32: the sums are only compared with 0.5.
    fn volumes(&self, grid: &AirMap) -> (Vec<f32>, Vec<f32>) {
        let n = grid.nx * grid.ny;
        let (mut fluid, mut walls) = (vec![0.0f32; n], vec![0.0f32; n]);
        let (support2, reach) = (self.support2, self.support2.sqrt());
        let spread = |sums: &mut [f32], x: DVec2, volume: f64| {
            let Some((is, js)) = grid.cells_near(x, reach) else {
                return;
            };
            let (o, w) = (grid.origin, grid.cell);
            for j in js {
                let cy = o.y + (j as f64 + 0.5) * w.y;
                for i in is.clone() {
                    let c = DVec2::new(o.x + (i as f64 + 0.5) * w.x, cy);
                    let r2 = (c - x).length_squared();
                    if r2 < support2 {
                        sums[j * grid.nx + i] += (volume * self.kernel.w(r2.sqrt())) as f32;
                    }
                }
            }
        };
        let f = self.fluid;
        for (x, rho) in f.pos.iter().zip(&f.rho) {
            spread(&mut fluid, *x, f.mass / rho);
        }
        for (x, m) in self.walls.pos.iter().zip(&self.walls.mass) {
            spread(&mut walls, *x, m / self.rho0);
        }
        (fluid, walls)
    }
}

/// Whether a cell with these kernel sums is air: not solid (walls < 0.5) and a fluid fraction
/// c = fluid / (1 − walls) below 0.5 (the walls' share is taken out of the denominator, so that
/// water touching a wall reads c ≈ 1).
fn is_air(fluid: f32, walls: f32) -> bool {
    walls < 0.5 && fraction(fluid, walls) < 0.5
}

fn fraction(fluid: f32, walls: f32) -> f32 {
    fluid / (1.0 - walls).max(0.2)
}

impl AirMap {
    /// An unlabelled grid of cells of side about `cell` over `[x0, x1, y0, y1]`.
    pub fn empty([x0, x1, y0, y1]: [f64; 4], cell: f64) -> Self {
        let nx = ((x1 - x0) / cell).ceil().max(1.0) as usize;
        let ny = ((y1 - y0) / cell).ceil().max(1.0) as usize;
        Self {
            nx,
            ny,
            origin: DVec2::new(x0, y0),
            cell: DVec2::new((x1 - x0) / nx as f64, (y1 - y0) / ny as f64),
            labels: Vec::new(),
            cavities: 0,
        }
    }

    /// The map of `region` on cells of side about `cell`.
    pub fn scan<K: Kernel>(
        spread: &Spread<K>,
        region: [f64; 4],
        cell: f64,
        opening: Opening,
    ) -> Self {
        let mut map = Self::empty(region, cell);
        let (fluid, walls) = spread.volumes(&map);
        let (nx, ny) = (map.nx, map.ny);
        map.labels = fluid
            .iter()
            .zip(&walls)
            .map(|(&f, &w)| {
                if w >= 0.5 {
                    SOLID
                } else if is_air(f, w) {
                    OPEN_AIR // for now: air, open or not
                } else {
                    WATER
                }
            })
            .collect();
        drop((fluid, walls));
        // Flood the open air from the top row; what air is left is enclosed.
        const AIR: u32 = u32::MAX - 3;
        for l in map.labels.iter_mut() {
            if *l == OPEN_AIR {
                *l = AIR;
            }
        }
        if opening == Opening::Top {
            let top: Vec<usize> = ((ny - 1) * nx..ny * nx).collect();
            map.flood(top, AIR, OPEN_AIR);
        }
        // Number the cavities in the order of their first cell.
        for k in 0..nx * ny {
            if map.labels[k] == AIR {
                let next = map.cavities as u32;
                map.flood(vec![k], AIR, next);
                map.cavities += 1;
            }
        }
        map
    }

    /// Relabels `from` as `to` in every cell reached from `seeds` through cells labelled `from`,
    /// side by side.
    fn flood(&mut self, seeds: Vec<usize>, from: u32, to: u32) {
        let mut stack: Vec<usize> = seeds
            .into_iter()
            .filter(|&k| self.labels[k] == from)
            .collect();
        for &k in &stack {
            self.labels[k] = to;
        }
        while let Some(k) = stack.pop() {
            for n in self.sides(k).into_iter().flatten() {
                if self.labels[n] == from {
                    self.labels[n] = to;
                    stack.push(n);
                }
            }
        }
    }

    /// The cells beside cell k (left, right, below, above), where the grid has them.
    pub fn sides(&self, k: usize) -> [Option<usize>; 4] {
        let (nx, ny) = (self.nx, self.ny);
        let (i, j) = (k % nx, k / nx);
        [
            (i > 0).then(|| k - 1),
            (i + 1 < nx).then(|| k + 1),
            (j > 0).then(|| k - nx),
            (j + 1 < ny).then(|| k + nx),
        ]
    }

    /// The number of cells in cavities.
    pub fn enclosed_cells(&self) -> usize {
        self.labels.iter().filter(|&&l| l < OPEN_AIR).count()
    }

    /// The area of one cell [m²].
    pub fn cell_area(&self) -> f64 {
        self.cell.x * self.cell.y
    }

    /// The centre of cell k.
    pub fn centre(&self, k: usize) -> DVec2 {
        let (i, j) = (k % self.nx, k / self.nx);
        self.origin
            + DVec2::new(
                (i as f64 + 0.5) * self.cell.x,
                (j as f64 + 0.5) * self.cell.y,
            )
    }

    /// The cell holding x, if the map covers it.
    pub fn cell_of(&self, x: DVec2) -> Option<usize> {
        let q = (x - self.origin) / self.cell;
        let inside = q.x >= 0.0 && q.y >= 0.0 && q.x < self.nx as f64 && q.y < self.ny as f64;
        inside.then(|| q.y as usize * self.nx + q.x as usize)
    }

    /// The cells whose centres lie within `radius` of x, as a range of columns and of rows.
    pub fn cells_near(
        &self,
        x: DVec2,
        radius: f64,
    ) -> Option<(
        std::ops::RangeInclusive<usize>,
        std::ops::RangeInclusive<usize>,
    )> {
        let range = |lo: f64, w: f64, n: usize, c: f64| {
            let a = ((c - radius - lo) / w - 0.5).ceil().max(0.0);
            let b = ((c + radius - lo) / w - 0.5).floor().min(n as f64 - 1.0);
            (b >= a).then_some(a as usize..=b as usize)
        };
        let (o, w) = (self.origin, self.cell);
        Some((
            range(o.x, w.x, self.nx, x.x)?,
            range(o.y, w.y, self.ny, x.y)?,
        ))
    }

    /// The fluid fraction at cell k's centre, gathered from the particles around (a cell at a
    /// time, for the few cells along a cavity's edge).
    pub fn fraction_at<K: Kernel>(
        &self,
        spread: &Spread<K>,
        nb: &super::neighbours::Neighbourhood,
        k: usize,
    ) -> f64 {
        spread.fraction(nb, self.centre(k))
    }
}

impl<K: Kernel> Spread<'_, K> {
    /// The fluid fraction at x, c = Σ_f V_f W / (1 − Σ_w V_w W), gathered from the particles
    /// around: the walls' share of the kernel is taken out of the denominator, so that water
    /// touching a wall reads c ≈ 1, not ≈ 0.5.
    pub fn fraction(&self, nb: &super::neighbours::Neighbourhood, x: DVec2) -> f64 {
        let (f, w) = (self.fluid, self.walls);
        let (mut fluid, mut walls) = (0.0, 0.0);
        nb.for_each_fluid_near(x, |p| {
            let r2 = (x - f.pos[p]).length_squared();
            if r2 < self.support2 {
                fluid += f.mass / f.rho[p] * self.kernel.w(r2.sqrt());
            }
        });
        nb.for_each_wall_near(x, |p| {
            let r2 = (x - w.pos[p]).length_squared();
            if r2 < self.support2 {
                walls += w.mass[p] / self.rho0 * self.kernel.w(r2.sqrt());
            }
        });
        fluid / (1.0 - walls).max(0.2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernel::CubicSpline;

    /// Fluid particles on a square lattice of spacing dx over [-0.1, 1.1]², except where `air`
    /// says: water beyond the mapped square [0, 1]², so that its edges read as water.
    fn lattice(dx: f64, air: impl Fn(DVec2) -> bool) -> Fluid {
        let n = (1.2 / dx).round() as usize;
        let mut fluid = Fluid {
            mass: 1000.0 * dx * dx,
            ..Fluid::default()
        };
        for j in 0..n {
            for i in 0..n {
                let p = DVec2::new((i as f64 + 0.5) * dx - 0.1, (j as f64 + 0.5) * dx - 0.1);
                if !air(p) {
                    fluid.pos.push(p);
                    fluid.rho.push(1000.0);
                }
            }
        }
        fluid
    }

    fn map_of(fluid: &Fluid, dx: f64, opening: Opening) -> AirMap {
        let walls = Walls::default();
        let h = 1.3 * dx;
        let spread = Spread {
            fluid,
            walls: &walls,
            rho0: 1000.0,
            kernel: CubicSpline::new(h, 2),
            support2: 4.0 * h * h,
        };
        AirMap::scan(&spread, [0.0, 1.0, 0.0, 1.0], dx, opening)
    }

    #[test]
    fn a_pocket_in_the_water_is_one_cavity_of_its_area() {
        let dx = 0.02;
        // A square pocket 0.2 m wide at the centre: 100 cells of the particles' spacing.
        let pocket = |p: DVec2| (p - DVec2::splat(0.5)).abs().max_element() < 0.1;
        let map = map_of(&lattice(dx, pocket), dx, Opening::Top);
        assert_eq!(map.cavities, 1);
        // The 0.5 iso-line of the fraction lies half a spacing inside the last particles, where
        // the pocket's edge is: the area comes out at the pocket's within one ring of cells.
        let cells = map.enclosed_cells() as f64;
        assert!((cells - 100.0).abs() <= 40.0, "{cells} cells");
        assert!(map.labels.iter().all(|&l| l != OPEN_AIR));
    }

    #[test]
    fn air_open_to_the_top_is_no_cavity_unless_the_tank_is_closed() {
        let dx = 0.02;
        // Water below y = 0.6, and a slot from the surface down into it.
        let slot = |p: DVec2| p.y > 0.6 || ((p.x - 0.5).abs() < 0.1 && p.y > 0.3);
        let fluid = lattice(dx, slot);
        let open = map_of(&fluid, dx, Opening::Top);
        assert_eq!(open.cavities, 0);
        assert!(open.labels.contains(&OPEN_AIR));
        let closed = map_of(&fluid, dx, Opening::Closed);
        assert_eq!(closed.cavities, 1, "the air of a closed tank is enclosed");
        assert_eq!(
            closed.enclosed_cells(),
            open.labels.iter().filter(|&&l| l == OPEN_AIR).count()
        );
    }

    #[test]
    fn cavities_are_numbered_from_the_bottom_row_up() {
        let dx = 0.02;
        let two = |p: DVec2| {
            (p - DVec2::new(0.3, 0.7)).length() < 0.08 || (p - DVec2::new(0.7, 0.3)).length() < 0.08
        };
        let map = map_of(&lattice(dx, two), dx, Opening::Top);
        assert_eq!(map.cavities, 2);
        let first = map.labels.iter().position(|&l| l == 0).unwrap();
        assert!(map.centre(first).y < 0.5, "cavity 0 is the lower one");
    }
}
