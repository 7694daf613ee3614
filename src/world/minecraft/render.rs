//! The minecraft arena as text, for `--render`.

use super::rules::Tile;
use super::sim::Minecraft;
use crate::world::grid::{Dir, Pos};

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
}
