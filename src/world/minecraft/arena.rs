//! A scenario's static arena: walls, fire, and the fields precomputed from them (distance to fire,
//! steps to safety), shared by every episode of the scenario.

use super::rules::Tile;
use super::scenario::{FireShape, Scenario};
use crate::world::grid::{Cells, Pos, Search};

/// The static part of an arena, shared by every episode of a scenario.
#[derive(Debug)]
pub struct Arena {
    pub half: i32,
    /// Side length including walls.
    pub side: i32,
    pub tiles: Vec<Tile>,
    /// Euclidean distance from each cell to the nearest fire tile.
    pub fire_dist: Vec<f32>,
    /// Steps from each cell to the nearest cell safe from fire (`fire_dist > 1.5`), u16::MAX if none.
    pub to_safety: Vec<u16>,
    /// Whether any wall stands inside the outer ones; without, every interior line of sight is clear.
    pub interior_walls: bool,
}

impl Arena {
    pub fn build(s: &Scenario) -> Arena {
        let half = s.half;
        let side = 2 * half + 3;
        let mut a = Arena {
            half,
            side,
            tiles: vec![Tile::Floor; (side * side) as usize],
            fire_dist: Vec::new(),
            to_safety: Vec::new(),
            interior_walls: false,
        };
        for z in -half - 1..=half + 1 {
            for x in -half - 1..=half + 1 {
                if x.abs() == half + 1 || z.abs() == half + 1 {
                    let i = a.idx(Pos::new(x, z));
                    a.tiles[i] = Tile::Wall;
                }
            }
        }
        for f in &s.fire {
            let mut set = |x: i32, z: i32| {
                if x.abs() <= half && z.abs() <= half {
                    let i = a.idx(Pos::new(x, z));
                    a.tiles[i] = Tile::Fire;
                }
            };
            match *f {
                FireShape::Ring { width } => {
                    for z in -half..=half {
                        for x in -half..=half {
                            if x.abs() > half - width || z.abs() > half - width {
                                set(x, z);
                            }
                        }
                    }
                }
                FireShape::Plus { x, z, arm } => {
                    for d in -arm..=arm {
                        set(x + d, z);
                        set(x, z + d);
                    }
                }
                FireShape::Tile { x, z } => set(x, z),
            }
        }
        a.fire_dist = a.fire_distances();
        // Breadth-first from every safe cell at once, through anything but walls.
        let safe: Vec<Pos> = a.cells().filter(|&p| a.fire_dist[a.idx(p)] > 1.5).collect();
        let mut search = Search::default();
        search.run(
            a.tiles.len(),
            |p| a.idx(p),
            safe,
            None,
            |q| a.tile(q) != Tile::Wall,
        );
        a.to_safety = search.dist;
        a
    }

    /// The Euclidean distance from every cell (walls included, in `idx` order) to the nearest fire
    /// tile, exactly as `Pos::dist` gives it: per column the steps to the nearest fire in it, then
    /// per cell the least squared distance over columns. O(side^3), where a pass over every pair of
    /// cell and fire tile was O(side^4) (minutes for a 403-cell side ringed with fire).
    fn fire_distances(&self) -> Vec<f32> {
        let n = self.side as usize;
        const NONE: i32 = i32::MAX;
        // column[x * n + z]: |z - z_fire| to the nearest fire in column x.
        let mut column = vec![NONE; n * n];
        for x in 0..n {
            let fire = |z: usize| self.tiles[z * n + x] == Tile::Fire;
            let mut last = None;
            for z in 0..n {
                if fire(z) {
                    last = Some(z);
                }
                if let Some(f) = last {
                    column[x * n + z] = (z - f) as i32;
                }
            }
            let mut next = None;
            for z in (0..n).rev() {
                if fire(z) {
                    next = Some(z);
                }
                if let Some(f) = next {
                    let d = (f - z) as i32;
                    column[x * n + z] = column[x * n + z].min(d);
                }
            }
        }
        let mut out = vec![f32::INFINITY; n * n];
        for z in 0..n {
            for x in 0..n {
                let best = (0..n)
                    .filter(|&fx| column[fx * n + z] != NONE)
                    .map(|fx| {
                        let (dx, dz) = (x as i32 - fx as i32, column[fx * n + z]);
                        dx * dx + dz * dz
                    })
                    .min();
                if let Some(d2) = best {
                    out[z * n + x] = (d2 as f32).sqrt();
                }
            }
        }
        out
    }

    #[inline]
    pub fn idx(&self, p: Pos) -> usize {
        ((p.z + self.half + 1) * self.side + (p.x + self.half + 1)) as usize
    }

    #[inline]
    pub fn tile(&self, p: Pos) -> Tile {
        if p.x.abs() > self.half + 1 || p.z.abs() > self.half + 1 {
            return Tile::Wall;
        }
        self.tiles[self.idx(p)]
    }

    /// Interior cells.
    pub fn cells(&self) -> impl Iterator<Item = Pos> + '_ {
        let h = self.half;
        (-h..=h).flat_map(move |z| (-h..=h).map(move |x| Pos::new(x, z)))
    }

    /// No wall strictly between the two cells' centres (sampled along the segment).
    pub fn line_of_sight(&self, a: Pos, b: Pos) -> bool {
        let inside = |p: Pos| p.x.abs() <= self.half && p.z.abs() <= self.half;
        if !self.interior_walls && inside(a) && inside(b) {
            return true;
        }
        let n = (a.x - b.x).abs().max((a.z - b.z).abs());
        (1..n).all(|i| {
            let t = i as f32 / n as f32;
            let x = (a.x as f32 + (b.x - a.x) as f32 * t).round() as i32;
            let z = (a.z as f32 + (b.z - a.z) as f32 * t).round() as i32;
            self.tile(Pos::new(x, z)) != Tile::Wall
        })
    }
}

impl Cells for Arena {
    fn cells(&self) -> usize {
        self.tiles.len()
    }
    fn index(&self, p: Pos) -> usize {
        self.idx(p)
    }
}
