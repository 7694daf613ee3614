//! Grid geometry that grid worlds share: cells, the four headings, and the one breadth-first search
//! behind every shortest path and distance field of minecraft and the warehouse.

use std::collections::VecDeque;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Pos {
    pub x: i32,
    pub z: i32,
}

impl Pos {
    pub fn new(x: i32, z: i32) -> Pos {
        Pos { x, z }
    }
    pub fn step(self, d: Dir) -> Pos {
        let (dx, dz) = d.delta();
        Pos::new(self.x + dx, self.z + dz)
    }
    /// Euclidean distance, in cells.
    pub fn dist(self, o: Pos) -> f32 {
        (((self.x - o.x).pow(2) + (self.z - o.z).pow(2)) as f32).sqrt()
    }
    pub fn manhattan(self, o: Pos) -> i32 {
        (self.x - o.x).abs() + (self.z - o.z).abs()
    }
}

/// Headings, clockwise. North is -z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    North,
    East,
    South,
    West,
}

impl Dir {
    pub const ALL: [Dir; 4] = [Dir::North, Dir::East, Dir::South, Dir::West];
    pub fn delta(self) -> (i32, i32) {
        match self {
            Dir::North => (0, -1),
            Dir::East => (1, 0),
            Dir::South => (0, 1),
            Dir::West => (-1, 0),
        }
    }
    pub fn right(self) -> Dir {
        Dir::ALL[(self as usize + 1) % 4]
    }
    pub fn left(self) -> Dir {
        Dir::ALL[(self as usize + 3) % 4]
    }
    pub fn back(self) -> Dir {
        Dir::ALL[(self as usize + 2) % 4]
    }
}

/// Not reached by a search.
pub const UNREACHED: u16 = u16::MAX;

/// A breadth-first distance field over a grid whose cells `index` maps into `0..cells`, with its
/// buffers kept for reuse.
#[derive(Clone, Debug, Default)]
pub struct Search {
    pub dist: Vec<u16>,
    queue: VecDeque<Pos>,
}

impl Search {
    /// Steps from the nearest of `sources` to every cell reachable through cells that `enter`
    /// allows, neighbours taken in [`Dir::ALL`] order; with `stop_at`, the search ends when that
    /// cell is taken from the queue (its distance and those of cells nearer are then final).
    pub fn run(
        &mut self,
        cells: usize,
        index: impl Fn(Pos) -> usize,
        sources: impl IntoIterator<Item = Pos>,
        stop_at: Option<Pos>,
        mut enter: impl FnMut(Pos) -> bool,
    ) {
        self.dist.clear();
        self.dist.resize(cells, UNREACHED);
        self.queue.clear();
        for s in sources {
            self.dist[index(s)] = 0;
            self.queue.push_back(s);
        }
        while let Some(p) = self.queue.pop_front() {
            if Some(p) == stop_at {
                break;
            }
            let d = self.dist[index(p)];
            for dir in Dir::ALL {
                let q = p.step(dir);
                if enter(q) {
                    let i = index(q);
                    if self.dist[i] == UNREACHED {
                        self.dist[i] = d + 1;
                        self.queue.push_back(q);
                    }
                }
            }
        }
    }
}

/// A grid a [`Router`] searches: `index` maps every cell a search may look at into `0..cells()`.
pub trait Cells {
    fn cells(&self) -> usize;
    fn index(&self, p: Pos) -> usize;
}

/// Which of a cell's four neighbours lie on a shortest way to the nearest source.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Descent {
    /// Steps from the cell to the nearest source.
    pub steps: u32,
    /// Per [`Dir::ALL`] entry: the neighbour that way is a source, or an enterable cell one step
    /// nearer to a source.
    pub downhill: [bool; 4],
}

/// Shortest ways over a grid, the same answers a breadth-first distance field from the sources
/// gives (a way's every cell after its source is one `enter` allows), mostly at a cost that does
/// not grow with the grid's area: an A* search from the sources (the Manhattan distance is exact
/// on open ground) runs in step with a breadth-first search from the cell, so that a cell or a
/// source walled into a small pocket is known unreachable once the pocket is searched. Where
/// obstacles make the A* wander (a long way round), it gives up after a budget of cells and the
/// answer comes from one breadth-first field: never much dearer than that field alone. Buffers are
/// kept between searches and cleared by a stamp, not by a pass over the grid.
#[derive(Clone, Debug, Default)]
pub struct Router {
    /// Per cell: best known steps from a source (A*), with [`CLOSED`] once final.
    forward: Marks,
    /// Per cell: reached by the breadth-first search from the cell.
    backward: Marks,
    /// Per cell: a source of the current search.
    source: Marks,
    heap: std::collections::BinaryHeap<std::cmp::Reverse<(u64, Pos)>>,
    queue: VecDeque<(Pos, u32)>,
    /// Cells the searches of the current question may still settle before the field is used.
    budget: usize,
    field: Search,
}

