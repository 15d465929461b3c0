//! Cell-grid neighbour search for periodic and open boxes.
//!
//! Particles are bucketed into a uniform grid of cells (counting sort); a query visits the
//! cells that overlap a sphere of radius `r` around a point, so smoothing lengths may vary
//! from particle to particle without rebuilding the grid. Separations use the minimum-image
//! convention in periodic boxes.

use crate::particles::Vec3;
use serde::{Deserialize, Serialize};

/// The simulation volume.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Box side lengths (comoving).
    pub size: Vec3,
    pub periodic: bool,
}

impl Domain {
    pub fn periodic(size: Vec3) -> Self {
        Self { size, periodic: true }
    }
    /// Separation x_i − x_j with the minimum-image convention in periodic boxes.
    #[inline(always)]
    pub fn separation(&self, xi: &Vec3, xj: &Vec3) -> Vec3 {
        let mut d = xi - xj;
        if self.periodic {
            for k in 0..3 {
                d[k] = self.min_image_axis(k, d[k]);
            }
        }
        d
    }
    /// The minimum image of a separation `d` along periodic axis `k`.
    #[inline(always)]
    fn min_image_axis(&self, k: usize, d: f64) -> f64 {
        let l = self.size[k];
        if d > 0.5 * l {
            d - l
        } else if d < -0.5 * l {
            d + l
        } else {
            d
        }
    }
    /// Wraps a position into [0, L) in periodic boxes.
    #[inline]
    pub fn wrap(&self, x: &mut Vec3) {
        if self.periodic {
            for k in 0..3 {
                let l = self.size[k];
                x[k] = x[k].rem_euclid(l);
                if x[k] >= l {
                    x[k] = 0.0;
                }
            }
        }
    }
}

/// Most cells per axis that [`CellGrid::cells_near`] tabulates on the stack; wider queries
/// tabulate on the heap.
const AXIS_TABLE: usize = 12;

/// Calls `f(c, d², shift)` for every cell c = o_0 + o_1 + o_2 of the per-axis tables whose
/// summed d² is below `reach2`, pruning on the partial sums; `shift` holds the three axes'
/// periodic shifts.
#[inline(always)]
fn visit_tabulated<F: FnMut(usize, f64, Vec3)>(tab: [&[AxisCell]; 3], reach2: f64, mut f: F) {
    for a in tab[0] {
        if a.d2 >= reach2 {
            continue;
        }
        for b in tab[1] {
            let d01 = a.d2 + b.d2;
            if d01 >= reach2 {
                continue;
            }
            let oij = a.offset + b.offset;
            for c in tab[2] {
                let dd = d01 + c.d2;
                if dd < reach2 {
                    f(oij + c.offset, dd, Vec3::new(a.shift, b.shift, c.shift));
                }
            }
        }
    }
}

/// One cell along one axis of a query: its index × stride, the squared distance from the
/// query to its nearest periodic image, and the periodic shift of the image visited.
#[derive(Copy, Clone, Debug, Default)]
struct AxisCell {
    offset: usize,
    d2: f64,
    /// Added to x − x_j for the particles of this cell: −qL for the image x_j + qL of the
    /// unwrapped cell index c = c_wrapped + qn (0 on open axes and on wrapped axes).
    shift: f64,
}

fn n_cells_total(cdim: &[usize; 3]) -> usize {
    cdim[0] * cdim[1] * cdim[2]
}

/// A uniform grid of cells holding particle indices.
#[derive(Clone, Debug)]
pub struct CellGrid {
    pub domain: Domain,
    /// Lower corner of the grid (0 for periodic boxes).
    pub origin: Vec3,
    pub cdim: [usize; 3],
    pub cell_size: Vec3,
    /// Start of each cell's slice in `indices` (length ncells + 1).
    pub cell_start: Vec<u32>,
    /// Particle indices sorted by cell.
    pub indices: Vec<u32>,
    /// Largest interaction radius of the particles in each cell (see [`CellGrid::set_radii`]).
    pub cell_rmax: Vec<f64>,
    /// Largest radius recorded in the cells within `rmax_global` of each cell (a box filter of
    /// `cell_rmax` over ⌈rmax_global / cell size⌉ cells each way): no particle whose radius
    /// reaches into a cell lies outside that window.
    cell_rmax_near: Vec<f64>,
    /// Cell of each particle.
    particle_cell: Vec<u32>,
    rmax_global: f64,
}

