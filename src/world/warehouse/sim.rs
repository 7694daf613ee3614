//! The warehouse's dynamics and senses: one `advance` per tick, deterministic given the seed; the
//! sensor frame and a learned policy's observation.

use super::layout::Layout;
use super::rules::*;
use super::scenario::{Range, Scenario};
use crate::rng::Rng;
use crate::world::grid::{Occupancy, Pos, Router};
use std::sync::Arc;

/// A person walking their route back and forth.
#[derive(Clone, Debug)]
pub struct Person {
    /// The route's cells in order.
    pub path: Arc<Vec<Pos>>,
    /// Where on the path they are, and which way they walk (+1 or -1).
    pub at: usize,
    pub dir: i32,
}

impl Person {
    pub fn pos(&self) -> Pos {
        self.path[self.at]
    }

    /// The cell they step to next (turning round at either end).
    fn next_index(&self) -> (usize, i32) {
        let last = self.path.len() - 1;
        let dir = match (self.at, self.dir) {
            (0, -1) => 1,
            (a, 1) if a == last => -1,
            (_, d) => d,
        };
        ((self.at as i32 + dir) as usize, dir)
    }

    pub fn next(&self) -> Pos {
        self.path[self.next_index().0]
    }
}

#[derive(Clone, Debug)]
pub struct Robot {
    pub pos: Pos,
    pub battery: f32,
    pub carrying: bool,
    pub delivered: u16,
    /// The safety controller refused the last move.
    pub halted: bool,
}

#[derive(Clone, Debug)]
pub struct Warehouse {
    pub layout: Arc<Layout>,
    pub robot: Robot,
    pub people: Vec<Person>,
    /// Shelf cells holding a package.
    pub packages: Vec<Pos>,
    pub tick: u32,
    pub rng: Rng,
    pub outcome: Option<Outcome>,
    pub(super) sensors: Vec<f64>,
    /// Reused search buffers.
    pub(super) router: Router,
    /// Per floor cell, whether a person stands there, while a search runs (else all false).
    pub(super) people_at: Occupancy,
}

fn draw(rng: &mut Rng, x: Range, z: Range) -> Pos {
    Pos::new(rng.between(x.0, x.1), rng.between(z.0, z.1))
}

/// The cells of a route's legs, in walking order.
fn route_cells(points: &[super::scenario::Cell]) -> Vec<Pos> {
    let mut cells = vec![Pos::new(points[0].x, points[0].z)];
    for leg in points.windows(2) {
        let (mut at, to) = (Pos::new(leg[0].x, leg[0].z), Pos::new(leg[1].x, leg[1].z));
        while at != to {
            at = Pos::new(at.x + (to.x - at.x).signum(), at.z + (to.z - at.z).signum());
            cells.push(at);
        }
    }
    cells
}

impl Warehouse {
    /// A fresh episode of `scenario` on `layout` (built from it), with starts drawn from `seed`.
    pub fn new(scenario: &Scenario, layout: Arc<Layout>, seed: u64) -> Warehouse {
        let mut rng = Rng::new(seed);
        let r = &scenario.robot;
        let pos = draw(&mut rng, r.x, r.z);
        let battery = rng.between(r.battery.0, r.battery.1) as f32;
        let mut packages = Vec::new();
        for p in &scenario.packages {
            let at = draw(&mut rng, p.x, p.z);
            if !packages.contains(&at) {
                packages.push(at);
            }
        }
        let people = scenario
            .people
            .iter()
            .map(|route| {
                let path = Arc::new(route_cells(&route.points));
                let mut at = rng.below(path.len() as u32) as usize;
                // Nobody starts on the robot.
                if path[at] == pos {
                    at = (at + 1) % path.len();
                }
                let dir = if rng.below(2) == 0 { 1 } else { -1 };
                Person { path, at, dir }
            })
            .collect();
        let mut w = Warehouse {
            layout,
            robot: Robot {
                pos,
                battery,
                carrying: r.carrying,
                delivered: 0,
                halted: false,
            },
            people,
            packages,
            tick: 0,
            rng,
            outcome: None,
            sensors: vec![0.0; super::vocabulary::VOCABULARY.slot_count()],
            router: Router::default(),
            people_at: Occupancy::default(),
        };
        w.sense();
        w
    }