const CLOSED: u32 = 1 << 31;

impl PartialOrd for Pos {
    fn partial_cmp(&self, o: &Pos) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Pos {
    fn cmp(&self, o: &Pos) -> std::cmp::Ordering {
        (self.z, self.x).cmp(&(o.z, o.x))
    }
}

/// Values per cell that are forgotten all at once by moving to the next stamp.
#[derive(Clone, Debug, Default)]
struct Marks {
    stamp: Vec<u32>,
    value: Vec<u32>,
    now: u32,
}

impl Marks {
    fn begin(&mut self, cells: usize) {
        if self.stamp.len() != cells {
            self.stamp = vec![0; cells];
            self.value = vec![0; cells];
            self.now = 0;
        }
        self.now = self.now.wrapping_add(1);
        if self.now == 0 {
            self.stamp.fill(0);
            self.now = 1;
        }
    }
    #[inline]
    fn get(&self, i: usize) -> Option<u32> {
        (self.stamp[i] == self.now).then(|| self.value[i])
    }
    #[inline]
    fn set(&mut self, i: usize, v: u32) {
        self.stamp[i] = self.now;
        self.value[i] = v;
    }
}

enum Step {
    Found(u32),
    Unreachable,
    Going,
    /// The budget is spent.
    Spent,
}

/// The searches of one question settle at most this share of the grid's cells (and at least
/// [`MIN_BUDGET`]) before the breadth-first field answers it.
const BUDGET_SHARE: usize = 8;
const MIN_BUDGET: usize = 1024;
/// [`Router::field`] looks for a pocket round its destination of at most this share of the grid,
/// on grids of at least [`POCKET_GRID`] cells (on smaller ones the look costs a field's share).
const POCKET_SHARE: usize = 64;
const POCKET_GRID: usize = 16_384;

impl Router {
    /// How `from` descends towards the nearest of `sources`; `None` when no source can be reached.
    /// `enter(from)` must hold.
    pub fn descent(
        &mut self,
        grid: &impl Cells,
        sources: &[Pos],
        from: Pos,
        enter: impl Fn(Pos) -> bool,
    ) -> Option<Descent> {
        self.budget = (grid.cells() / BUDGET_SHARE).max(MIN_BUDGET);
        let steps = match self.distance(grid, sources, from, &enter) {
            Step::Found(d) => d,
            Step::Unreachable => return None,
            Step::Going | Step::Spent => return self.field_descent(grid, sources, from, &enter),
        };
        let mut downhill = [false; 4];
        if steps > 0 {
            for (k, d) in Dir::ALL.into_iter().enumerate() {
                match self.within(grid, sources, from.step(d), steps - 1, &enter) {
                    Some(down) => downhill[k] = down,
                    None => return self.field_descent(grid, sources, from, &enter),
                }
            }
        }
        Some(Descent { steps, downhill })
    }

    /// The breadth-first distance field from `sources`, final for every cell nearer than `to`;
    /// `None` when no source can reach `to`. `enter(to)` must hold. A field costs the sources'
    /// whole side of the grid; `to` walled into a small pocket (at most [`POCKET_SHARE`] of the
    /// grid) is found out first at the cost of the pocket.
    ///
    /// The pocket is looked for only on large grids.
    pub fn field(
        &mut self,
        grid: &impl Cells,
        sources: &[Pos],
        to: Pos,
        enter: impl Fn(Pos) -> bool,
    ) -> Option<&[u16]> {
        let cells = grid.cells();
        self.budget = if cells >= POCKET_GRID {
            cells / POCKET_SHARE
        } else {
            0
        };
        if !self.mark_sources(grid, sources, to) {
            self.start_backward(grid, to);
            loop {
                match self.backward_step(grid, &enter) {
                    Step::Unreachable => return None,
                    Step::Going => {}
                    Step::Found(_) | Step::Spent => break,
                }
            }
        }
        self.field.run(
            grid.cells(),
            |p| grid.index(p),
            sources.iter().copied(),
            Some(to),
            &enter,
        );
        let dist = &self.field.dist;
        (dist[grid.index(to)] != UNREACHED).then_some(dist.as_slice())
    }

