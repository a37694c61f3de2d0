//! Neighbour search in two levels (Verlet 1967; the cell-linked list of Hockney & Eastwood).
//!
//! A uniform grid of cells one *list radius* wide (kernel support + a skin), fitted to the fluid,
//! finds candidates. From it every fluid particle keeps a list of its wall particles and of the
//! fluid particles within the list radius that come after it in the cell order (each fluid pair
//! once: the loops add a pair's term to both particles), and every wall particle a list of its
//! fluid neighbours. The lists stay complete while no particle has moved more than half the skin
//! since they were built, so they are rebuilt only every few steps; each rebuild first re-sorts
//! the fluid by cell so that neighbours sit close in memory. The force and density loops then
//! visit ~1.2× the true neighbours instead of the ~3× that a 3×3 block of support-wide cells
//! holds.
//!
//! The fluid's lists are kept per line of cells (rows, or columns where the fluid is wider than
//! tall, so that there are many): a line's pairs reach only into itself and the next line, so the
//! loops run the even lines in parallel, then the odd ones, and no two threads ever add to the
//! same particle ([`NeighbourLists::par_pairs_with`]).
//!
//! The lists go stale when two particles may have closed in by more than the skin, or a particle
//! moved towards a wall by more than the skin. Each particle's displacement since the build is
//! kept (in f32), and their extremes bound both: two particles close in by at most the diameter
//! of the set of displacements, which in a flow moving one way is about the largest one, half the
//! bound 2·max|d| that treats every pair as moving head-on.
//!
//! Every list is in ascending index order and every walk visits cells in a fixed order, so sums
//! do not depend on the thread count, and a run restored from a checkpoint (which keeps the grid
//! and the fluid's cell ranges, see [`NeighbourState`]) adds in the same order as the original.

use super::bodies::Bodies;
use super::memory::vec_bytes;
use super::space::{NarrowVector, Vector};
use glam::DVec2;
use rayon::prelude::*;

/// Most cells a grid has (64 MiB of cell starts): keeps a case with an absurd tank from
/// overflowing the cell index or the memory.
pub const MAX_CELLS: usize = 1 << 24;

/// Uniform grid over a box; cells are at least `cell` wide. Cells are numbered line by line, the
/// lines across the box's longest side (columns of a wide box, rows of a tall one; in space,
/// slabs), so that a set sorted by cell comes in many short lines: the units of parallel work of
/// the fluid's pair loops. Within a line, cells go row by row (in the plane a line is one row).
#[derive(Clone, Debug)]
pub struct CellGrid<V: Vector = DVec2> {
    lo: V,
    hi: V,
    inv_cell: f64,
    /// Cells along each axis of the space.
    n: [usize; 3],
    /// The axes of the line, the row within it and the position along the row; in the plane
    /// the row axis is a third, absent one of one cell.
    axes: [usize; 3],
}

impl<V: Vector> CellGrid<V> {
    /// A grid covering [lo, hi] with cells at least `cell` wide, and at most [`MAX_CELLS`]
    /// cells: for an absurdly large box the cells grow instead (slower, still correct).
    pub fn new(lo: V, hi: V, cell: f64) -> Self {
        let span = hi - lo;
        let fit = |s: f64| {
            let n = (s / cell).floor();
            if n.is_finite() {
                n.clamp(1.0, MAX_CELLS as f64) as usize
            } else {
                1
            }
        };
        let mut n = [1; 3];
        for (a, n) in n.iter_mut().enumerate().take(V::DIM) {
            *n = fit(span[a]);
        }
        while n.iter().product::<usize>() > MAX_CELLS {
            // The axis with most cells (the first of equals) halves.
            let a = (0..V::DIM).fold(0, |m, a| if n[a] > n[m] { a } else { m });
            n[a] = n[a].div_ceil(2);
        }
        // Widen the cells so that n·cell spans the box exactly; a cell never shrinks below `cell`.
        let cell = (0..V::DIM).fold(cell, |c, a| (span[a] / n[a] as f64).max(c));
        // Lines across the axis with most cells (the last of equals: rows of a square box),
        // rows along the other in the plane; in space along the higher of the other two, each
        // row along the lower one.
        let line = (0..V::DIM).fold(0, |m, a| if n[a] >= n[m] { a } else { m });
        let others: Vec<usize> = (0..V::DIM).filter(|&a| a != line).collect();
        let axes = match others[..] {
            [along] => [line, 2, along],
            [along, row] => [line, row, along],
            _ => unreachable!("two or three axes"),
        };
        Self {
            lo,
            hi,
            inv_cell: 1.0 / cell,
            n,
            axes,
        }
    }

    pub fn cell_count(&self) -> usize {
        self.n.iter().product()
    }

    /// How many lines of cells there are, and how many cells each holds.
    pub fn lines(&self) -> (usize, usize) {
        let [line, row, along] = self.axes;
        (self.n[line], self.n[row] * self.n[along])
    }

    /// Rows per line and cells per row.
    #[inline(always)]
    fn rows(&self) -> (usize, usize) {
        (self.n[self.axes[1]], self.n[self.axes[2]])
    }

    /// (line, row, position along the row) of the cell with coordinates `c`.
    #[inline(always)]
    fn line_coords(&self, c: [usize; 3]) -> [usize; 3] {
        self.axes.map(|a| c[a])
    }

    /// The box the grid covers.
    pub fn bounds(&self) -> (V, V) {
        (self.lo, self.hi)
    }

    /// Cell coordinates of `p` (0 on an absent axis), None outside the box (or for a non-finite
    /// point).
    #[inline(always)]
    fn coords(&self, p: V) -> Option<[usize; 3]> {
        let c = (p - self.lo) * self.inv_cell;
        let mut cell = [0; 3];
        for a in 0..V::DIM {
            // NaN (a broken state) is outside too.
            if c[a].is_nan() || c[a] < 0.0 {
                return None;
            }
            cell[a] = c[a] as usize;
            if cell[a] >= self.n[a] {
                return None;
            }
        }
        Some(cell)
    }

    /// Index of the cell holding `p`; `cell_count()` (the "outside" bucket) outside the box.
    #[inline(always)]
    pub fn cell_of(&self, p: V) -> usize {
        let (rows, len) = self.rows();
        self.coords(p).map_or(self.cell_count(), |c| {
            let [line, row, at] = self.line_coords(c);
            (line * rows + row) * len + at
        })
    }

    /// Sorts `points` by cell (stable; points outside the box go to a last, never-visited
    /// bucket): `order` gets the permutation and `starts` the cell ranges, as [`counting_sort`].
    pub fn bin(
        &self,
        points: &[V],
        keys: &mut Vec<u32>,
        starts: &mut Vec<u32>,
        order: &mut Vec<u32>,
    ) {
        points
            .par_iter()
            .map(|&p| self.cell_of(p) as u32)
            .collect_into_vec(keys);
        counting_sort(keys, self.cell_count() + 1, starts, order);
    }

