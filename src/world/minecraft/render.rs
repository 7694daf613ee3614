//! The minecraft arena as text, for `--render`, and as shapes, for the HTML replay.

use super::rules::Tile;
use super::sim::Minecraft;
use crate::world::grid::{Dir, Pos};
use crate::world::{Shape, AGENT};

impl Minecraft {
    /// The arena as text: `#` wall, `~` fire, `^>v<` the agent, `H` an awake hostile (`h` idle),
    /// `C` a cow, `T` a tree.
    pub fn draw(&self) -> String {
        let h = self.arena.half + 1;
        let mut s = String::with_capacity(((2 * h + 2) * (2 * h + 1)) as usize);
        for z in -h..=h {
            for x in -h..=h {
                let p = Pos::new(x, z);
                let c = if p == self.agent.pos {
                    match self.agent.facing {
                        Dir::North => '^',
                        Dir::East => '>',
                        Dir::South => 'v',
                        Dir::West => '<',
                    }
                } else if let Some(m) = self.hostiles.iter().find(|m| m.pos == p) {
                    if m.awake {
                        'H'
                    } else {
                        'h'
                    }
                } else if self.cows.iter().any(|m| m.pos == p) {
                    'C'
                } else if self.trees.iter().any(|t| t.pos == p) {
                    'T'
                } else {
                    match self.arena.tile(p) {
                        Tile::Wall => '#',
                        Tile::Fire => '~',
                        Tile::Floor => '.',
                    }
                };
                s.push(c);
            }
            s.push('\n');
        }
        s
    }

    /// Walls and fire: they do not move.
    pub fn draw_backdrop(&self, out: &mut Vec<Shape>) {
        let h = self.arena.half + 1;
        for z in -h..=h {
            for x in -h..=h {
                match self.arena.tile(Pos::new(x, z)) {
                    Tile::Wall => out.push(Shape::cell(x, z, "#555")),
                    Tile::Fire => out.push(Shape::cell(x, z, "#f60")),
                    Tile::Floor => {}
                }
            }
        }
    }

    /// Trees, cows, hostiles (red awake, pink idle) and the agent (blue).
    pub fn draw_shapes(&self, out: &mut Vec<Shape>) {
        for t in &self.trees {
            out.push(Shape::disc(t.pos.x, t.pos.z, "#2a2"));
        }
        for c in &self.cows {
            out.push(Shape::disc(c.pos.x, c.pos.z, "#8b5a2b"));
        }
        for m in &self.hostiles {
            out.push(Shape::disc(
                m.pos.x,
                m.pos.z,
                if m.awake { "#d00" } else { "#f9a" },
            ));
        }
        let a = self.agent.pos;
        out.push(Shape::cell(a.x, a.z, "#14f").labelled(AGENT));
    }
}
