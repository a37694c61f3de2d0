//! Cell-linked list: a uniform grid of cells as wide as the kernel support. Particle sets are kept
//! sorted by cell, so that a cell's particles are contiguous in memory and the three cells of a
//! grid row form one contiguous index range.

use glam::DVec2;

#[derive(Clone, Debug)]
pub struct CellGrid {
    origin: DVec2,
    inv_cell: f64,
    nx: usize,
    ny: usize,
}

impl CellGrid {
    /// A grid covering [lo, hi] with cells at least `cell` wide.
    pub fn new(lo: DVec2, hi: DVec2, cell: f64) -> Self {
        let span = hi - lo;
        let nx = ((span.x / cell).floor() as usize).max(1);
        let ny = ((span.y / cell).floor() as usize).max(1);
        // Widen the cells so that nx·cell spans the box exactly; a cell never shrinks below `cell`.
        let cell = (span.x / nx as f64).max(span.y / ny as f64).max(cell);
        Self {
            origin: lo,
            inv_cell: 1.0 / cell,
            nx,
            ny,
        }
    }

    pub fn cell_count(&self) -> usize {
        self.nx * self.ny
    }

    /// Cell coordinates, clamped into the grid. Clamping keeps neighbours correct (it never moves
    /// two coordinates further apart) and only costs speed for particles outside the box.
    #[inline(always)]
    pub fn coords(&self, p: DVec2) -> (usize, usize) {
        let c = (p - self.origin) * self.inv_cell;
        let cx = (c.x.max(0.0) as usize).min(self.nx - 1);
        let cy = (c.y.max(0.0) as usize).min(self.ny - 1);
        (cx, cy)
    }

    #[inline(always)]
    pub fn cell_of(&self, p: DVec2) -> usize {
        let (cx, cy) = self.coords(p);
        cy * self.nx + cx
    }

    /// Calls `f(range)` for the (up to) three contiguous index ranges of `cells` that hold every
    /// particle within one cell of `p`.
    #[inline(always)]
    pub fn for_each_neighbour_range(
        &self,
        cells: &CellStarts,
        p: DVec2,
        mut f: impl FnMut(std::ops::Range<usize>),
    ) {
        let (cx, cy) = self.coords(p);
        let x0 = cx.saturating_sub(1);
        let x1 = (cx + 1).min(self.nx - 1);
        for row in cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1) {
            let base = row * self.nx;
            let start = cells.start[base + x0] as usize;
            let end = cells.start[base + x1 + 1] as usize;
            if start < end {
                f(start..end);
            }
        }
    }
}

/// `start[c]..start[c + 1]` are the indices of the particles in cell c (a sorted set).
#[derive(Clone, Debug, Default)]
pub struct CellStarts {
    pub start: Vec<u32>,
}

/// Sorts a particle set by cell with a stable counting sort. Reuses its buffers: no allocation
/// once the sizes are reached.
#[derive(Clone, Debug, Default)]
pub struct CellSorter {
    keys: Vec<u32>,
    cursor: Vec<u32>,
    /// order[k] = old index of the particle that goes to position k.
    pub order: Vec<u32>,
}

impl CellSorter {
    /// Bytes its buffers hold (their capacity).
    pub fn heap_bytes(&self) -> usize {
        vec_bytes(&self.keys) + vec_bytes(&self.cursor) + vec_bytes(&self.order)
    }

    /// Fills `cells` and `self.order` for the positions `pos`.
    pub fn sort(&mut self, grid: &CellGrid, pos: &[DVec2], cells: &mut CellStarts) {
        let n_cells = grid.cell_count();
        self.keys.clear();
        self.keys
            .extend(pos.iter().map(|&p| grid.cell_of(p) as u32));
        cells.start.clear();
        cells.start.resize(n_cells + 1, 0);
        for &k in &self.keys {
            cells.start[k as usize + 1] += 1;
        }
        for c in 0..n_cells {
            cells.start[c + 1] += cells.start[c];
        }
        self.order.clear();
        self.order.resize(pos.len(), 0);
        self.cursor.clear();
        self.cursor.extend_from_slice(&cells.start[..n_cells]);
        for (i, &k) in self.keys.iter().enumerate() {
            let slot = &mut self.cursor[k as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
    }
}

/// Bytes a vector holds: its capacity, not its length.
pub fn vec_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// Reorders `data` by `order` (new[k] = old[order[k]]) through a scratch buffer.
pub fn permute<T: Copy>(data: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&i| data[i as usize]));
    std::mem::swap(data, scratch);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pseudo-random points without a dependency: a fixed linear congruential sequence.
    fn points(n: usize) -> Vec<DVec2> {
        let mut s: u64 = 12345;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| DVec2::new(next(), next() * 0.5)).collect()
    }

    #[test]
    fn finds_exactly_the_brute_force_neighbours() {
        let radius = 0.07;
        let mut pos = points(800);
        // A few particles outside the grid box must still find their neighbours.
        pos.push(DVec2::new(1.3, 0.2));
        pos.push(DVec2::new(1.33, 0.21));
        let grid = CellGrid::new(DVec2::ZERO, DVec2::new(1.0, 0.5), radius);
        let mut cells = CellStarts::default();
        let mut sorter = CellSorter::default();
        sorter.sort(&grid, &pos, &mut cells);
        let mut scratch = Vec::new();
        permute(&mut pos, &sorter.order, &mut scratch);
        for (i, &p) in pos.iter().enumerate() {
            let mut found = Vec::new();
            grid.for_each_neighbour_range(&cells, p, |range| {
                found.extend(range.filter(|&j| (pos[j] - p).length() < radius));
            });
            found.sort();
            let brute: Vec<usize> = (0..pos.len())
                .filter(|&j| (pos[j] - p).length() < radius)
                .collect();
            assert_eq!(found, brute, "particle {i}");
        }
    }

    #[test]
    fn sorted_particles_are_grouped_by_cell() {
        let mut pos = points(300);
        let grid = CellGrid::new(DVec2::ZERO, DVec2::new(1.0, 0.5), 0.1);
        let mut cells = CellStarts::default();
        let mut sorter = CellSorter::default();
        sorter.sort(&grid, &pos, &mut cells);
        permute(&mut pos, &sorter.order, &mut Vec::new());
        for c in 0..grid.cell_count() {
            for p in &pos[cells.start[c] as usize..cells.start[c + 1] as usize] {
                assert_eq!(grid.cell_of(*p), c);
            }
        }
    }
}