/// The cell of a grid with `origin`, `cell_size` and `cdim` that holds point `p`, clamped to
/// the grid on open axes (where a point may lie outside it).
#[inline]
fn cell_containing(p: &Vec3, origin: &Vec3, cell_size: &Vec3, cdim: &[usize; 3]) -> usize {
    let mut c = [0usize; 3];
    for k in 0..3 {
        let f = ((p[k] - origin[k]) / cell_size[k]).floor();
        c[k] = (f.max(0.0) as usize).min(cdim[k] - 1);
    }
    (c[0] * cdim[1] + c[1]) * cdim[2] + c[2]
}

impl CellGrid {
    /// Builds a grid with cells of at least `min_cell` on a side, at most `max_cells_per_dim` per axis.
    pub fn build(domain: Domain, x: &[Vec3], min_cell: f64, max_cells_per_dim: usize) -> Self {
        let (origin, extent) = if domain.periodic || x.is_empty() {
            (Vec3::zeros(), domain.size)
        } else {
            let mut lo = x[0];
            let mut hi = x[0];
            for p in x {
                lo = lo.inf(p);
                hi = hi.sup(p);
            }
            let pad = 1e-9 * (hi - lo).norm().max(1e-30);
            (lo.add_scalar(-pad), (hi - lo).add_scalar(2.0 * pad))
        };
        let mut cdim = [1usize; 3];
        let mut cell_size = Vec3::zeros();
        for k in 0..3 {
            let n = if min_cell > 0.0 { (extent[k] / min_cell).floor() as usize } else { max_cells_per_dim };
            cdim[k] = n.clamp(1, max_cells_per_dim.max(1));
            cell_size[k] = extent[k] / cdim[k] as f64;
        }
        let ncells = cdim[0] * cdim[1] * cdim[2];
        let cells: Vec<u32> = {
            use rayon::prelude::*;
            x.par_iter().with_min_len(4096).map(|p| cell_containing(p, &origin, &cell_size, &cdim) as u32).collect()
        };
        let mut count = vec![0u32; ncells + 1];
        for &c in &cells {
            count[c as usize + 1] += 1;
        }
        for i in 0..ncells {
            count[i + 1] += count[i];
        }
        let cell_start = count.clone();
        let mut fill = count;
        let mut indices = vec![0u32; x.len()];
        for (i, &c) in cells.iter().enumerate() {
            indices[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        Self { domain, origin, cdim, cell_size, cell_start, indices, cell_rmax: Vec::new(), cell_rmax_near: Vec::new(), particle_cell: cells, rmax_global: 0.0 }
    }

    pub fn ncells(&self) -> usize {
        n_cells_total(&self.cdim)
    }

    /// Calls `f(c, d², shift, wrap)` for every cell c whose box comes closer than `reach` to
    /// `x`, with d² the squared distance from `x` to the nearest periodic image of the cell's
    /// box. `shift` is the periodic shift of the image visited and `wrap` the bit mask of
    /// the axes that need the minimum image per particle ([`CellGrid::shifted_separation`]).
    ///
    /// The per-axis cell indices and distances are tabulated once per query (at most
    /// [`AXIS_TABLE`] cells an axis), so the innermost loop does no division or periodic-image
    /// arithmetic (docs/performance.md, hotspot 1c). Cells are visited in the same order as by
    /// the untabulated loop of session 9.
    #[inline(always)]
    fn cells_near<F: FnMut(usize, f64, Vec3, u8)>(&self, x: &Vec3, reach: f64, mut f: F) {
        let mut lo = [0i64; 3];
        let mut hi = [0i64; 3];
        // Axes on which the query's cells cover the whole (periodic) axis: their cells are
        // visited once each, and the particles need the minimum image per particle.
        let mut wrap = 0u8;
        for k in 0..3 {
            let rel = (x[k] - self.origin[k]) / self.cell_size[k];
            let span = reach / self.cell_size[k];
            let n = self.cdim[k] as i64;
            let mut a = (rel - span).floor() as i64;
            let mut b = (rel + span).floor() as i64;
            if self.domain.periodic {
                if b - a + 1 >= n {
                    // Whole axis: visit each cell once.
                    a = 0;
                    b = n - 1;
                    wrap |= 1 << k;
                }
            } else {
                a = a.max(0);
                b = b.min(n - 1);
            }
            lo[k] = a;
            hi[k] = b;
        }
        let periodic = self.domain.periodic;
        let axis_d = |k: usize, c: i64| -> f64 {
            let lo_c = self.origin[k] + c.rem_euclid(self.cdim[k] as i64) as f64 * self.cell_size[k];
            let hi_c = lo_c + self.cell_size[k];
            let d = (lo_c - x[k]).max(x[k] - hi_c).max(0.0);
            if periodic {
                // Distance to the nearest periodic image of the cell.
                let l = self.domain.size[k];
                let dm = (lo_c - l - x[k]).max(x[k] - hi_c + l).max(0.0);
                let dp = (lo_c + l - x[k]).max(x[k] - hi_c - l).max(0.0);
                d.min(dm).min(dp)
            } else {
                d
            }
        };
        let reach2 = reach * reach;
        let stride = [self.cdim[1] * self.cdim[2], self.cdim[2], 1];
        // Per axis: offset of each cell along the axis (index × stride), its d² and the
        // periodic shift of the unwrapped cell c. On an axis that is not wrapped the query
        // spans fewer than n cells, so reach < L/2 (⌊2 reach/cell⌋ ≤ n − 2) and the image in
        // the unwrapped cell is the only one within reach: the minimum image, with
        // x − x_j − qL computed as the minimum-image separation computes it (bit for bit).
        let entry = |k: usize, c: i64| {
            let d = axis_d(k, c);
            let n = self.cdim[k] as i64;
            let shift = if periodic && wrap & (1 << k) == 0 { -(c.div_euclid(n) as f64) * self.domain.size[k] } else { 0.0 };
            AxisCell { offset: c.rem_euclid(n) as usize * stride[k], d2: d * d, shift }
        };
        if (0..3).all(|k| hi[k] - lo[k] < AXIS_TABLE as i64) {
            let mut tab = [[AxisCell::default(); AXIS_TABLE]; 3];
            let mut len = [0usize; 3];
            for k in 0..3 {
                for c in lo[k]..=hi[k] {
                    tab[k][len[k]] = entry(k, c);
                    len[k] += 1;
                }
            }
            visit_tabulated([&tab[0][..len[0]], &tab[1][..len[1]], &tab[2][..len[2]]], reach2, |c, dd, sh| f(c, dd, sh, wrap));
        } else {
            // Wide queries (a reach of many cells): the same tables on the heap.
            let tab: Vec<Vec<AxisCell>> = (0..3).map(|k| (lo[k]..=hi[k]).map(|c| entry(k, c)).collect()).collect();
            visit_tabulated([&tab[0], &tab[1], &tab[2]], reach2, |c, dd, sh| f(c, dd, sh, wrap));
        }
    }

    /// x − x_j in a cell visited by [`CellGrid::cells_near`] with periodic `shift`, and the
    /// minimum image on the `wrap` axes: equal to [`Domain::separation`] for every particle
    /// within the query's reach (see `cells_near`), without its per-particle tests on the
    /// other axes (docs/performance.md, session 15).
    #[inline(always)]
    fn shifted_separation(&self, x: &Vec3, xj: &Vec3, shift: &Vec3, wrap: u8) -> Vec3 {
        let mut d = (x - xj) + shift;
        if wrap != 0 {
            for k in 0..3 {
                if wrap & (1 << k) != 0 {
                    d[k] = self.domain.min_image_axis(k, d[k]);
                }
            }
        }
        d
    }

    /// Calls `f(j, dx, r²)` for every particle j with |x − x_j| < r (dx = x − x_j, minimum image).
    #[inline]
    pub fn for_each_within<F: FnMut(usize, Vec3, f64)>(&self, xs: &[Vec3], x: &Vec3, r: f64, mut f: F) {
        let r2 = r * r;
        self.cells_near(x, r, |c, _, shift, wrap| {
            let (s, e) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
            for &pj in &self.indices[s..e] {
                let pj = pj as usize;
                let dx = self.shifted_separation(x, &xs[pj], &shift, wrap);
                let d2 = dx.norm_squared();
                if d2 < r2 {
                    f(pj, dx, d2);
                }
            }
        });
    }

    /// Records each particle's interaction radius (e.g. its kernel support), so that
    /// [`CellGrid::for_each_mutual`] can skip cells that no particle's support reaches.
    pub fn set_radii(&mut self, radius: &[f64]) {
        use rayon::prelude::*;
        let n = self.ncells();
        let (indices, cell_start) = (&self.indices, &self.cell_start);
        let rmax: Vec<f64> = (0..n)
            .into_par_iter()
            .with_min_len(1024)
            .map(|c| indices[cell_start[c] as usize..cell_start[c + 1] as usize].iter().fold(0.0f64, |m, &p| m.max(radius[p as usize])))
            .collect();
        self.rmax_global = rmax.iter().cloned().fold(0.0, f64::max);
        // Separable running maximum over ±w cells per axis (periodic axes wrap).
        let mut near = rmax.clone();
        for k in 0..3 {
            let n = self.cdim[k];
            let w = (self.rmax_global / self.cell_size[k]).ceil() as usize;
            let stride = [self.cdim[1] * self.cdim[2], self.cdim[2], 1][k];
            let src = near.clone();
            near.par_iter_mut().enumerate().with_min_len(1024).for_each(|(c, out)| {
                let ck = (c / stride) % n;
                let base = c - ck * stride;
                let mut m = 0.0f64;
                if 2 * w + 1 >= n {
                    for a in 0..n {
                        m = m.max(src[base + a * stride]);
                    }
                } else if self.domain.periodic {
                    for d in 0..=2 * w {
                        let a = (ck + n + d - w) % n;
                        m = m.max(src[base + a * stride]);
                    }
                } else {
                    for a in ck.saturating_sub(w)..=(ck + w).min(n - 1) {
                        m = m.max(src[base + a * stride]);
                    }
                }
                *out = m;
            });
        }
        self.cell_rmax_near = near;
        self.cell_rmax = rmax;
    }

    /// Largest radius of any particle that can reach particle `i` (from [`CellGrid::set_radii`]).
    #[inline]
    pub fn max_radius_near(&self, i: usize) -> f64 {
        self.cell_rmax_near[self.particle_cell[i] as usize]
    }

    /// Largest recorded radius.
    pub fn max_radius(&self) -> f64 {
        self.rmax_global
    }

    /// An upper bound on the radius of every particle whose radius reaches the point `x`:
    /// the neighbourhood maximum of `x`'s cell ([`CellGrid::set_radii`]), or the global maximum
    /// before radii are set. On open axes a point outside the grid is clamped to the nearest
    /// cell, which is still a bound: projecting onto the (convex) grid box moves a point no
    /// farther from any particle inside it.
    #[inline]
    fn reach_bound(&self, x: &Vec3) -> f64 {
        if self.cell_rmax_near.is_empty() { self.rmax_global } else { self.cell_rmax_near[cell_containing(x, &self.origin, &self.cell_size, &self.cdim)] }
    }

    /// Calls `f(j, dx, r²)` for every particle j with |x − x_j| < max(r, r_j), where r_j is
    /// j's radius from [`CellGrid::set_radii`]: the symmetric neighbour set of SPH force loops.
    /// Cells are skipped when neither `r` nor their largest radius reaches them, and the search
    /// reaches only as far as the largest radius near `x` ([`CellGrid::reach_bound`]), not the
    /// largest in the box: one large support elsewhere no longer widens every query
    /// (docs/performance.md, session 23). Cells within that reach are visited in the same
    /// relative order, so the neighbours come in the same order.
    #[inline]
    pub fn for_each_mutual<F: FnMut(usize, Vec3, f64)>(&self, xs: &[Vec3], radius: &[f64], x: &Vec3, r: f64, mut f: F) {
        let reach = r.max(self.reach_bound(x));
        self.cells_near(x, reach, |c, dd, shift, wrap| {
            let rc = r.max(self.cell_rmax[c]);
            if dd >= rc * rc {
                return;
            }
            let (s, e) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
            for &pj in &self.indices[s..e] {
                let pj = pj as usize;
                let dx = self.shifted_separation(x, &xs[pj], &shift, wrap);
                let d2 = dx.norm_squared();
                let rr = r.max(radius[pj]);
                if d2 < rr * rr {
                    f(pj, dx, d2);
                }
            }
        });
    }
}

/// The mutual neighbour sets (r < max(H_i, H_j), without i itself) of a list of query
/// particles in compressed-row form, built once per step after the density loop so that the
/// gradient and force loops walk a flat index list instead of searching the cell grid twice
/// (docs/performance.md, hotspot 1a). Neighbours are stored in the order
/// [`CellGrid::for_each_mutual`] visits them, so sums over a list are bit-identical to sums
/// over the search.
///
/// The list is kept as the parallel builder's chunks of [`LIST_CHUNK`] consecutive queries
/// (each its own compressed rows): joining them into one array was a serial copy of the
/// whole list (50–110 MB at 64³) every step (docs/performance.md, session 11).
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// log2 of the queries per chunk (every chunk but the last holds exactly 2^shift).
    shift: u32,
    chunks: Vec<ListChunk>,
    queries: usize,
}

/// One chunk of a [`NeighbourList`]: the neighbours of consecutive queries.
#[derive(Clone, Debug, Default)]
pub struct ListChunk {
    /// Start of each query's neighbours in `j` (length queries + 1, from 0).
    pub start: Vec<u32>,
    pub j: Vec<u32>,
}

impl ListChunk {
    /// An empty chunk with room for `queries` queries and `pairs` neighbours.
    pub fn with_capacity(queries: usize, pairs: usize) -> Self {
        let mut start = Vec::with_capacity(queries + 1);
        start.push(0);
        Self { start, j: Vec::with_capacity(pairs) }
    }
    /// Closes the current query: the neighbours pushed to `j` since the last call are its.
    #[inline]
    pub fn end_query(&mut self) {
        assert!(self.j.len() <= u32::MAX as usize, "neighbour list chunk over 2^32 pairs");
        self.start.push(self.j.len() as u32);
    }
    fn queries(&self) -> usize {
        self.start.len().saturating_sub(1)
    }
}

impl NeighbourList {
    /// Neighbours of the k-th query particle.
    #[inline(always)]
    pub fn of(&self, k: usize) -> &[u32] {
        let c = &self.chunks[k >> self.shift];
        let o = k & ((1usize << self.shift) - 1);
        &c.j[c.start[o] as usize..c.start[o + 1] as usize]
    }
    /// Number of query particles.
    pub fn len(&self) -> usize {
        self.queries
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Total number of (query, neighbour) pairs.
    pub fn pairs(&self) -> usize {
        self.chunks.iter().map(|c| c.j.len()).sum()
    }
    /// Heap bytes held by the list.
    pub fn bytes(&self) -> usize {
        self.chunks.iter().map(|c| (c.start.capacity() + c.j.capacity()) * std::mem::size_of::<u32>()).sum::<usize>() + self.chunks.capacity() * std::mem::size_of::<ListChunk>()
    }
    /// Builds the list of `queries` in parallel over chunks of [`LIST_CHUNK`] queries:
    /// `push(k, i, js)` appends the neighbours of the k-th query, particle i, to `js`.
    pub fn build<P: Fn(usize, usize, &mut Vec<u32>) + Sync>(queries: &[usize], push: P) -> Self {
        use rayon::prelude::*;
        let chunks: Vec<ListChunk> = queries
            .par_chunks(LIST_CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let mut part = ListChunk::with_capacity(chunk.len(), chunk.len() * 64);
                for (o, &i) in chunk.iter().enumerate() {
                    push(c * LIST_CHUNK + o, i, &mut part.j);
                    part.end_query();
                }
                part
            })
            .collect();
        Self::from_chunks(chunks)
    }
    /// A list from its chunks, in query order. Every chunk but the last must hold the same
    /// power-of-two number of queries (a builder's chunks of [`LIST_CHUNK`]); other layouts
    /// are joined into one chunk.
    pub fn from_chunks(chunks: Vec<ListChunk>) -> Self {
        let queries: usize = chunks.iter().map(ListChunk::queries).sum();
        let per_chunk = chunks.first().map_or(1, ListChunk::queries).max(1);
        let uniform = per_chunk.is_power_of_two() && chunks.iter().rev().skip(1).all(|c| c.queries() == per_chunk) && chunks.last().is_none_or(|c| c.queries() <= per_chunk);
        if uniform {
            return NeighbourList { shift: per_chunk.trailing_zeros(), chunks, queries };
        }
        let mut one = ListChunk::with_capacity(queries, chunks.iter().map(|c| c.j.len()).sum());
        for c in &chunks {
            for w in c.start.windows(2) {
                one.j.extend_from_slice(&c.j[w[0] as usize..w[1] as usize]);
                one.end_query();
            }
        }
        NeighbourList { shift: usize::BITS - 1, chunks: vec![one], queries }
    }
}

/// Query particles per parallel work item when a [`NeighbourList`] is built.
pub const LIST_CHUNK: usize = 512;

impl CellGrid {
    /// Builds the [`NeighbourList`] of `queries` (indices into `xs`) with the radii recorded by
    /// [`CellGrid::set_radii`] (`radius` must be the same array): every j ≠ i with
    /// |x_i − x_j| < max(r_i, r_j). Runs in parallel over chunks of queries.
    pub fn mutual_list(&self, xs: &[Vec3], radius: &[f64], queries: &[usize]) -> NeighbourList {
        NeighbourList::build(queries, |_, i, js| self.push_mutual(xs, radius, i, js))
    }