    /// Calls `f(range)` for the (up to) three contiguous ranges (nine in space) of a set sorted
    /// by cell (`starts` from [`counting_sort`]) that hold every member within one cell of `p`.
    /// Nothing for a point outside the box: the box is fitted with a margin so that no member is
    /// within a cell of it.
    #[inline(always)]
    pub fn for_each_neighbour_range(
        &self,
        starts: &[u32],
        p: V,
        f: impl FnMut(std::ops::Range<usize>),
    ) {
        self.for_each_range_within_cells(starts, p, 1, f);
    }

    /// [`CellGrid::for_each_neighbour_range`] for members within `reach` cells of `p`.
    #[inline(always)]
    fn for_each_range_within_cells(
        &self,
        starts: &[u32],
        p: V,
        reach: usize,
        mut f: impl FnMut(std::ops::Range<usize>),
    ) {
        let Some(c) = self.coords(p) else {
            return;
        };
        let [line, row, at] = self.line_coords(c);
        let lines = self.lines().0;
        let (rows, len) = self.rows();
        let a0 = at.saturating_sub(reach);
        let a1 = (at + reach).min(len - 1);
        for line in line.saturating_sub(reach)..=(line + reach).min(lines - 1) {
            for row in row.saturating_sub(reach)..=(row + reach).min(rows - 1) {
                let base = (line * rows + row) * len;
                let start = starts[base + a0] as usize;
                let end = starts[base + a1 + 1] as usize;
                if start < end {
                    f(start..end);
                }
            }
        }
    }
}

/// Stable counting sort of items by bucket: afterwards `starts[b]..starts[b + 1]` are the positions
/// of bucket b's items in `order`, and `order[k]` is the item at position k. Reuses its buffers.
pub fn counting_sort(keys: &[u32], buckets: usize, starts: &mut Vec<u32>, order: &mut Vec<u32>) {
    starts.clear();
    starts.resize(buckets + 1, 0);
    for &k in keys {
        starts[k as usize] += 1;
    }
    // Inclusive prefix sums: starts[b] = end of bucket b. Placing items from the last one down
    // leaves starts[b] at the bucket's beginning and keeps equal keys in their original order.
    let mut sum = 0;
    for s in starts.iter_mut() {
        sum += *s;
        *s = sum;
    }
    order.clear();
    order.resize(keys.len(), 0);
    for (i, &k) in keys.iter().enumerate().rev() {
        let slot = &mut starts[k as usize];
        *slot -= 1;
        order[*slot as usize] = i as u32;
    }
}

/// Reorders `data` by `order` (new[k] = old[order[k]]) through a scratch buffer, in parallel.
/// Copies back rather than swapping, so that each vector keeps its own (exact) capacity.
pub fn permute<T: Copy + Send + Sync>(data: &mut [T], order: &[u32], scratch: &mut Vec<T>) {
    order
        .par_iter()
        .map(|&i| data[i as usize])
        .collect_into_vec(scratch);
    data.copy_from_slice(scratch);
}

/// [`permute`] for two scalar fields at once, through a scratch of pairs (one buffer for all of
/// a re-sort's fields: memory the solver keeps per particle).
pub fn permute_pair<V: Vector>(a: &mut [f64], b: &mut [f64], order: &[u32], scratch: &mut Vec<V>) {
    order
        .par_iter()
        .map(|&i| V::pair(a[i as usize], b[i as usize]))
        .collect_into_vec(scratch);
    for ((a, b), s) in a.iter_mut().zip(b.iter_mut()).zip(scratch.iter()) {
        (*a, *b) = (s[0], s[1]);
    }
}

/// [`permute`] for particle ids, through the same scratch (a u32 is exact in an f64).
pub fn permute_ids<V: Vector>(ids: &mut [u32], order: &[u32], scratch: &mut Vec<V>) {
    order
        .par_iter()
        .map(|&i| V::pair(f64::from(ids[i as usize]), 0.0))
        .collect_into_vec(scratch);
    for (id, s) in ids.iter_mut().zip(scratch.iter()) {
        *id = s[0] as u32;
    }
}

/// Particles per block of [`NeighbourLists`]: the unit of parallel work.
const BLOCK: usize = 128;

/// Which of the pairs within a list's radius it keeps: all of them (a case without plates: the
/// checks compile to nothing), or those no plate separates.
trait Sight: Sync {
    const SEES_ALL: bool;
    /// Whether fluid particles i and j see each other.
    fn fluid_pair(&self, i: usize, j: usize) -> bool;
    /// Whether wall particle w acts on fluid particle f.
    fn wall_pair(&self, w: usize, f: usize) -> bool;
}

struct SeeAll;

impl Sight for SeeAll {
    const SEES_ALL: bool = true;
    fn fluid_pair(&self, _: usize, _: usize) -> bool {
        true
    }
    fn wall_pair(&self, _: usize, _: usize) -> bool {
        true
    }
}

/// Plates hide pairs, judged from the fluid positions `seen`.
struct PastPlates<'a, V: Vector> {
    bodies: &'a Bodies<V>,
    seen: &'a [V],
}

impl<V: Vector> Sight for PastPlates<'_, V> {
    const SEES_ALL: bool = false;
    fn fluid_pair(&self, i: usize, j: usize) -> bool {
        !self.bodies.blocked(self.seen[i], self.seen[j])
    }
    fn wall_pair(&self, w: usize, f: usize) -> bool {
        self.bodies.acts_on(w, self.seen[f])
    }
}

/// Keeps, of `out[start..]`, the entries for which `keep` holds, in order.
fn retain_from(out: &mut Vec<u32>, start: usize, keep: impl Fn(u32) -> bool) {
    let mut kept = start;
    for k in start..out.len() {
        let j = out[k];
        if keep(j) {
            out[kept] = j;
            kept += 1;
        }
    }
    out.truncate(kept);
}

/// For each particle of a set, the indices of its candidate fluid neighbours, then of its wall
/// neighbours. Stored in blocks of consecutive particles, each built and read by one task: for
/// the fluid one block per line of cells, for the walls blocks of [`BLOCK`]. As the fluid is sorted
/// by cell, a block's neighbours span a few thousand indices: they are stored as 16-bit offsets
/// from the block's smallest index (half the memory and memory traffic of plain indices), and as
/// plain indices only in a block where they would not fit.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    blocks: Vec<ListBlock>,
    /// Block b holds the lists of particles `firsts[b]..firsts[b + 1]`.
    firsts: Vec<u32>,
}

#[derive(Clone, Debug, Default)]
struct ListBlock {
    /// Per particle of the block: end of its fluid entries, end of its wall entries.
    ends: Vec<(u32, u32)>,
    fluid_base: u32,
    wall_base: u32,
    /// The entries as offsets from the bases, or (if `wide`) as indices.
    narrow: Vec<u16>,
    wide: Vec<u32>,
    is_wide: bool,
}

/// Longest run of neighbours a loop stages at once (see [`Near::indices`]): a list is ~20-30.
pub const CHUNK: usize = 32;