    fn field_descent(
        &mut self,
        grid: &impl Cells,
        sources: &[Pos],
        from: Pos,
        enter: &impl Fn(Pos) -> bool,
    ) -> Option<Descent> {
        self.field.run(
            grid.cells(),
            |p| grid.index(p),
            sources.iter().copied(),
            Some(from),
            enter,
        );
        let dist = &self.field.dist;
        let here = dist[grid.index(from)];
        (here != UNREACHED).then(|| Descent {
            steps: here as u32,
            downhill: Dir::ALL.map(|d| dist[grid.index(from.step(d))] < here),
        })
    }

    /// Steps from the nearest of `sources` to `to` ([`Step::Found`]), or that none can reach it,
    /// or that the budget ran out first.
    fn distance(
        &mut self,
        grid: &impl Cells,
        sources: &[Pos],
        to: Pos,
        enter: &impl Fn(Pos) -> bool,
    ) -> Step {
        if self.mark_sources(grid, sources, to) {
            return Step::Found(0);
        }
        self.start_forward(grid, sources, to, u32::MAX);
        self.start_backward(grid, to);
        loop {
            for step in [
                self.forward_step(grid, to, u32::MAX, enter),
                self.backward_step(grid, enter),
            ] {
                if !matches!(step, Step::Going) {
                    return step;
                }
            }
        }
    }

    /// Whether `to` is a source or an enterable cell at most `bound` steps from one (`None`: the
    /// budget ran out). The sources must be those the last [`Router::distance`] was given.
    fn within(
        &mut self,
        grid: &impl Cells,
        sources: &[Pos],
        to: Pos,
        bound: u32,
        enter: &impl Fn(Pos) -> bool,
    ) -> Option<bool> {
        if self.source.get(grid.index(to)).is_some() {
            return Some(true);
        }
        if !enter(to) {
            return Some(false);
        }
        self.start_forward(grid, sources, to, bound);
        loop {
            match self.forward_step(grid, to, bound, enter) {
                Step::Found(_) => return Some(true),
                Step::Unreachable => return Some(false),
                Step::Spent => return None,
                Step::Going => {}
            }
        }
    }

    /// Marks the sources of a question; whether `to` is one of them.
    fn mark_sources(&mut self, grid: &impl Cells, sources: &[Pos], to: Pos) -> bool {
        self.source.begin(grid.cells());
        for &s in sources {
            self.source.set(grid.index(s), 1);
        }
        self.source.get(grid.index(to)).is_some()
    }

    fn start_backward(&mut self, grid: &impl Cells, to: Pos) {
        self.backward.begin(grid.cells());
        self.queue.clear();
        self.backward.set(grid.index(to), 1);
        self.queue.push_back((to, 0));
    }

    fn start_forward(&mut self, grid: &impl Cells, sources: &[Pos], goal: Pos, bound: u32) {
        self.forward.begin(grid.cells());
        self.heap.clear();
        for &s in sources {
            let h = s.manhattan(goal) as u32;
            let i = grid.index(s);
            if h <= bound && self.forward.get(i).is_none() {
                self.forward.set(i, 0);
                self.heap.push(std::cmp::Reverse((key(h, 0), s)));
            }
        }
    }

    /// One cell settled by the A* search towards `goal`; ways longer than `bound` are not followed.
    fn forward_step(
        &mut self,
        grid: &impl Cells,
        goal: Pos,
        bound: u32,
        enter: &impl Fn(Pos) -> bool,
    ) -> Step {
        loop {
            let Some(std::cmp::Reverse((_, p))) = self.heap.pop() else {
                return Step::Unreachable;
            };
            let i = grid.index(p);
            let g = self.forward.value[i];
            if g & CLOSED != 0 {
                continue;
            }
            let Some(left) = self.budget.checked_sub(1) else {
                return Step::Spent;
            };
            self.budget = left;
            self.forward.value[i] = g | CLOSED;
            if p == goal {
                return Step::Found(g);
            }
            for d in Dir::ALL {
                let q = p.step(d);
                let j = grid.index(q);
                let known = self.forward.get(j);
                if known.is_some_and(|v| v & CLOSED != 0 || v <= g + 1) || !enter(q) {
                    continue;
                }
                let f = g + 1 + q.manhattan(goal) as u32;
                if f > bound {
                    continue;
                }
                self.forward.set(j, g + 1);
                self.heap.push(std::cmp::Reverse((key(f, g + 1), q)));
            }
            return Step::Going;
        }
    }