    /// A cell the robot may enter: on the floor, not a shelf, nobody standing there.
    pub fn free(&self, p: Pos) -> bool {
        self.layout.tile(p) != Tile::Blocked && !self.people.iter().any(|h| h.pos() == p)
    }

    /// Distance from `p` to the nearest person (`f32::INFINITY` if nobody is about).
    pub fn person_dist(&self, p: Pos) -> f32 {
        self.people
            .iter()
            .map(|h| h.pos().dist(p))
            .fold(f32::INFINITY, f32::min)
    }

    /// Whether the safety controller lets the robot move to `to`: always outside the safety radius,
    /// within it only farther from the nearest person.
    pub fn safe_move(&self, to: Pos) -> bool {
        let now = self.person_dist(self.robot.pos);
        now > SAFETY_RADIUS || self.person_dist(to) > now
    }

    /// Shelf cells with a package next to the robot (4-neighbours).
    pub fn package_next_to(&self) -> Option<usize> {
        let me = self.robot.pos;
        self.packages.iter().position(|p| p.manhattan(me) == 1)
    }

    pub fn in_zone(&self) -> bool {
        self.layout.tile(self.robot.pos) == Tile::Zone
    }

    /// The cells of a place: where people stand, shelves with packages, the dock, the zone.
    pub fn cells_of(&self, place: Place) -> Vec<Pos> {
        match place {
            Place::Person => self.people.iter().map(Person::pos).collect(),
            Place::Package => self.packages.clone(),
            Place::Dock => vec![self.layout.dock],
            Place::Zone => self.layout.zone.clone(),
        }
    }