/// One particle's neighbours in one set.
#[derive(Clone, Copy, Debug)]
pub enum Near<'a> {
    /// base + offset.
    Offsets(usize, &'a [u16]),
    Indices(&'a [u32]),
}

impl Near<'_> {
    /// Calls `f(j, r, |r|²)` with r = x − set[j] for each neighbour j within the support
    /// (|r|² < `support2`), in ascending order: the loop every pair sum starts with. The water's
    /// wall loops in scheme.rs and walls.rs keep it written out: through this helper they gave
    /// the same bits but ran 4.7% slower (L/80 dam break, 1 thread, three interleaved runs).
    #[inline(always)]
    pub fn for_each_within<V: Vector>(
        self,
        x: V,
        set: &[V],
        support2: f64,
        mut f: impl FnMut(usize, V, f64),
    ) {
        self.for_each(|j| {
            let r = x - set[j];
            let r2 = r.length_squared();
            if r2 < support2 {
                f(j, r, r2);
            }
        });
    }

    /// Calls `f(j)` for each neighbour j, in ascending order.
    #[inline(always)]
    pub fn for_each(self, mut f: impl FnMut(usize)) {
        match self {
            Near::Offsets(base, offsets) => {
                for &o in offsets {
                    f(base + o as usize);
                }
            }
            Near::Indices(indices) => {
                for &j in indices {
                    f(j as usize);
                }
            }
        }
    }

    /// Writes the neighbours from position `start` on into `out` (as many as it holds): for
    /// loops that gather a run of neighbours' data first and then compute on it in lockstep.
    /// A plain loop, not a closure, so that it compiles with its caller's target features.
    #[inline(always)]
    pub fn indices(&self, start: usize, out: &mut [usize]) {
        match *self {
            Near::Offsets(base, offsets) => {
                for (o, &d) in out.iter_mut().zip(&offsets[start..]) {
                    *o = base + d as usize;
                }
            }
            Near::Indices(indices) => {
                for (o, &j) in out.iter_mut().zip(&indices[start..]) {
                    *o = j as usize;
                }
            }
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Near::Offsets(_, o) => o.len(),
            Near::Indices(i) => i.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn to_vec(self) -> Vec<u32> {
        let mut v = Vec::with_capacity(self.len());
        self.for_each(|j| v.push(j as u32));
        v
    }
}

thread_local! {
    /// Where a block's lists are collected before they are packed; one per worker thread.
    static COLLECT: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Empties `v` and makes room for `len` items, growing (with a little slack) only when needed,
/// so that a vector holds about what its largest use needs and rebuilds do not allocate.
fn clear_for<T>(v: &mut Vec<T>, len: usize) {
    v.clear();
    if v.capacity() < len {
        v.reserve_exact(len + len / 16);
    }
}

impl ListBlock {
    /// Fluid and wall entries of all its lists.
    fn entries(&self) -> usize {
        self.narrow.len() + self.wide.len()
    }

    fn pack(&mut self, items: &[u32]) {
        // Each list is ascending: its first and last entries are its extremes.
        let (mut fluid, mut walls) = ((u32::MAX, 0), (u32::MAX, 0));
        let mut begin = 0;
        for &(fluid_end, end) in &self.ends {
            for (part, list) in [
                (&mut fluid, &items[begin..fluid_end as usize]),
                (&mut walls, &items[fluid_end as usize..end as usize]),
            ] {
                if let (Some(&first), Some(&last)) = (list.first(), list.last()) {
                    *part = (part.0.min(first), part.1.max(last));
                }
            }
            begin = end as usize;
        }
        let span = |(lo, hi): (u32, u32)| hi.saturating_sub(lo);
        self.fluid_base = fluid.0.min(fluid.1);
        self.wall_base = walls.0.min(walls.1);
        self.is_wide = span(fluid) > u16::MAX as u32 || span(walls) > u16::MAX as u32;
        if self.is_wide {
            self.narrow.clear();
            clear_for(&mut self.wide, items.len());
            self.wide.extend_from_slice(items);
            return;
        }
        self.wide.clear();
        clear_for(&mut self.narrow, items.len());
        let mut begin = 0;
        for &(fluid_end, end) in &self.ends {
            let (fluid_end, end) = (fluid_end as usize, end as usize);
            let (fb, wb) = (self.fluid_base, self.wall_base);
            self.narrow
                .extend(items[begin..fluid_end].iter().map(|&j| (j - fb) as u16));
            self.narrow
                .extend(items[fluid_end..end].iter().map(|&w| (w - wb) as u16));
            begin = end;
        }
    }

    /// Each particle's (fluid, wall) lists, in order.
    #[inline(always)]
    fn iter(&self) -> impl Iterator<Item = (Near<'_>, Near<'_>)> {
        (0..self.ends.len()).map(|k| self.particle(k))
    }

    /// The k-th particle's (fluid, wall) lists. By index rather than by a chained iterator, which
    /// LLVM left out of line in the force and density passes: a call per particle.
    #[inline(always)]
    fn particle(&self, k: usize) -> (Near<'_>, Near<'_>) {
        let begin = if k == 0 {
            0
        } else {
            self.ends[k - 1].1 as usize
        };
        let (fluid_end, end) = self.ends[k];
        self.lists(begin, fluid_end as usize, end as usize)
    }

    #[inline(always)]
    fn lists(&self, begin: usize, fluid_end: usize, end: usize) -> (Near<'_>, Near<'_>) {
        if self.is_wide {
            (
                Near::Indices(&self.wide[begin..fluid_end]),
                Near::Indices(&self.wide[fluid_end..end]),
            )
        } else {
            (
                Near::Offsets(self.fluid_base as usize, &self.narrow[begin..fluid_end]),
                Near::Offsets(self.wall_base as usize, &self.narrow[fluid_end..end]),
            )
        }
    }
}

impl NeighbourLists {
    /// Rebuilds the lists of the particles `firsts[0]..firsts[last]`, block b holding those from
    /// `firsts[b]` to `firsts[b + 1]`: `fluid(state, b, i, out)` and `walls(i, out)` push particle
    /// i's candidates in ascending order; `state` starts from its default at each block, for a
    /// walk that carries something from one particle of the block to the next.
    pub fn build<S: Default>(
        &mut self,
        firsts: &[u32],
        fluid: impl Fn(&mut S, usize, usize, &mut Vec<u32>) + Sync,
        walls: impl Fn(usize, &mut Vec<u32>) + Sync,
    ) {
        self.firsts.clear();
        self.firsts.extend_from_slice(firsts);
        let blocks = firsts.len().saturating_sub(1);
        self.blocks.resize_with(blocks, Default::default);
        self.blocks.truncate(blocks);
        self.blocks
            .par_iter_mut()
            .zip(firsts.par_windows(2))
            .enumerate()
            .for_each(|(b, (block, range))| {
                COLLECT.with_borrow_mut(|items| {
                    items.clear();
                    block.ends.clear();
                    let mut state = S::default();
                    for i in range[0] as usize..range[1] as usize {
                        fluid(&mut state, b, i, items);
                        let fluid_end = items.len() as u32;
                        walls(i, items);
                        block.ends.push((fluid_end, items.len() as u32));
                    }
                    block.pack(items);
                })
            });
    }

    /// Particle i's two lists, for a loop over another set that needs them by index.
    pub fn of(&self, i: usize) -> (Near<'_>, Near<'_>) {
        let b = self.firsts.partition_point(|&f| f as usize <= i) - 1;
        let block = &self.blocks[b];
        let k = i - self.firsts[b] as usize;
        let begin = if k == 0 {
            0
        } else {
            block.ends[k - 1].1 as usize
        };
        let (fluid_end, end) = block.ends[k];
        block.lists(begin, fluid_end as usize, end as usize)
    }

    /// Block boundaries of `n` particles in blocks of [`BLOCK`].
    pub fn uniform_blocks(n: usize, firsts: &mut Vec<u32>) {
        firsts.clear();
        firsts.extend((0..n.div_ceil(BLOCK)).map(|b| (b * BLOCK) as u32));
        firsts.push(n as u32);
    }

    /// out[i] = f(i, fluid neighbours of i, wall neighbours of i), in parallel over blocks.
    pub fn par_map<T: Send>(
        &self,
        out: &mut [T],
        f: impl Fn(usize, Near<'_>, Near<'_>) -> T + Sync,
    ) {
        self.par_map_with::<T, ()>(out, |_, i, near_fluid, near_walls| {
            f(i, near_fluid, near_walls)
        });
    }

    /// [`NeighbourLists::par_map`] with a scratch value made once per block and handed to every
    /// call of the block, for loops that stage data in local buffers.
    pub fn par_map_with<T: Send, S: Default>(
        &self,
        out: &mut [T],
        f: impl Fn(&mut S, usize, Near<'_>, Near<'_>) -> T + Sync,
    ) {
        self.blocks
            .par_iter()
            .zip(self.split(out))
            .enumerate()
            .for_each(|(b, (block, out))| {
                let mut scratch = S::default();
                let first = self.firsts[b] as usize;
                for (k, (o, (near_fluid, near_walls))) in
                    out.iter_mut().zip(block.iter()).enumerate()
                {
                    *o = f(&mut scratch, first + k, near_fluid, near_walls);
                }
            });
    }

    /// For lists that hold each fluid pair once, in the list of its lower index, and whose blocks
    /// reach only into themselves and the next block (the fluid's lines of cells): calls
    /// `f(scratch, block, sums)` once per block, where `sums` is the block's part of `out`
    /// followed by the next block's (one slice, so that adding to a neighbour needs no test of
    /// which part it lies in), first for the even blocks (after setting `sums` to `init`), then
    /// for the odd ones. No two tasks of a phase write the same particle, and each particle's
    /// terms arrive in an order fixed by the lists alone: the sums do not depend on the number of
    /// threads.
    pub fn par_pairs_with<T: Send + Sync + Copy, S: Default>(
        &self,
        out: &mut [T],
        init: T,
        f: impl Fn(&mut S, BlockLists<'_>, &mut [T]) + Sync,
    ) {
        let run = |(b, sums): (usize, &mut [T]), fresh: bool| {
            if fresh {
                sums.fill(init);
            }
            let lists = BlockLists {
                block: &self.blocks[b],
                first: self.firsts[b] as usize,
            };
            f(&mut S::default(), lists, sums);
        };
        let shares = rayon::current_num_threads();
        for (from, fresh) in [(0, true), (1, false)] {
            self.shares(self.windows(out, from), shares)
                .into_par_iter()
                .for_each(|share| share.into_iter().for_each(|w| run(w, fresh)));
        }
    }

    /// `windows` cut into `n` (≥ 1) runs of consecutive windows with about the same number of
    /// list entries each: one per thread, so that every pass hands each thread the same particles
    /// rather than whichever blocks it happens to steal, and the pool schedules `n` tasks.
    fn shares<'a, T>(
        &self,
        windows: Vec<(usize, &'a mut [T])>,
        n: usize,
    ) -> Vec<Vec<(usize, &'a mut [T])>> {
        let work = |b: usize| self.blocks[b].entries() + self.blocks[b].ends.len();
        let total: usize = windows.iter().map(|&(b, _)| work(b)).sum();
        let mut shares: Vec<Vec<_>> = (0..n).map(|_| Vec::new()).collect();
        let mut done = 0;
        for w in windows {
            // The share whose slice of the total work this window's middle falls in.
            let middle = done + work(w.0) / 2;
            done += work(w.0);
            let k = (middle * shares.len() / total.max(1)).min(shares.len() - 1);
            shares[k].push(w);
        }
        shares
    }

    /// `out` cut into windows of two consecutive blocks' parts, (b, b + 1) for b = `from`,
    /// `from` + 2, ... (the last window may hold one block).
    fn windows<'a, T>(&self, out: &'a mut [T], from: usize) -> Vec<(usize, &'a mut [T])> {
        let n = self.blocks.len();
        let mut windows = Vec::with_capacity(n / 2 + 1);
        if from >= n {
            return windows;
        }
        let (_, mut rest) = out.split_at_mut(self.firsts[from] as usize);
        for b in (from..n).step_by(2) {
            let len = (self.firsts[(b + 2).min(n)] - self.firsts[b]) as usize;
            let (window, tail) = std::mem::take(&mut rest).split_at_mut(len);
            windows.push((b, window));
            rest = tail;
        }
        windows
    }

    /// `out` cut into the blocks' parts.
    fn split<'a, T>(&self, mut out: &'a mut [T]) -> Vec<&'a mut [T]> {
        debug_assert_eq!(
            out.len(),
            self.firsts.last().map_or(0, |&n| n as usize),
            "one output per particle"
        );
        let mut parts = Vec::with_capacity(self.blocks.len());
        for range in self.firsts.windows(2) {
            let (part, rest) =
                std::mem::take(&mut out).split_at_mut((range[1] - range[0]) as usize);
            parts.push(part);
            out = rest;
        }
        parts
    }

    /// Blocks whose neighbours span too many indices for 16-bit offsets.
    pub fn wide_blocks(&self) -> usize {
        self.blocks.iter().filter(|b| b.is_wide).count()
    }

    pub fn heap_bytes(&self) -> usize {
        vec_bytes(&self.blocks)
            + vec_bytes(&self.firsts)
            + self
                .blocks
                .iter()
                .map(|b| vec_bytes(&b.ends) + vec_bytes(&b.narrow) + vec_bytes(&b.wide))
                .sum::<usize>()
    }
}

/// One block of [`NeighbourLists`], as [`NeighbourLists::par_pairs_with`] hands it out.
#[derive(Clone, Copy)]
pub struct BlockLists<'a> {
    block: &'a ListBlock,
    /// Index of the block's first particle.
    pub first: usize,
}

