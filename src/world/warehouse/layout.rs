//! A scenario's static floor plan, shared by every episode of the scenario.

use super::rules::Tile;
use super::scenario::Scenario;
use crate::world::grid::{Cells, Pos};

#[derive(Debug)]
pub struct Layout {
    pub width: i32,
    pub height: i32,
    /// Row-major, walls included: `(width + 2) * (height + 2)` cells.
    pub tiles: Vec<Tile>,
    pub zone: Vec<Pos>,
    pub dock: Pos,
}

impl Layout {
    pub fn build(s: &Scenario) -> Layout {
        let (w, h) = (s.width, s.height);
        let mut l = Layout {
            width: w,
            height: h,
            tiles: vec![Tile::Blocked; ((w + 2) * (h + 2)) as usize],
            zone: Vec::new(),
            dock: Pos::new(s.dock.x, s.dock.z),
        };
        for z in 0..h {
            for x in 0..w {
                let p = Pos::new(x, z);
                let i = l.idx(p);
                l.tiles[i] = if s.shelf_at(x, z) {
                    Tile::Blocked
                } else if s.zone.contains(x, z) {
                    l.zone.push(p);
                    Tile::Zone
                } else if l.dock == p {
                    Tile::Dock
                } else {
                    Tile::Floor
                };
            }
        }
        l
    }

    #[inline]
    pub fn idx(&self, p: Pos) -> usize {
        ((p.z + 1) * (self.width + 2) + (p.x + 1)) as usize
    }

    #[inline]
    pub fn tile(&self, p: Pos) -> Tile {
        if p.x < -1 || p.z < -1 || p.x > self.width || p.z > self.height {
            return Tile::Blocked;
        }
        self.tiles[self.idx(p)]
    }

    pub fn cells(&self) -> usize {
        self.tiles.len()
    }
}

impl Cells for Layout {
    fn cells(&self) -> usize {
        self.tiles.len()
    }
    fn index(&self, p: Pos) -> usize {
        self.idx(p)
    }
}