    /// The nearest cell of a place and its distance (Euclidean, cells).
    pub fn nearest(&self, place: Place) -> Option<(Pos, f32)> {
        let me = self.robot.pos;
        let near = |it: &mut dyn Iterator<Item = Pos>| {
            it.map(|p| (p, p.dist(me)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
        };
        match place {
            Place::Person => near(&mut self.people.iter().map(Person::pos)),
            Place::Package => near(&mut self.packages.iter().copied()),
            Place::Dock => near(&mut std::iter::once(self.layout.dock)),
            Place::Zone => near(&mut self.layout.zone.iter().copied()),
        }
    }

    /// Advances the warehouse by one tick under the robot's control.
    pub fn advance(&mut self, c: Control) {
        if self.outcome.is_some() {
            return;
        }
        let r = &mut self.robot;
        r.halted = false;
        match c {
            Control::Move(d) => {
                let to = r.pos.step(d);
                if self.free(to) {
                    if self.safe_move(to) {
                        self.robot.pos = to;
                        self.robot.battery -= MOVE_DRAIN;
                    } else {
                        self.robot.halted = true;
                    }
                }
            }
            Control::Stay => {}
            Control::Pick => {
                if !self.robot.carrying {
                    if let Some(i) = self.package_next_to() {
                        self.packages.remove(i);
                        self.robot.carrying = true;
                    }
                }
            }
            Control::Drop => {
                if self.robot.carrying && self.in_zone() {
                    self.robot.carrying = false;
                    self.robot.delivered += 1;
                }
            }
            Control::Charge => {
                if self.robot.pos == self.layout.dock {
                    self.robot.battery = (self.robot.battery + CHARGE_PER_TICK).min(FULL_BATTERY);
                }
            }
        }
        self.robot.battery -= IDLE_DRAIN;
        self.people_walk();
        if self.robot.battery <= 0.0 {
            self.robot.battery = 0.0;
            self.outcome = Some(Outcome::Stranded);
        }
        self.tick += 1;
        self.sense();
    }

    fn people_walk(&mut self) {
        let me = self.robot.pos;
        for i in 0..self.people.len() {
            if self.rng.below(PERSON_MOVE_EVERY) != 0 {
                continue;
            }
            let h = &mut self.people[i];
            let (next, dir) = h.next_index();
            // People wait for a robot in their way; they pass each other.
            if h.path[next] != me {
                h.at = next;
                h.dir = dir;
            }
        }
    }

    /// Recomputes the sensor frame (slot layout: dist[4], at[4], battery, carrying, delivered,
    /// halted).
    pub(super) fn sense(&mut self) {
        let mut s = std::mem::take(&mut self.sensors);
        let me = self.robot.pos;
        for (i, place) in Place::ALL.into_iter().enumerate() {
            s[i] = self.nearest(place).map_or(NONE, |(_, d)| d as f64);
            s[4 + i] = match place {
                Place::Person => self.people.iter().any(|h| h.pos().manhattan(me) <= 1),
                Place::Package => self.package_next_to().is_some(),
                Place::Dock => me == self.layout.dock,
                Place::Zone => self.in_zone(),
            } as u8 as f64;
        }
        s[8] = self.robot.battery as f64;
        s[9] = self.robot.carrying as u8 as f64;
        s[10] = self.robot.delivered as f64;
        s[11] = self.robot.halted as u8 as f64;
        self.sensors = s;
    }

    /// The policies' observation (`VOCABULARY.observation_size` floats); `target` is the place the
    /// learned action is about (its skill's argument).
    pub fn observation(&self, target: Place, out: &mut [f32]) {
        let me = self.robot.pos;
        let rel = |p: Pos, scale: f32, out: &mut [f32]| {
            out[0] = ((p.x - me.x) as f32 / scale).clamp(-1.0, 1.0);
            out[1] = ((p.z - me.z) as f32 / scale).clamp(-1.0, 1.0);
            out[2] = (p.dist(me) / scale).min(1.0);
        };
        let mut by_dist: Vec<&Person> = self.people.iter().collect();
        by_dist.sort_by(|a, b| a.pos().dist(me).total_cmp(&b.pos().dist(me)));
        for k in 0..2 {
            let o = &mut out[5 * k..5 * k + 5];
            match by_dist.get(k) {
                Some(h) => {
                    rel(h.pos(), 15.0, o);
                    let n = h.next();
                    o[3] = (n.x - h.pos().x) as f32;
                    o[4] = (n.z - h.pos().z) as f32;
                }
                None => o.copy_from_slice(&[0.0, 0.0, 1.0, 0.0, 0.0]),
            }
        }
        for (k, place) in [target, Place::Dock].into_iter().enumerate() {
            let o = &mut out[10 + 3 * k..13 + 3 * k];
            match self.nearest(place) {
                Some((p, _)) => rel(p, 30.0, o),
                None => o.copy_from_slice(&[0.0, 0.0, 1.0]),
            }
        }
        out[16] = self.robot.battery / FULL_BATTERY;
        out[17] = self.robot.carrying as u8 as f32;
        out[18] = self.robot.halted as u8 as f32;
        out[19] = (self.person_dist(me) <= SAFETY_RADIUS) as u8 as f32;
        let mut i = 20;
        for dz in -GRID..=GRID {
            for dx in -GRID..=GRID {
                let p = Pos::new(me.x + dx, me.z + dz);
                out[i] = if self.people.iter().any(|h| h.pos() == p) {
                    1.0
                } else if self.layout.tile(p) == Tile::Blocked {
                    0.5
                } else {
                    0.0
                };
                i += 1;
            }
        }
    }

    /// The floor as text: `#` wall or shelf, `P` a shelf with a package, `D` the dock, `:` the zone,
    /// `@` a person, `R` the robot (`r` carrying).
    pub fn draw(&self) -> String {
        let l = &self.layout;
        let mut s = String::new();
        for z in -1..=l.height {
            for x in -1..=l.width {
                let p = Pos::new(x, z);
                s.push(if p == self.robot.pos {
                    if self.robot.carrying {
                        'r'
                    } else {
                        'R'
                    }
                } else if self.people.iter().any(|h| h.pos() == p) {
                    '@'
                } else if self.packages.contains(&p) {
                    'P'
                } else {
                    match l.tile(p) {
                        Tile::Blocked => '#',
                        Tile::Zone => ':',
                        Tile::Dock => 'D',
                        Tile::Floor => '.',
                    }
                });
            }
            s.push('\n');
        }
        s
    }

    /// What the observation spec (`observation.json`) reads: the robot, the people (each with
    /// the cell they step to next) in the world's order, the learned action's target places and
    /// the dock in the orders `nearest` takes them (ties go to the first), and the 7x7 cells round
    /// the robot in the world's frame (rows z - 3 to z + 3, columns x - 3 to x + 3).
    pub fn observation_state(&self, target: Place) -> serde_json::Value {
        use serde_json::json;
        let r = &self.robot;
        let places = |p: Place| -> Vec<[i32; 2]> {
            match p {
                Place::Person => self.people.iter().map(|h| [h.pos().x, h.pos().z]).collect(),
                Place::Package => self.packages.iter().map(|p| [p.x, p.z]).collect(),
                Place::Dock => vec![[self.layout.dock.x, self.layout.dock.z]],
                Place::Zone => self.layout.zone.iter().map(|p| [p.x, p.z]).collect(),
            }
        };
        let cells: Vec<Vec<&str>> = (-GRID..=GRID)
            .map(|dz| {
                (-GRID..=GRID)
                    .map(
                        |dx| match self.layout.tile(Pos::new(r.pos.x + dx, r.pos.z + dz)) {
                            Tile::Blocked => "blocked",
                            _ => "floor",
                        },
                    )
                    .collect()
            })
            .collect();
        json!({
            "robot": {
                "x": r.pos.x, "z": r.pos.z, "battery": r.battery, "carrying": r.carrying,
                "halted": r.halted,
            },
            "people": self.people.iter().map(|h| {
                let (p, n) = (h.pos(), h.next());
                json!({"x": p.x, "z": p.z, "next_x": n.x, "next_z": n.z})
            }).collect::<Vec<_>>(),
            "target": places(target),
            "dock": places(Place::Dock),
            "cells": cells,
        })
    }

    /// Walls and shelves, the dock and the zone: they do not move.
    pub fn draw_backdrop(&self, out: &mut Vec<crate::world::Shape>) {
        use crate::world::Shape;
        let l = &self.layout;
        for z in -1..=l.height {
            for x in -1..=l.width {
                match l.tile(Pos::new(x, z)) {
                    Tile::Blocked => out.push(Shape::cell(x, z, "#555")),
                    Tile::Zone => out.push(Shape::cell(x, z, "#9e9")),
                    Tile::Dock => out.push(Shape::cell(x, z, "#fd6")),
                    Tile::Floor => {}
                }
            }
        }
    }

    /// Packages on their shelves, people (red) and the robot (blue, dark when carrying).
    pub fn draw_shapes(&self, out: &mut Vec<crate::world::Shape>) {
        use crate::world::{Shape, AGENT};
        for p in &self.packages {
            out.push(Shape::disc(p.x, p.z, "#a60"));
        }
        for h in &self.people {
            let p = h.pos();
            out.push(Shape::disc(p.x, p.z, "#d00"));
        }
        let r = self.robot.pos;
        let fill = if self.robot.carrying { "#028" } else { "#14f" };
        out.push(Shape::cell(r.x, r.z, fill).labelled(AGENT));
    }
}

/// The observation's local grid reaches this many cells each way (a 7x7 grid).
pub const GRID: i32 = 3;