impl<'a> BlockLists<'a> {
    /// (i, fluid neighbours of i, wall neighbours of i) for each particle of the block, in order.
    pub fn iter(self) -> impl Iterator<Item = (usize, Near<'a>, Near<'a>)> {
        (0..self.particles()).map(move |k| self.particle(k))
    }

    /// Particles in the block.
    #[inline(always)]
    pub fn particles(self) -> usize {
        self.block.ends.len()
    }

    /// (i, fluid neighbours of i, wall neighbours of i) for the block's k-th particle.
    #[inline(always)]
    pub fn particle(self, k: usize) -> (usize, Near<'a>, Near<'a>) {
        let (f, w) = self.block.particle(k);
        (self.first + k, f, w)
    }
}

/// The extremes of the fluid's displacements since the lists were built: the longest, and the
/// box that holds them all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent<N: NarrowVector = glam::Vec2> {
    pub longest2: f32,
    pub lo: N,
    pub hi: N,
}

impl<N: NarrowVector> Extent<N> {
    /// Of no displacement: the identity of [`Extent::merge`].
    pub const EMPTY: Self = Self {
        longest2: 0.0,
        lo: N::INFINITY,
        hi: N::NEG_INFINITY,
    };

    #[inline(always)]
    pub fn of(d: N) -> Self {
        Self {
            longest2: d.length_squared(),
            lo: d,
            hi: d,
        }
    }

