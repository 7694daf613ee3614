//! What the minecraft agent senses: the sensor frame conditions read, and a learned policy's
//! observation.

use super::rules::{Kind, Tile, MAX_HEALTH, MAX_HUNGER, NO_ENTITY, VIEW_RANGE};
use super::sim::Minecraft;
use crate::world::grid::{Dir, Pos};

impl Minecraft {
    /// Recomputes the sensor frame (slot layout: dist[5], visible[5], has[4], count[4], health,
    /// hunger, attacked).
    pub(super) fn sense(&mut self) {
        let me = self.agent.pos;
        let arena = &self.arena;
        let fire_d = arena.fire_dist[arena.idx(me)];
        let mut s = std::mem::take(&mut self.sensors);
        for (i, k) in Kind::ALL.into_iter().enumerate() {
            let (d, vis) = if k == Kind::Fire {
                (
                    if fire_d.is_finite() {
                        fire_d as f64
                    } else {
                        NO_ENTITY
                    },
                    fire_d <= VIEW_RANGE,
                )
            } else {
                match self.nearest(k) {
                    Some((p, d)) => (d as f64, d <= VIEW_RANGE && arena.line_of_sight(me, p)),
                    None => (NO_ENTITY, false),
                }
            };
            s[i] = d;
            s[5 + i] = vis as u8 as f64;
        }
        let a = &self.agent;
        let counts = [
            (a.sword > 0) as u16,
            a.food,
            a.materials,
            a.crafting_table as u16,
        ];
        for (i, c) in counts.into_iter().enumerate() {
            s[10 + i] = (c > 0) as u8 as f64;
            s[14 + i] = c as f64;
        }
        s[18] = a.health as f64;
        s[19] = a.hunger as f64;
        s[20] = self.hostiles.iter().any(|m| m.awake) as u8 as f64;
        self.sensors = s;
    }

    /// The policies' observation, written into `out` (`VOCABULARY.observation_size` floats).
    /// `target` is the kind the learned action is about (its skill's argument).
    pub fn observation(&self, target: Kind, out: &mut [f32]) {
        let me = self.agent.pos;
        let f = self.agent.facing;
        // Rotate a world offset into the agent's frame: forward is +y, right is +x.
        let local = |dx: i32, dz: i32| -> (i32, i32) {
            match f {
                Dir::North => (dx, -dz),
                Dir::East => (dz, dx),
                Dir::South => (-dx, dz),
                Dir::West => (-dz, -dx),
            }
        };
        let mut w = 0;
        for k in [Kind::Fire, Kind::Hostile, target] {
            match self.nearest(k) {
                Some((p, d)) => {
                    let (rx, ry) = local(p.x - me.x, p.z - me.z);
                    let ang = (rx as f32).atan2(ry as f32);
                    out[w] = (d / 50.0).min(1.0);
                    out[w + 1] = (ang.cos() + 1.0) / 2.0;
                    out[w + 2] = (ang.sin() + 1.0) / 2.0;
                }
                None => {
                    out[w] = 1.0;
                    out[w + 1] = 0.5;
                    out[w + 2] = 0.5;
                }
            }
            w += 3;
        }
        let a = &self.agent;
        let hostile = self
            .hostiles
            .iter()
            .min_by(|x, y| x.pos.dist(me).total_cmp(&y.pos.dist(me)));
        out[9] = a.health / MAX_HEALTH;
        out[10] = hostile.map_or(0.0, |h| h.health / h.max_health);
        out[11] = hostile.is_some_and(|h| h.awake) as u8 as f32;
        out[12] = self.sensors[5 + target as usize] as f32;
        out[13] = a.hunger / MAX_HUNGER;
        out[14] = (a.food > 0) as u8 as f32;
        out[15] = (a.sword > 0) as u8 as f32;
        let mut i = 16;
        for gy in (-5..=5).rev() {
            for gx in -5..=5 {
                // Inverse of `local`: the world offset of local cell (gx, gy).
                let (dx, dz) = match f {
                    Dir::North => (gx, -gy),
                    Dir::East => (gy, gx),
                    Dir::South => (-gx, gy),
                    Dir::West => (-gy, -gx),
                };
                out[i] = match self.arena.tile(Pos::new(me.x + dx, me.z + dz)) {
                    Tile::Floor => 0.0,
                    Tile::Wall => 0.5,
                    Tile::Fire => 1.0,
                };
                i += 1;
            }
        }
    }

    /// What the observation spec (`observation.json`) reads: the agent, every fire tile and the
    /// hostiles and the learned action's target things in the orders `nearest` takes them (ties go
    /// to the first), whether the target is visible, and the 11x11 cells round the agent in the
    /// world's frame (rows z - 5 to z + 5, columns x - 5 to x + 5).
    pub fn observation_state(&self, target: Kind) -> serde_json::Value {
        use serde_json::json;
        let a = &self.agent;
        let h = self.arena.half + 1;
        let mut fire = Vec::new();
        for z in -h..=h {
            for x in -h..=h {
                if self.arena.tile(Pos::new(x, z)) == Tile::Fire {
                    fire.push([x, z]);
                }
            }
        }
        let things: Vec<[i32; 2]> = match target {
            Kind::Fire => fire.clone(),
            Kind::Hostile => self.hostiles.iter().map(|m| [m.pos.x, m.pos.z]).collect(),
            Kind::Cow => self.cows.iter().map(|m| [m.pos.x, m.pos.z]).collect(),
            Kind::Apple => (self.trees.iter().filter(|t| t.apples > 0))
                .map(|t| [t.pos.x, t.pos.z])
                .collect(),
            Kind::Tree => self.trees.iter().map(|t| [t.pos.x, t.pos.z]).collect(),
        };
        let cells: Vec<Vec<&str>> = (-5..=5)
            .map(|dz| {
                (-5..=5)
                    .map(
                        |dx| match self.arena.tile(Pos::new(a.pos.x + dx, a.pos.z + dz)) {
                            Tile::Floor => "floor",
                            Tile::Wall => "wall",
                            Tile::Fire => "fire",
                        },
                    )
                    .collect()
            })
            .collect();
        let facing = match a.facing {
            Dir::North => "north",
            Dir::East => "east",
            Dir::South => "south",
            Dir::West => "west",
        };
        json!({
            "agent": {
                "x": a.pos.x, "z": a.pos.z, "facing": facing, "health": a.health,
                "hunger": a.hunger, "food": a.food, "sword": a.sword,
            },
            "fire": fire,
            "hostile": self.hostiles.iter().map(|m| json!({
                "x": m.pos.x, "z": m.pos.z, "health": m.health, "max_health": m.max_health,
                "awake": m.awake,
            })).collect::<Vec<_>>(),
            "target": things,
            "target_visible": self.sensors[5 + target as usize] != 0.0,
            "cells": cells,
        })
    }
}