    /// Appends the mutual neighbours j ≠ i of particle i to `js`, in the search's order.
    #[inline]
    fn push_mutual(&self, xs: &[Vec3], radius: &[f64], i: usize, js: &mut Vec<u32>) {
        self.for_each_mutual(xs, radius, &xs[i], radius[i], |j, _, _| {
            if j != i {
                js.push(j as u32);
            }
        });
    }

    /// [`CellGrid::mutual_list`] from candidate lists that a gather already found (the
    /// density loop's final gather: `cand.of(k)` holds every j with |x_i − x_j| < `reach[k]`,
    /// found by [`CellGrid::for_each_within`], in the search's order; `reach[k]` ≥ r_i).
    ///
    /// The mutual set of i is the candidates with |x_i − x_j| < max(r_i, r_j), plus the
    /// particles *beyond* the gather, reach ≤ |x_i − x_j| < r_j, whose own radius reaches
    /// back to i. Where no particle near i has a radius as large as `reach[k]`
    /// ([`CellGrid::max_radius_near`] below it) there are none of the latter; elsewhere they
    /// are searched for only in the cells whose largest radius exceeds `reach[k]` (no other
    /// cell can hold one) and appended after the candidates. Searching the whole mutual
    /// neighbourhood again instead made the gradient phase, which builds this list, 9 % slower
    /// in an Orszag–Tang run on a glass, whose supports vary by ≈ 2× (docs/performance.md,
    /// session 23). Either way the result holds
    /// exactly the mutual sets; the order differs from [`CellGrid::mutual_list`]'s only where
    /// particles beyond the gather are appended.
    pub fn mutual_list_from_candidates(&self, xs: &[Vec3], radius: &[f64], queries: &[usize], cand: &NeighbourList, reach: &[f64]) -> NeighbourList {
        assert_eq!(cand.len(), queries.len(), "one candidate list per query");
        NeighbourList::build(queries, |k, i, js| {
            let (x, r) = (&xs[i], radius[i]);
            for &j in cand.of(k) {
                let pj = j as usize;
                let d2 = self.domain.separation(x, &xs[pj]).norm_squared();
                let rr = r.max(radius[pj]);
                if d2 < rr * rr && pj != i {
                    js.push(j);
                }
            }
            let bound = self.max_radius_near(i);
            if bound >= reach[k] {
                // The same separation and threshold as the gather's `for_each_within`, so
                // the two passes split the particles exactly at the gather's reach.
                let reach2 = reach[k] * reach[k];
                self.cells_near(x, bound, |c, dd, shift, wrap| {
                    let rc = self.cell_rmax[c];
                    if rc < reach[k] || dd >= rc * rc {
                        return;
                    }
                    let (s, e) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
                    for &pj in &self.indices[s..e] {
                        let rj = radius[pj as usize];
                        if rj < reach[k] {
                            continue;
                        }
                        let d2 = self.shifted_separation(x, &xs[pj as usize], &shift, wrap).norm_squared();
                        if d2 >= reach2 && d2 < rj * rj {
                            js.push(pj);
                        }
                    }
                });
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbour_list_chunks_uniform_or_joined() {
        let chunk = |rows: &[&[u32]]| {
            let mut c = ListChunk::with_capacity(rows.len(), 8);
            for r in rows {
                c.j.extend_from_slice(r);
                c.end_query();
            }
            c
        };
        let rows: [&[u32]; 5] = [&[1, 2], &[], &[3], &[4, 5, 6], &[7]];
        // Uniform power-of-two chunks (2, 2, 1): kept as they are.
        let a = NeighbourList::from_chunks(vec![chunk(&rows[0..2]), chunk(&rows[2..4]), chunk(&rows[4..5])]);
        // Uneven chunks (3, 1, 1) and a non-power-of-two size (3, 2): joined into one.
        let b = NeighbourList::from_chunks(vec![chunk(&rows[0..3]), chunk(&rows[3..4]), chunk(&rows[4..5])]);
        let c = NeighbourList::from_chunks(vec![chunk(&rows[0..3]), chunk(&rows[3..5])]);
        for l in [&a, &b, &c] {
            assert_eq!(l.len(), 5);
            assert_eq!(l.pairs(), 7);
            for (k, r) in rows.iter().enumerate() {
                assert_eq!(l.of(k), *r, "query {k}");
            }
        }
        assert_eq!(a.chunks.len(), 3);
        assert_eq!(b.chunks.len(), 1);
        assert_eq!(c.chunks.len(), 1);
        assert!(NeighbourList::from_chunks(Vec::new()).is_empty());
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn grid_query_matches_brute_force_periodic_and_open() {
        let mut s = 7u64;
        let n = 2000;
        let x: Vec<Vec3> = (0..n).map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), 0.5 * lcg(&mut s))).collect();
        for periodic in [true, false] {
            let d = Domain { size: Vec3::new(1.0, 1.0, 0.5), periodic };
            for (cell, r) in [(0.1, 0.08), (0.05, 0.17), (0.3, 0.45)] {
                let g = CellGrid::build(d, &x, cell, 64);
                for i in (0..n).step_by(37) {
                    let mut got = Vec::new();
                    g.for_each_within(&x, &x[i], r, |j, dx, d2| {
                        // The cell's periodic shift gives the minimum image, bit for bit.
                        let want = d.separation(&x[i], &x[j]);
                        assert_eq!((dx - want).amax(), 0.0, "dx of {i}-{j}: {dx:?} against {want:?}");
                        assert_eq!(d2, want.norm_squared());
                        got.push(j)
                    });
                    got.sort();
                    let want: Vec<usize> = (0..n).filter(|&j| d.separation(&x[i], &x[j]).norm() < r).collect();
                    assert_eq!(got, want, "periodic={periodic} cell={cell} r={r}");
                }
                // Mutual neighbour sets with variable radii.
                let radii: Vec<f64> = (0..n).map(|j| r * (0.3 + 1.2 * ((j * 7919) % 100) as f64 / 100.0)).collect();
                let mut g = g;
                g.set_radii(&radii);
                for i in (0..n).step_by(53) {
                    let mut got = Vec::new();
                    g.for_each_mutual(&x, &radii, &x[i], radii[i], |j, dx, _| {
                        assert_eq!((dx - d.separation(&x[i], &x[j])).amax(), 0.0, "mutual dx of {i}-{j}");
                        got.push(j)
                    });
                    got.sort();
                    let want: Vec<usize> = (0..n).filter(|&j| d.separation(&x[i], &x[j]).norm() < radii[i].max(radii[j])).collect();
                    assert_eq!(got, want, "mutual periodic={periodic} cell={cell} r={r}");
                }
            }
        }
    }

    /// The list holds exactly the mutual sets of the queries, in the search's order, without i.
    #[test]
    fn neighbour_list_matches_the_mutual_search_in_order() {
        let mut s = 5u64;
        let n = 2500;
        let x: Vec<Vec3> = (0..n).map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s))).collect();
        let radii: Vec<f64> = (0..n).map(|j| if j % 89 == 0 { 0.1 + 0.2 * lcg(&mut s) } else { 0.03 + 0.04 * lcg(&mut s) }).collect();
        for periodic in [true, false] {
            let d = Domain { size: Vec3::new(1.0, 1.0, 1.0), periodic };
            let mut g = CellGrid::build(d, &x, 0.05, 64);
            g.set_radii(&radii);
            let queries: Vec<usize> = (0..n).filter(|i| i % 3 != 1).collect();
            let list = g.mutual_list(&x, &radii, &queries);
            assert_eq!(list.len(), queries.len());
            let mut pairs = 0;
            for (k, &i) in queries.iter().enumerate() {
                let mut want = Vec::new();
                g.for_each_mutual(&x, &radii, &x[i], radii[i], |j, _, _| {
                    if j != i {
                        want.push(j as u32)
                    }
                });
                assert_eq!(list.of(k), &want[..], "periodic={periodic} i={i}");
                pairs += want.len();
            }
            assert_eq!(list.pairs(), pairs);
            assert!(pairs > 2 * queries.len(), "too few pairs ({pairs}) to test anything");
        }
    }