    /// Both extents together; a NaN displacement (a broken state) carries through.
    #[inline(always)]
    pub fn merge(a: Self, b: Self) -> Self {
        let longest2 = if b.longest2 > a.longest2 || b.longest2.is_nan() {
            b.longest2
        } else {
            a.longest2
        };
        Self {
            longest2,
            lo: a.lo.min(b.lo),
            hi: a.hi.max(b.hi),
        }
    }
}

/// What a checkpoint keeps of the neighbour search so that a resumed run adds up its sums in the
/// same order: the grid, the fluid's cell ranges (from the positions of the last rebuild) and how
/// far each particle has moved since.
#[derive(Clone, Debug, PartialEq)]
pub struct NeighbourState<V: Vector = DVec2> {
    pub grid_lo: V,
    pub grid_hi: V,
    pub fluid_cells: Vec<u32>,
    pub displacement: Vec<V::Narrow>,
    /// Rebuilds so far, so that a resumed run reports the whole run's.
    pub rebuilds: u64,
    /// When the lists were last built: where moving walls stood then follows from it.
    pub built_at: f64,
}

/// [`NeighbourState`] borrowed, for writing a checkpoint without a copy.
#[derive(Clone, Copy, Debug)]
pub struct NeighbourView<'a, V: Vector = DVec2> {
    pub grid_lo: V,
    pub grid_hi: V,
    pub fluid_cells: &'a [u32],
    pub displacement: &'a [V::Narrow],
    pub rebuilds: u64,
    pub built_at: f64,
}

impl<V: Vector> NeighbourView<'_, V> {
    /// An owned copy.
    pub fn to_state(&self) -> NeighbourState<V> {
        NeighbourState {
            grid_lo: self.grid_lo,
            grid_hi: self.grid_hi,
            fluid_cells: self.fluid_cells.to_vec(),
            displacement: self.displacement.to_vec(),
            rebuilds: self.rebuilds,
            built_at: self.built_at,
        }
    }
}

impl<V: Vector> NeighbourState<V> {
    pub fn view(&self) -> NeighbourView<'_, V> {
        NeighbourView {
            grid_lo: self.grid_lo,
            grid_hi: self.grid_hi,
            fluid_cells: &self.fluid_cells,
            displacement: &self.displacement,
            rebuilds: self.rebuilds,
            built_at: self.built_at,
        }
    }
}

/// The grid, the cell ranges of fluid and walls, and the neighbour lists.
#[derive(Clone, Debug)]
pub struct Neighbourhood<V: Vector = DVec2> {
    /// Kernel support 2h: the largest distance at which particles interact.
    support: f64,
    /// Extra list radius: how far particles may close in before the lists are rebuilt.
    skin: f64,
    pub grid: CellGrid<V>,
    /// Cell ranges of the fluid, which is sorted by cell at each rebuild.
    fluid_cells: Vec<u32>,
    /// Walls inside the grid, by cell: `wall_order[wall_cells[c]..wall_cells[c + 1]]`.
    wall_cells: Vec<u32>,
    wall_order: Vec<u32>,
    /// Per fluid particle: fluid and wall particles within the list radius.
    pub fluid_lists: NeighbourLists,
    /// Per wall particle: fluid particles within the list radius.
    pub wall_lists: NeighbourLists,
    /// Per fluid particle, how far it has moved since the last sort (f32: a bound needs no more).
    displacement: Vec<V::Narrow>,
    /// Extremes of `displacement`, as last measured.
    extent: Extent<V::Narrow>,
    /// Extremes of the moving walls' displacements since the last build (empty if none moves).
    wall_extent: Extent<V::Narrow>,
    /// The time of the last build (what the moving walls' displacements are measured from).
    pub built_at: f64,
    rebuilds: u64,
    keys: Vec<u32>,
    /// order[k] = old index of the fluid particle that the last sort moved to position k.
    order: Vec<u32>,
}

impl<V: Vector> Neighbourhood<V> {
    /// An empty neighbourhood; call [`Neighbourhood::sort`] and [`Neighbourhood::build_lists`].
    pub fn new(support: f64, skin: f64) -> Self {
        Self {
            support,
            skin,
            grid: CellGrid::new(V::ZERO, V::ONE, 1.0),
            fluid_cells: Vec::new(),
            wall_cells: Vec::new(),
            wall_order: Vec::new(),
            fluid_lists: NeighbourLists::default(),
            wall_lists: NeighbourLists::default(),
            displacement: Vec::new(),
            extent: Extent::EMPTY,
            wall_extent: Extent::EMPTY,
            built_at: 0.0,
            rebuilds: 0,
            keys: Vec::new(),
            order: Vec::new(),
        }
    }

    /// Support plus skin: the width of a cell and the radius of the lists.
    pub fn list_radius(&self) -> f64 {
        self.support + self.skin
    }

    /// Each fluid particle's displacement since the lists were built: the integrator adds every
    /// move to it, then reports their [`Extent`] with [`Neighbourhood::moved`].
    pub fn displacements_mut(&mut self) -> &mut [V::Narrow] {
        &mut self.displacement
    }

    /// Records the extremes of the displacements after a move.
    pub fn moved(&mut self, extent: Extent<V::Narrow>) {
        self.extent = extent;
    }

    /// Records the extremes of the moving walls' displacements since the last build: a wall
    /// and a fluid particle close in by at most the diameter of all displacements together.
    pub fn walls_moved(&mut self, extent: Extent<V::Narrow>) {
        self.wall_extent = extent;
    }

    /// Whether the lists may miss a pair within the support: two particles may have closed in, or
    /// a particle moved towards a wall, by more than the skin since they were built.
    pub fn is_stale(&self) -> bool {
        // A margin far above the rounding of the f32 sums (~1e-7 of the skin per move).
        let limit = self.skin * (1.0 - 1e-4);
        let e = Extent::merge(self.extent, self.wall_extent);
        let longest = f64::from(e.longest2).sqrt();
        // |d_i − d_j| ≤ the diagonal of the box of displacements, for every pair.
        let diameter = f64::from((e.hi - e.lo).length());
        // Written so that NaN (a broken state) reads as stale.
        !(longest <= limit && diameter <= limit)
    }

    /// The farthest any particle has moved since the lists were built [m] (NaN-safe: a broken
    /// state reads as infinitely far).
    pub fn longest_move(&self) -> f64 {
        let d = f64::from(self.extent.longest2).sqrt();
        if d.is_nan() { f64::INFINITY } else { d }
    }

