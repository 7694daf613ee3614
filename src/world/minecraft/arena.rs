//! A scenario's static arena: walls, fire, and the fields precomputed from them (distance to fire,
//! steps to safety), shared by every episode of the scenario.

use super::rules::Tile;
use super::scenario::{FireShape, Scenario};
use crate::world::grid::{Pos, Search};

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
        let fires: Vec<Pos> = a.cells().filter(|p| a.tile(*p) == Tile::Fire).collect();
        a.fire_dist = a
            .cells_all()
            .map(|p| {
                fires
                    .iter()
                    .map(|f| p.dist(*f))
                    .fold(f32::INFINITY, f32::min)
            })
            .collect();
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

    fn cells_all(&self) -> impl Iterator<Item = Pos> + '_ {
        let h = self.half + 1;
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