    /// [`CellGrid::mutual_list_from_candidates`] from gathers of `reach[k]` around each query,
    /// as the density loop makes them.
    fn list_from_gathers(g: &CellGrid, x: &[Vec3], radii: &[f64], queries: &[usize], reach: &[f64]) -> NeighbourList {
        let parts: Vec<ListChunk> = queries
            .iter()
            .zip(reach)
            .map(|(&i, &r)| {
                let mut js = Vec::new();
                g.for_each_within(x, &x[i], r, |j, _, _| js.push(j as u32));
                ListChunk { start: vec![0, js.len() as u32], j: js }
            })
            .collect();
        g.mutual_list_from_candidates(x, radii, queries, &NeighbourList::from_chunks(parts), reach)
    }

    /// Lists made from gathered candidates hold the same sets as the search, on both paths
    /// (candidates reaching past every radius, and the fallback search where they do not).
    #[test]
    fn neighbour_list_from_candidates_matches_the_search() {
        let mut s = 9u64;
        let n = 2000;
        let x: Vec<Vec3> = (0..n).map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s))).collect();
        let radii: Vec<f64> = (0..n).map(|j| if j % 61 == 0 { 0.12 } else { 0.05 + 0.05 * lcg(&mut s) }).collect();
        for periodic in [true, false] {
            let d = Domain { size: Vec3::new(1.0, 1.0, 1.0), periodic };
            let mut g = CellGrid::build(d, &x, 0.05, 64);
            g.set_radii(&radii);
            let queries: Vec<usize> = (0..n).step_by(3).collect();
            // Half the queries gather past the largest radius (0.12), half only to 1.1 r_i.
            let reach: Vec<f64> = queries.iter().map(|&i| if i % 2 == 0 { 0.125 } else { 1.1 * radii[i] }).collect();
            let got = list_from_gathers(&g, &x, &radii, &queries, &reach);
            let want = g.mutual_list(&x, &radii, &queries);
            for k in 0..queries.len() {
                let mut a = got.of(k).to_vec();
                let mut b = want.of(k).to_vec();
                a.sort();
                b.sort();
                assert_eq!(a, b, "periodic={periodic} query {k}");
            }
        }
    }

    /// Large radii in one region raise the neighbourhood maximum only within their reach:
    /// a shock-tube-like box, radius 0.1 for x < 0.25 and 0.02 elsewhere.
    #[test]
    fn neighbourhood_maximum_radius_is_local() {
        let mut s = 3u64;
        let n = 4000;
        let x: Vec<Vec3> = (0..n).map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s))).collect();
        let radii: Vec<f64> = x.iter().map(|p| if p.x < 0.25 { 0.1 } else { 0.02 }).collect();
        for periodic in [true, false] {
            let d = Domain { size: Vec3::new(1.0, 1.0, 1.0), periodic };
            let mut g = CellGrid::build(d, &x, 0.02, 64);
            g.set_radii(&radii);
            for i in 0..n {
                let reaching = (0..n).filter(|&j| d.separation(&x[i], &x[j]).norm() < radii[j]).map(|j| radii[j]).fold(0.0, f64::max);
                assert!(reaching <= g.max_radius_near(i));
                // Two cells plus the reach (0.1) away from the large-radius slab, only small radii.
                let gap = if periodic { (x[i].x - 0.25).min(1.0 - x[i].x) } else { x[i].x - 0.25 };
                if gap > 0.15 {
                    assert_eq!(g.max_radius_near(i), 0.02, "periodic={periodic} x={}", x[i].x);
                }
            }
        }
    }

    /// A clustered-box radius distribution: most radii small, ~1 % up to 20× larger (voids).
    /// The cell scan, and the list made from gathers, must give exactly the brute-force mutual
    /// sets, each j once and never i.
    #[test]
    fn mutual_sets_with_a_heavy_tail_of_radii_match_brute_force() {
        let mut s = 11u64;
        let n = 3000;
        let x: Vec<Vec3> = (0..n).map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s))).collect();
        let radii: Vec<f64> = (0..n).map(|j| if j % 97 == 0 { 0.05 + 0.4 * lcg(&mut s) } else { 0.02 + 0.03 * lcg(&mut s) }).collect();
        for periodic in [true, false] {
            let d = Domain { size: Vec3::new(1.0, 1.0, 1.0), periodic };
            let mut g = CellGrid::build(d, &x, 0.025, 64);
            g.set_radii(&radii);
            for i in (0..n).step_by(7) {
                let mut got = Vec::new();
                g.for_each_mutual(&x, &radii, &x[i], radii[i], |j, _, _| got.push(j));
                got.sort();
                let want: Vec<usize> = (0..n).filter(|&j| d.separation(&x[i], &x[j]).norm() < radii[i].max(radii[j])).collect();
                assert_eq!(got, want, "periodic={periodic} i={i} r={}", radii[i]);
                // Every radius that reaches i is within the cell's neighbourhood maximum.
                let reaching = (0..n).filter(|&j| d.separation(&x[i], &x[j]).norm() < radii[j]).map(|j| radii[j]).fold(0.0, f64::max);
                assert!(reaching <= g.max_radius_near(i), "periodic={periodic} i={i}: {reaching} > {}", g.max_radius_near(i));
            }
            // The list from gathers of 1.1 r_i: most queries have neighbours beyond their gather
            // that only [`CellGrid::mutual_list_from_candidates`]'s second pass finds.
            let queries: Vec<usize> = (0..n).step_by(5).collect();
            let reach: Vec<f64> = queries.iter().map(|&i| 1.1 * radii[i]).collect();
            let list = list_from_gathers(&g, &x, &radii, &queries, &reach);
            let mut beyond = 0;
            for (k, &i) in queries.iter().enumerate() {
                let mut got: Vec<usize> = list.of(k).iter().map(|&j| j as usize).collect();
                got.sort();
                let want: Vec<usize> = (0..n).filter(|&j| j != i && d.separation(&x[i], &x[j]).norm() < radii[i].max(radii[j])).collect();
                assert_eq!(got, want, "list: periodic={periodic} i={i} r={}", radii[i]);
                beyond += want.iter().filter(|&&j| d.separation(&x[i], &x[j]).norm() >= reach[k]).count();
            }
            assert!(beyond > queries.len() / 2, "too few neighbours beyond the gathers ({beyond}) to test the second pass");

        }
    }
}