    /// The lists' skin: how far particles may close in before they are rebuilt [m].
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Lists built so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Fits the grid to the fluid (with a margin of two cells, so that every wall within a cell
    /// of any point near the fluid is in the grid) and sorts the fluid by cell. Returns the
    /// permutation the caller applies to every fluid array before [`Neighbourhood::build_lists`].
    pub fn sort(&mut self, pos: &[V]) -> &[u32] {
        let (lo, hi) = pos
            .par_iter()
            .fold(
                || (V::INFINITY, V::NEG_INFINITY),
                |(lo, hi), &p| (lo.min(p), hi.max(p)),
            )
            .reduce(
                || (V::INFINITY, V::NEG_INFINITY),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        let margin = V::splat(2.0 * self.list_radius());
        let (lo, hi) = if lo.is_finite() && hi.is_finite() {
            (lo - margin, hi + margin)
        } else {
            (V::ZERO, margin)
        };
        self.grid = CellGrid::new(lo, hi, self.list_radius());
        self.grid
            .bin(pos, &mut self.keys, &mut self.fluid_cells, &mut self.order);
        self.displacement.clear();
        self.displacement.resize(pos.len(), V::Narrow::ZERO);
        self.extent = Extent::of(V::Narrow::ZERO);
        self.wall_extent = Extent::EMPTY;
        &self.order
    }

    /// Bins the walls into the grid and rebuilds the lists for the fluid positions (sorted by
    /// [`Neighbourhood::sort`], or as restored by [`Neighbourhood::restore`]). With `plates`,
    /// pairs that a thin plate separates are left out (see [`Bodies::blocked`]).
    pub fn build_lists(&mut self, fluid: &[V], walls: &[V], plates: Option<&Bodies<V>>) {
        self.build(
            fluid,
            walls,
            plates.map(|b| (b, fluid)),
            1,
            self.list_radius(),
        );
    }

    /// Lists of the particles within `radius`, from the candidates within `reach` cells. With
    /// `plates`, which pairs a plate separates is judged from the fluid positions given with
    /// them (those of the last sort, for a restored run).
    fn build(
        &mut self,
        fluid: &[V],
        walls: &[V],
        plates: Option<(&Bodies<V>, &[V])>,
        reach: usize,
        radius: f64,
    ) {
        match plates {
            None => self.build_seeing(fluid, walls, SeeAll, reach, radius),
            Some((bodies, seen)) => {
                self.build_seeing(fluid, walls, PastPlates { bodies, seen }, reach, radius)
            }
        }
    }

    fn build_seeing<S: Sight>(
        &mut self,
        fluid: &[V],
        walls: &[V],
        sight: S,
        reach: usize,
        radius: f64,
    ) {
        self.grid.bin(
            walls,
            &mut self.keys,
            &mut self.wall_cells,
            &mut self.wall_order,
        );
        let r2 = radius * radius;
        let mut fluid_lists = std::mem::take(&mut self.fluid_lists);
        let mut wall_lists = std::mem::take(&mut self.wall_lists);
        // The sort's key buffer, free until the next sort, holds the blocks' boundaries.
        let mut firsts = std::mem::take(&mut self.keys);
        let this = &*self;
        let (lines, len) = this.grid.lines();
        let (rows, row_len) = this.grid.rows();
        let cells = &this.fluid_cells;
        // A contiguous range of the fluid: test its distances to x in lockstep (contiguous
        // loads, vectorised), then keep the near ones without a branch (about a third are not
        // near, unpredictably): write each, advance if near.
        let near_in = |x: V, range: std::ops::Range<usize>, out: &mut Vec<u32>| {
            let mut start = range.start;
            while start < range.end {
                let n = (range.end - start).min(CHUNK);
                let mut near = [false; CHUNK];
                for (near, p) in near.iter_mut().zip(&fluid[start..start + n]) {
                    *near = (x - *p).length_squared() < r2;
                }
                let len = out.len();
                out.resize(len + n, 0);
                let mut kept = len;
                for (k, &near) in near[..n].iter().enumerate() {
                    let j = start + k;
                    out[kept] = j as u32;
                    kept += usize::from(near);
                }
                out.truncate(kept);
                start += n;
            }
        };
        // The fluid's blocks are its lines of cells (and last, the particles outside the grid,
        // which have no neighbours). Each pair is listed once, by its lower index: particle i
        // of the cell at position a of line l lists the later particles of cells a - 1..=a + 1
        // of lines l and l + 1 (in space: of its row and the next in line l, of the three rows
        // around it in line l + 1), all of which come after it in the cell order. The cells are
        // those the sort put the particles in (for a restored run, those of the last rebuild,
        // with `radius` grown to cover the moves since), so a block only reaches into itself
        // and the next.
        firsts.clear();
        firsts.extend((0..=lines).map(|line| cells[line * len]));
        firsts.push(fluid.len() as u32);
        fluid_lists.build(
            &firsts,
            |at: &mut usize, line, i, out| {
                if line >= lines {
                    return;
                }
                // i's cell: the block's particles come in cell order, so the walk along the line
                // only moves forward (a binary search per particle took a quarter of this loop).
                let line_cells = &cells[line * len..=(line + 1) * len];
                while line_cells[*at + 1] as usize <= i {
                    *at += 1;
                }
                let (row, along) = (*at / row_len, *at % row_len);
                let (a0, a1) = (along.saturating_sub(1), (along + 1).min(row_len - 1));
                let start = out.len();
                let row_cells = &line_cells[row * row_len..];
                near_in(fluid[i], i + 1..row_cells[a1 + 1] as usize, out);
                // In space, the next row of the line too (in the plane a line is one row).
                if row + 1 < rows {
                    let next = &row_cells[row_len..];
                    near_in(fluid[i], next[a0] as usize..next[a1 + 1] as usize, out);
                }
                if line + 1 < lines {
                    let next = &cells[(line + 1) * len..];
                    for row in row.saturating_sub(1)..=(row + 1).min(rows - 1) {
                        let next = &next[row * row_len..];
                        near_in(fluid[i], next[a0] as usize..next[a1 + 1] as usize, out);
                    }
                }
                if !S::SEES_ALL {
                    retain_from(out, start, |j| sight.fluid_pair(i, j as usize));
                }
            },
            |i, out| {
                let x = fluid[i];
                let start = out.len();
                this.grid
                    .for_each_range_within_cells(&this.wall_cells, x, reach, |range| {
                        for &w in &this.wall_order[range] {
                            if (x - walls[w as usize]).length_squared() < r2 {
                                out.push(w);
                            }
                        }
                    });
                // Cells come in line order, walls in set-up order within them: make the order
                // the ascending one that the fluid lists have.
                out[start..].sort_unstable();
                if !S::SEES_ALL {
                    retain_from(out, start, |w| sight.wall_pair(w as usize, i));
                }
            },
        );
        NeighbourLists::uniform_blocks(walls.len(), &mut firsts);
        wall_lists.build(
            &firsts,
            |_: &mut (), _, w, out| {
                let start = out.len();
                let x = walls[w];
                this.grid
                    .for_each_range_within_cells(cells, x, reach, |range| near_in(x, range, out));
                if !S::SEES_ALL {
                    retain_from(out, start, |f| sight.wall_pair(w, f as usize));
                }
            },
            |_, _| {},
        );
        self.fluid_lists = fluid_lists;
        self.wall_lists = wall_lists;
        self.keys = firsts;
        self.rebuilds += 1;
    }

    /// Calls `f(j)` for every fluid particle within one cell of `p` (a superset of those within
    /// the support, valid between rebuilds).
    #[inline]
    pub fn for_each_fluid_near(&self, p: V, mut f: impl FnMut(usize)) {
        self.grid
            .for_each_neighbour_range(&self.fluid_cells, p, |range| range.for_each(&mut f));
    }

    /// Calls `f(w)` for every wall particle within one cell of `p`.
    #[inline]
    pub fn for_each_wall_near(&self, p: V, mut f: impl FnMut(usize)) {
        self.grid
            .for_each_neighbour_range(&self.wall_cells, p, |range| {
                for &w in &self.wall_order[range] {
                    f(w as usize);
                }
            });
    }

    pub fn view(&self) -> NeighbourView<'_, V> {
        let (grid_lo, grid_hi) = self.grid.bounds();
        NeighbourView {
            grid_lo,
            grid_hi,
            fluid_cells: &self.fluid_cells,
            displacement: &self.displacement,
            rebuilds: self.rebuilds,
            built_at: self.built_at,
        }
    }

    pub fn save(&self) -> NeighbourState<V> {
        self.view().to_state()
    }

    /// Takes up a saved grid, cell ranges and displacements for fluid arrays in the order they
    /// were saved in, then rebuilds the lists from the current positions (with `plates` placed
    /// where they stood at the last build, and `walls` too). Until the next rebuild
    /// a pair can close in by the skin from the build and the particles have moved up to the skin
    /// since, so the lists take every pair within the list radius plus the skin (fluid pairs from
    /// the cells the saved ranges put the particles in, walls from two cells around): the saved
    /// run's lists hold the same pairs within the support, in the same order and the same lines,
    /// and the extra ones beyond it add exact zeros, so the sums come out the same.
    pub fn restore(
        &mut self,
        s: NeighbourState<V>,
        fluid: &[V],
        walls: &[V],
        plates: Option<&Bodies<V>>,
    ) -> Result<(), String> {
        let grid = CellGrid::new(s.grid_lo, s.grid_hi, self.list_radius());
        let consistent = s.fluid_cells.len() == grid.cell_count() + 2
            && s.fluid_cells.last() == Some(&(fluid.len() as u32))
            && s.fluid_cells.windows(2).all(|w| w[0] <= w[1])
            && s.displacement.len() == fluid.len()
            && s.displacement.iter().all(|d| d.is_finite());
        if !consistent {
            return Err("the checkpoint's neighbour grid does not match its particles".into());
        }
        self.grid = grid;
        self.fluid_cells = s.fluid_cells;
        self.extent = s
            .displacement
            .iter()
            .fold(Extent::EMPTY, |e, &d| Extent::merge(e, Extent::of(d)));
        self.displacement = s.displacement;
        // Plates separate the pairs they separated at the last build: judge them from where
        // the fluid was then.
        let at_build: Vec<V> = match plates {
            Some(_) => fluid
                .iter()
                .zip(&self.displacement)
                .map(|(p, d)| *p - V::from_narrow(*d))
                .collect(),
            None => Vec::new(),
        };
        self.build(
            fluid,
            walls,
            plates.map(|b| (b, &at_build[..])),
            2,
            self.list_radius() + self.skin,
        );
        self.rebuilds = s.rebuilds;
        self.built_at = s.built_at;
        Ok(())
    }

    pub fn heap_bytes(&self) -> usize {
        vec_bytes(&self.displacement)
            + vec_bytes(&self.fluid_cells)
            + vec_bytes(&self.wall_cells)
            + vec_bytes(&self.wall_order)
            + self.fluid_lists.heap_bytes()
            + self.wall_lists.heap_bytes()
            + vec_bytes(&self.keys)
            + vec_bytes(&self.order)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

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

    fn brute(pos: &[DVec2], p: DVec2, radius: f64, skip: usize) -> Vec<u32> {
        (0..pos.len())
            .filter(|&j| j != skip && (pos[j] - p).length() < radius)
            .map(|j| j as u32)
            .collect()
    }

    /// A neighbourhood over `fluid` (sorted in place) and `walls`, with lists built.
    fn built(support: f64, skin: f64, fluid: &mut [DVec2], walls: &[DVec2]) -> Neighbourhood {
        let mut nb = Neighbourhood::new(support, skin);
        let order = nb.sort(fluid).to_vec();
        permute(fluid, &order, &mut Vec::new());
        nb.build_lists(fluid, walls, None);
        nb
    }

    #[test]
    fn lists_hold_exactly_the_brute_force_neighbours_in_ascending_order() {
        let walls: Vec<DVec2> = (0..200)
            .map(|k| DVec2::new(k as f64 * 0.005, -0.01))
            .collect();
        check_lists(points(800), &walls, 0.06);
    }

    /// The same in space, in a box several cells long, wide and high, so that lines hold rows.
    #[test]
    fn lists_in_space_hold_exactly_the_brute_force_neighbours() {
        let plane = points(3000);
        let fluid: Vec<DVec3> = plane
            .iter()
            .zip(plane.iter().rev())
            .map(|(a, b)| DVec3::new(a.x, 0.6 * b.x, a.y))
            .collect();
        let walls: Vec<DVec3> = (0..400)
            .map(|k| DVec3::new((k % 20) as f64 * 0.05, (k / 20) as f64 * 0.03, -0.01))
            .collect();
        check_lists(fluid, &walls, 0.1);
    }

    fn check_lists<V: Vector>(mut fluid: Vec<V>, walls: &[V], support: f64) {
        let brute = |pos: &[V], p: V, radius: f64, skip: usize| -> Vec<u32> {
            (0..pos.len())
                .filter(|&j| j != skip && (pos[j] - p).length() < radius)
                .map(|j| j as u32)
                .collect()
        };
        let skin = 0.01;
        let mut nb = Neighbourhood::new(support, skin);
        let order = nb.sort(&fluid).to_vec();
        permute(&mut fluid, &order, &mut Vec::new());
        nb.build_lists(&fluid, walls, None);
        let (lines, len) = nb.grid.lines();
        assert!(lines > 3 && len > 3, "{lines} lines of {len} cells");
        let radius = support + skin;
        let mut out = vec![(Vec::new(), Vec::new()); fluid.len()];
        nb.fluid_lists
            .par_map(&mut out, |_, f, w| (f.to_vec(), w.to_vec()));
        assert_eq!(nb.fluid_lists.wide_blocks(), 0);
        // A line's pairs reach only into the next line: what lets the pair loops run the even
        // lines, then the odd ones, in parallel.
        let firsts = &nb.fluid_lists.firsts;
        for b in 0..firsts.len() - 1 {
            let end = firsts[(b + 2).min(firsts.len() - 1)];
            for i in firsts[b]..firsts[b + 1] {
                assert!(
                    out[i as usize].0.iter().all(|&j| j < end),
                    "{i} in line {b}"
                );
            }
        }
        for (i, (f, w)) in out.iter().enumerate() {
            // Each fluid pair once, in the list of its lower index.
            let later: Vec<u32> = brute(&fluid, fluid[i], radius, i)
                .into_iter()
                .filter(|&j| j as usize > i)
                .collect();
            assert_eq!(*f, later, "fluid of {i}");
            assert_eq!(
                *w,
                brute(walls, fluid[i], radius, usize::MAX),
                "walls of {i}"
            );
        }
        let mut out = vec![Vec::new(); walls.len()];
        nb.wall_lists.par_map(&mut out, |_, f, _| f.to_vec());
        for (w, f) in out.iter().enumerate() {
            assert_eq!(*f, brute(&fluid, walls[w], radius, usize::MAX), "wall {w}");
        }
    }

    #[test]
    fn the_skin_keeps_lists_complete_until_they_are_stale() {
        let (support, skin) = (0.05, 0.01);
        let mut fluid = points(600);
        let walls: Vec<DVec2> = (0..200)
            .map(|k| DVec2::new(k as f64 * 0.005, -0.01))
            .collect();
        let nb0 = built(support, skin, &mut fluid, &walls);
        // Every pair and every particle-wall pair within the support after the move is listed.
        let complete = |nb: &Neighbourhood, moved: &[DVec2]| {
            let mut out = vec![(Vec::new(), Vec::new()); moved.len()];
            nb.fluid_lists
                .par_map(&mut out, |_, f, w| (f.to_vec(), w.to_vec()));
            for (i, (fl, wl)) in out.iter().enumerate() {
                for j in brute(moved, moved[i], support, i) {
                    let listed = if j as usize > i {
                        fl.contains(&j)
                    } else {
                        out[j as usize].0.contains(&(i as u32))
                    };
                    assert!(listed, "pair {i}-{j} lost");
                }
                for w in brute(&walls, moved[i], support, usize::MAX) {
                    assert!(wl.contains(&w), "wall pair {i}-{w} lost");
                }
            }
        };
        // Head-on: half the particles move right and half left, closing pairs in by just under
        // the skin (twice what each moved).
        let mut nb = nb0.clone();
        let moved = shift(&mut nb, &fluid, |i| {
            DVec2::new(if i % 2 == 0 { 0.4995 } else { -0.4995 } * skin, 0.0)
        });
        assert!(!nb.is_stale());
        complete(&nb, &moved);
        shift(&mut nb, &fluid, |i| {
            DVec2::new(if i % 2 == 0 { 0.502 } else { -0.502 } * skin, 0.0)
        });
        assert!(nb.is_stale());
        // All together towards the walls, by just under the skin: no pair closes in, but every
        // particle nears the wall below by that much.
        let mut nb = nb0.clone();
        let moved = shift(&mut nb, &fluid, |_| DVec2::new(0.0, -0.999 * skin));
        assert!(!nb.is_stale());
        complete(&nb, &moved);
        shift(&mut nb, &fluid, |_| DVec2::new(0.0, -1.002 * skin));
        assert!(nb.is_stale());
    }

    /// Moves each fluid particle by `d(i)` as a step does: displacements and their extent.
    fn shift(nb: &mut Neighbourhood, fluid: &[DVec2], d: impl Fn(usize) -> DVec2) -> Vec<DVec2> {
        let mut extent = Extent::EMPTY;
        for (i, slot) in nb.displacements_mut().iter_mut().enumerate() {
            *slot = d(i).as_vec2();
            extent = Extent::merge(extent, Extent::of(*slot));
        }
        nb.moved(extent);
        fluid.iter().enumerate().map(|(i, &p)| p + d(i)).collect()
    }

    #[test]
    fn sorted_particles_are_grouped_by_cell() {
        let mut pos = points(300);
        let nb = built(0.1, 0.0, &mut pos, &[]);
        for c in 0..nb.grid.cell_count() {
            for p in &pos[nb.fluid_cells[c] as usize..nb.fluid_cells[c + 1] as usize] {
                assert_eq!(nb.grid.cell_of(*p), c);
            }
        }
    }

    #[test]
    fn absurd_boxes_get_a_bounded_grid_that_still_finds_neighbours() {
        for hi in [
            DVec2::new(1e300, 1.0),
            DVec2::splat(1e300),
            DVec2::splat(f64::INFINITY),
        ] {
            let grid = CellGrid::new(DVec2::ZERO, hi, 0.01);
            assert!(grid.cell_count() <= MAX_CELLS);
            let (a, b) = (DVec2::new(0.5, 0.5), DVec2::new(0.505, 0.5));
            let (mut keys, mut starts, mut order) = (Vec::new(), Vec::new(), Vec::new());
            grid.bin(&[a, b], &mut keys, &mut starts, &mut order);
            let mut found = 0;
            grid.for_each_neighbour_range(&starts, a, |r| found += r.len());
            assert_eq!(found, 2, "box up to {hi}");
        }
    }

    #[test]
    fn counting_sort_is_stable() {
        let keys = [2, 0, 2, 1, 0, 2];
        let (mut starts, mut order) = (Vec::new(), Vec::new());
        counting_sort(&keys, 3, &mut starts, &mut order);
        assert_eq!(starts, [0, 2, 3, 6]);
        assert_eq!(order, [1, 4, 3, 0, 2, 5]);
    }

    #[test]
    fn a_restored_neighbourhood_lists_the_same_pairs() {
        let (support, skin) = (0.05, 0.01);
        let mut fluid = points(500);
        let walls: Vec<DVec2> = (0..100).map(|k| DVec2::new(k as f64 * 0.01, 0.0)).collect();
        let mut nb = built(support, skin, &mut fluid, &walls);
        // Moves in every direction, so that pairs close in by up to 0.6 of the skin.
        let moved = shift(&mut nb, &fluid, |i| {
            DVec2::from_angle(i as f64) * 0.3 * skin
        });
        assert!(!nb.is_stale());
        let mut again = Neighbourhood::new(support, skin);
        again.restore(nb.save(), &moved, &walls, None).unwrap();
        assert_eq!(again.save(), nb.save());
        let within = |lists: &NeighbourLists| {
            let mut out = vec![(Vec::new(), Vec::new()); moved.len()];
            lists.par_map(&mut out, |i, f, w| {
                let near = |set: &[DVec2], l: Near<'_>| -> Vec<u32> {
                    l.to_vec()
                        .into_iter()
                        .filter(|&j| (moved[i] - set[j as usize]).length() < support)
                        .collect()
                };
                (near(&moved, f), near(&walls, w))
            });
            out
        };
        assert_eq!(within(&again.fluid_lists), within(&nb.fluid_lists));
        let mut bad = nb.save();
        bad.fluid_cells.pop();
        assert!(
            Neighbourhood::new(support, skin)
                .restore(bad, &moved, &walls, None)
                .is_err()
        );
    }
}
