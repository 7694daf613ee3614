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