    /// One cell expanded by the breadth-first search from the destination over enterable cells.
    fn backward_step(&mut self, grid: &impl Cells, enter: &impl Fn(Pos) -> bool) -> Step {
        let Some((p, level)) = self.queue.pop_front() else {
            return Step::Unreachable;
        };
        let Some(left) = self.budget.checked_sub(1) else {
            return Step::Spent;
        };
        self.budget = left;
        for d in Dir::ALL {
            let q = p.step(d);
            let j = grid.index(q);
            if self.source.get(j).is_some() {
                return Step::Found(level + 1);
            }
            if self.backward.get(j).is_none() && enter(q) {
                self.backward.set(j, 1);
                self.queue.push_back((q, level + 1));
            }
        }
        Step::Going
    }
}

/// Heap order: least estimated length first, then the way furthest along, so that on open ground
/// the search runs straight to its goal.
fn key(f: u32, g: u32) -> u64 {
    ((f as u64) << 32) | (u32::MAX - g) as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    struct Square(i32);
    impl Cells for Square {
        fn cells(&self) -> usize {
            ((self.0 + 2) * (self.0 + 2)) as usize
        }
        fn index(&self, p: Pos) -> usize {
            ((p.z + 1) * (self.0 + 2) + p.x + 1) as usize
        }
    }

    /// The router's answers are the breadth-first field's, on open, cluttered, walled and mazy
    /// grids, with one source or many, reachable or not, within the budget or past it.
    #[test]
    fn router_answers_as_the_breadth_first_field_does() {
        let mut rng = Rng::new(11);
        let mut router = Router::default();
        let mut checked = [0usize; 2];
        for case in 0..3000 {
            let side = [8, 20, 60, 130][case % 4];
            let g = Square(side);
            let density = [0, 5, 20, 35, 45][rng.below(5) as usize];
            let blocked: Vec<bool> = (0..g.cells())
                .map(|i| {
                    let (x, z) = (i as i32 % (side + 2) - 1, i as i32 / (side + 2) - 1);
                    x < 0 || z < 0 || x >= side || z >= side || (rng.below(100) as i32) < density
                })
                .collect();
            let cell = |rng: &mut Rng| {
                Pos::new(rng.below(side as u32) as i32, rng.below(side as u32) as i32)
            };
            let from = cell(&mut rng);
            let sources: Vec<Pos> = (0..1 + rng.below(3) * rng.below(4))
                .map(|_| cell(&mut rng))
                .collect();
            let enter = |q: Pos| q == from || !blocked[g.index(q)];
            let mut bfs = Search::default();
            bfs.run(
                g.cells(),
                |p| g.index(p),
                sources.iter().copied(),
                Some(from),
                enter,
            );
            let here = bfs.dist[g.index(from)];
            let want = (here != UNREACHED).then(|| Descent {
                steps: here as u32,
                downhill: Dir::ALL.map(|d| bfs.dist[g.index(from.step(d))] < here),
            });
            assert_eq!(
                router.descent(&g, &sources, from, enter),
                want,
                "case {case}"
            );
            let field = router
                .field(&g, &sources, from, enter)
                .map(|f| f[g.index(from)]);
            assert_eq!(field, want.map(|w| w.steps as u16), "case {case}");
            checked[want.is_some() as usize] += 1;
        }
        assert!(checked[0] > 300 && checked[1] > 300, "{checked:?}");
    }
}

/// The cells something stands on, marked for the length of one search and cleared after it, so
/// that a search asks "is anyone there?" of a grid rather than of a list. Kept between searches,
/// it allocates only when the grid grows.
#[derive(Clone, Debug, Default)]
pub struct Occupancy {
    marked: Vec<bool>,
}

impl Occupancy {
    /// Runs `f` with `cells` (indices into a grid of `len` cells) marked, and clears them after.
    pub fn with<R>(
        &mut self,
        len: usize,
        cells: impl Iterator<Item = usize> + Clone,
        f: impl FnOnce(&[bool]) -> R,
    ) -> R {
        self.marked.resize(len, false);
        for i in cells.clone() {
            self.marked[i] = true;
        }
        let r = f(&self.marked);
        for i in cells {
            self.marked[i] = false;
        }
        r
    }
}
