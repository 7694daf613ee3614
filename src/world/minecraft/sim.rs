//! The minecraft world's dynamics: one `step` per tick, deterministic given the seed.
//! Rules and numbers are listed in `docs/minecraft-world.md`; the constants below are the source.

use super::scenario::{Facing, FireShape, Range, Scenario};
use std::sync::Arc;

pub const MAX_HEALTH: f32 = 20.0;
pub const MAX_HUNGER: f32 = 20.0;
/// Hunger grows by one point every this many ticks.
pub const HUNGER_TICKS: f32 = 300.0;
pub const FIRE_DAMAGE_ON: f32 = 0.5;
pub const FIRE_DAMAGE_NEXT_TO: f32 = 0.1;
pub const HOSTILE_HEALTH: f32 = 80.0;
pub const HOSTILE_DAMAGE: f32 = 0.5;
pub const HOSTILE_COOLDOWN: u16 = 20;
/// An awake hostile steps with probability 1 / HOSTILE_MOVE_EVERY each tick.
pub const HOSTILE_MOVE_EVERY: u32 = 2;
pub const KNOCKBACK: i32 = 2;
/// How many steps of the shortest way round a hostile blocked by fire or walls plans at once.
pub const DETOUR_TICKS: u8 = 10;
/// A hostile wakes when the agent comes this close (Euclidean, cells) in line of sight.
pub const AGGRO_RADIUS: f32 = 7.0;
pub const COW_HEALTH: f32 = 10.0;
/// A cow takes a random step with probability 1 / COW_WANDER each tick.
pub const COW_WANDER: u32 = 8;
pub const SWORD_DAMAGE: f32 = 5.0;
pub const FIST_DAMAGE: f32 = 1.0;
pub const SWORD_DURABILITY: u16 = 100;
pub const ATTACK_COOLDOWN: u16 = 10;
pub const VIEW_RANGE: f32 = 40.0;
/// Eating one food removes this much hunger.
pub const FOOD_VALUE: f32 = 10.0;
pub const MATERIALS_PER_CRAFT: u16 = 3;
/// Reported by `dist(kind)` when no entity of the kind exists.
pub const NO_ENTITY: f64 = 1000.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tile {
    Floor,
    Wall,
    Fire,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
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
    fn from_facing(f: Facing, rng: &mut Rng) -> Dir {
        match f {
            Facing::North => Dir::North,
            Facing::East => Dir::East,
            Facing::South => Dir::South,
            Facing::West => Dir::West,
            Facing::Any => Dir::ALL[rng.below(4) as usize],
        }
    }
}

/// What the agent does this tick: a primitive (the policies' action space) or an interaction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    TurnLeft,
    TurnRight,
    Forward,
    Backward,
    Stay,
    Attack,
    Eat,
    Craft(Item),
    /// Take an apple from an adjacent tree.
    Pick,
    /// Collect one material from an adjacent tree.
    Gather,
}

impl Control {
    /// The policies' Discrete(6) action space, in the vocabulary's order.
    pub const PRIMITIVES: [Control; 6] = [
        Control::TurnLeft,
        Control::TurnRight,
        Control::Forward,
        Control::Backward,
        Control::Stay,
        Control::Attack,
    ];
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Item {
    Sword,
    Food,
    Materials,
    CraftingTable,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Fire,
    Hostile,
    Cow,
    Apple,
    Tree,
}

impl Kind {
    /// In the vocabulary's entity order.
    pub const ALL: [Kind; 5] = [
        Kind::Fire,
        Kind::Hostile,
        Kind::Cow,
        Kind::Apple,
        Kind::Tree,
    ];
}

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
        // Multi-source BFS from the safe cells, through anything but walls.
        let n = a.tiles.len();
        a.to_safety = vec![u16::MAX; n];
        let mut queue = std::collections::VecDeque::new();
        let interior: Vec<Pos> = a.cells().collect();
        for p in interior {
            if a.fire_dist[a.idx(p)] > 1.5 {
                let i = a.idx(p);
                a.to_safety[i] = 0;
                queue.push_back(p);
            }
        }
        while let Some(p) = queue.pop_front() {
            let d = a.to_safety[a.idx(p)];
            for dir in Dir::ALL {
                let q = p.step(dir);
                let i = a.idx(q);
                if a.tiles[i] != Tile::Wall && a.to_safety[i] == u16::MAX {
                    a.to_safety[i] = d + 1;
                    queue.push_back(q);
                }
            }
        }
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

#[derive(Clone, Debug)]
pub struct Mob {
    pub pos: Pos,
    pub health: f32,
    /// The health it started with (scenarios may make hostiles tougher).
    pub max_health: f32,
    pub awake: bool,
    pub cooldown: u16,
    /// The rest of a planned way round an obstacle, next step last.
    pub path: Vec<Pos>,
}

#[derive(Clone, Debug)]
pub struct AppleTree {
    pub pos: Pos,
    pub apples: u8,
}

#[derive(Clone, Debug)]
pub struct Agent {
    pub pos: Pos,
    pub facing: Dir,
    pub health: f32,
    pub hunger: f32,
    /// Remaining uses; 0 means no sword.
    pub sword: u16,
    pub food: u16,
    pub materials: u16,
    pub crafting_table: bool,
    pub cooldown: u16,
}

/// Why an episode ended, when it has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Died,
}

/// Small, fast, seedable generator (SplitMix64): the world's only source of randomness.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: u32) -> u32 {
        (((self.next_u64() >> 32) * n as u64) >> 32) as u32
    }
    pub fn range(&mut self, r: Range) -> i32 {
        r.0 + self.below((r.1 - r.0 + 1) as u32) as i32
    }
}

#[derive(Clone, Debug)]
pub struct World {
    pub arena: Arc<Arena>,
    pub agent: Agent,
    pub hostiles: Vec<Mob>,
    pub cows: Vec<Mob>,
    pub trees: Vec<AppleTree>,
    pub tick: u32,
    pub rng: Rng,
    pub outcome: Option<Outcome>,
    /// Index of the waypoint `explore()` is heading for.
    pub explore_target: usize,
    /// Damage the agent dealt to hostiles during the last step.
    pub damage_dealt: f32,
    sensors: Vec<f64>,
    /// Reused breadth-first-search buffers.
    scratch: (Vec<u16>, std::collections::VecDeque<Pos>),
}

impl World {
    /// A fresh episode of `scenario` on `arena` (built from it), with starts drawn from `seed`.
    pub fn new(scenario: &Scenario, arena: Arc<Arena>, seed: u64) -> World {
        let mut rng = Rng::new(seed);
        let a = &scenario.agent;
        let mut taken: Vec<Pos> = Vec::new();
        let place = |rng: &mut Rng, x: Range, z: Range, taken: &mut Vec<Pos>| {
            // Redraw a few times to avoid stacking entities; fall back to the last draw.
            let mut p = Pos::new(rng.range(x), rng.range(z));
            for _ in 0..16 {
                if !taken.contains(&p) {
                    break;
                }
                p = Pos::new(rng.range(x), rng.range(z));
            }
            taken.push(p);
            p
        };
        let agent_pos = place(&mut rng, a.x, a.z, &mut taken);
        let facing = Dir::from_facing(a.facing, &mut rng);
        let agent = Agent {
            pos: agent_pos,
            facing,
            health: a.health,
            hunger: a.hunger,
            sword: if a.sword { SWORD_DURABILITY } else { 0 },
            food: a.food,
            materials: a.materials,
            crafting_table: a.crafting_table,
            cooldown: 0,
        };
        let hostiles = scenario
            .hostiles
            .iter()
            .map(|h| Mob {
                pos: place(&mut rng, h.x, h.z, &mut taken),
                health: h.health,
                max_health: h.health,
                awake: h.awake,
                cooldown: HOSTILE_COOLDOWN / 2,
                path: Vec::new(),
            })
            .collect();
        let cows = scenario
            .cows
            .iter()
            .map(|c| Mob {
                pos: place(&mut rng, c.x, c.z, &mut taken),
                health: COW_HEALTH,
                max_health: COW_HEALTH,
                awake: false,
                cooldown: 0,
                path: Vec::new(),
            })
            .collect();
        let trees = scenario
            .trees
            .iter()
            .map(|t| AppleTree {
                pos: place(&mut rng, t.x, t.z, &mut taken),
                apples: t.apples,
            })
            .collect();
        let mut w = World {
            arena,
            agent,
            hostiles,
            cows,
            trees,
            tick: 0,
            rng,
            outcome: None,
            explore_target: 0,
            damage_dealt: 0.0,
            sensors: vec![0.0; super::VOCABULARY.slot_count()],
            scratch: Default::default(),
        };
        w.sense();
        w
    }

    /// The sensor frame conditions read, laid out as the vocabulary's slots.
    #[inline]
    pub fn sensors(&self) -> &[f64] {
        &self.sensors
    }

    fn blocked(&self, p: Pos) -> bool {
        self.arena.tile(p) == Tile::Wall
            || self.hostiles.iter().any(|m| m.pos == p)
            || self.cows.iter().any(|m| m.pos == p)
            || self.trees.iter().any(|t| t.pos == p)
    }

    /// Advances the world by one tick under the agent's control.
    pub fn step(&mut self, c: Control) {
        if self.outcome.is_some() {
            return;
        }
        self.damage_dealt = 0.0;
        self.agent_acts(c);
        self.hostiles_act();
        self.cows_act();
        let ag = &mut self.agent;
        let i = self.arena.idx(ag.pos);
        if self.arena.tiles[i] == Tile::Fire {
            ag.health -= FIRE_DAMAGE_ON;
        } else if self.arena.fire_dist[i] < 1.5 {
            ag.health -= FIRE_DAMAGE_NEXT_TO;
        }
        ag.hunger = (ag.hunger + 1.0 / HUNGER_TICKS).min(MAX_HUNGER);
        ag.cooldown = ag.cooldown.saturating_sub(1);
        if ag.health <= 0.0 {
            ag.health = 0.0;
            self.outcome = Some(Outcome::Died);
        }
        self.tick += 1;
        self.sense();
    }

    fn agent_acts(&mut self, c: Control) {
        let ag = self.agent.clone();
        match c {
            Control::TurnLeft => self.agent.facing = ag.facing.left(),
            Control::TurnRight => self.agent.facing = ag.facing.right(),
            Control::Forward | Control::Backward => {
                let d = if c == Control::Forward {
                    ag.facing
                } else {
                    ag.facing.back()
                };
                let to = ag.pos.step(d);
                if !self.blocked(to) {
                    self.agent.pos = to;
                }
            }
            Control::Stay => {}
            Control::Attack => {
                if ag.cooldown > 0 {
                    return;
                }
                self.agent.cooldown = ATTACK_COOLDOWN;
                let at = ag.pos.step(ag.facing);
                let dmg = if ag.sword > 0 {
                    SWORD_DAMAGE
                } else {
                    FIST_DAMAGE
                };
                let mut hit = false;
                if let Some(i) = self.hostiles.iter().position(|m| m.pos == at) {
                    let m = &mut self.hostiles[i];
                    m.health -= dmg;
                    m.awake = true;
                    self.damage_dealt += dmg;
                    hit = true;
                    if m.health <= 0.0 {
                        self.hostiles.remove(i);
                    }
                } else if let Some(i) = self.cows.iter().position(|m| m.pos == at) {
                    let m = &mut self.cows[i];
                    m.health -= dmg;
                    hit = true;
                    if m.health <= 0.0 {
                        self.cows.remove(i);
                        // The cow's drop is picked up at once.
                        self.agent.food += 1;
                    }
                }
                if hit && ag.sword > 0 {
                    self.agent.sword -= 1;
                }
            }
            Control::Eat => {
                if ag.food > 0 {
                    self.agent.food -= 1;
                    self.agent.hunger = (ag.hunger - FOOD_VALUE).max(0.0);
                }
            }
            Control::Craft(item) => {
                let a = &mut self.agent;
                match item {
                    Item::Sword if a.materials >= MATERIALS_PER_CRAFT && a.crafting_table => {
                        a.materials -= MATERIALS_PER_CRAFT;
                        a.sword = SWORD_DURABILITY;
                    }
                    Item::CraftingTable if a.materials >= MATERIALS_PER_CRAFT => {
                        a.materials -= MATERIALS_PER_CRAFT;
                        a.crafting_table = true;
                    }
                    _ => {}
                }
            }
            Control::Pick => {
                if let Some(t) = self
                    .trees
                    .iter_mut()
                    .find(|t| t.apples > 0 && t.pos.manhattan(ag.pos) == 1)
                {
                    t.apples -= 1;
                    self.agent.food += 1;
                }
            }
            Control::Gather => {
                if self.trees.iter().any(|t| t.pos.manhattan(ag.pos) == 1) {
                    self.agent.materials += 1;
                }
            }
        }
    }

    fn hostiles_act(&mut self) {
        let me = self.agent.pos;
        for i in 0..self.hostiles.len() {
            let m = self.hostiles[i].clone();
            if !m.awake {
                if m.pos.dist(me) <= AGGRO_RADIUS && self.arena.line_of_sight(m.pos, me) {
                    self.hostiles[i].awake = true;
                }
                continue;
            }
            let cooldown = m.cooldown.saturating_sub(1);
            self.hostiles[i].cooldown = cooldown;
            if m.pos.manhattan(me) == 1 {
                if cooldown == 0 {
                    self.hostiles[i].cooldown = HOSTILE_COOLDOWN;
                    self.agent.health -= HOSTILE_DAMAGE;
                    self.knock_back(m.pos);
                }
                continue;
            }
            // Half the agent's speed on average, so an agent cornered against fire can slip away; at
            // random, so that no rhythm of the agent's can lock a hostile in place.
            if self.rng.below(HOSTILE_MOVE_EVERY) != 0 {
                continue;
            }
            // Greedy chase along the longer axis first; when fire or walls block both greedy
            // steps, the shortest way round (breadth-first, avoiding fire).
            let (dx, dz) = (me.x - m.pos.x, me.z - m.pos.z);
            let ax = Pos::new(m.pos.x + dx.signum(), m.pos.z);
            let az = Pos::new(m.pos.x, m.pos.z + dz.signum());
            let order = if dx.abs() >= dz.abs() {
                [ax, az]
            } else {
                [az, ax]
            };
            // A detour follows a planned shortest way round for up to DETOUR_TICKS, so that greedy
            // steps do not lead straight back, and the search runs once per detour.
            let free =
                |w: &World, to: Pos| to != me && w.arena.tile(to) == Tile::Floor && !w.blocked(to);
            let planned = m.path.last().copied().filter(|&to| free(self, to));
            let step = match planned {
                Some(to) => {
                    self.hostiles[i].path.pop();
                    Some(to)
                }
                None => {
                    let greedy = order.into_iter().find(|&to| to != m.pos && free(self, to));
                    match greedy {
                        Some(to) if m.path.is_empty() => Some(to),
                        _ => {
                            let mut path = self.hostile_detour(m.pos);
                            let first = path.pop();
                            self.hostiles[i].path = path;
                            first
                        }
                    }
                }
            };
            if let Some(to) = step {
                self.hostiles[i].pos = to;
            }
        }
    }

    /// First step of a shortest fire-free path from `from` to a cell next to the agent.
    /// Up to DETOUR_TICKS steps of a shortest fire-free way from `from` towards the agent, next step last.
    fn hostile_detour(&mut self, from: Pos) -> Vec<Pos> {
        let (mut dist, mut queue) = std::mem::take(&mut self.scratch);
        let step = self.detour_step(from, &mut dist, &mut queue);
        self.scratch = (dist, queue);
        step
    }

    fn detour_step(
        &self,
        from: Pos,
        dist: &mut Vec<u16>,
        queue: &mut std::collections::VecDeque<Pos>,
    ) -> Vec<Pos> {
        let a = &self.arena;
        let me = self.agent.pos;
        dist.clear();
        dist.resize(a.tiles.len(), u16::MAX);
        queue.clear();
        dist[a.idx(me)] = 0;
        queue.push_back(me);
        while let Some(p) = queue.pop_front() {
            if p == from {
                break;
            }
            let d = dist[a.idx(p)];
            for dir in Dir::ALL {
                let q = p.step(dir);
                let passable = q == from || (a.tile(q) == Tile::Floor && !self.blocked(q));
                if passable && dist[a.idx(q)] == u16::MAX {
                    dist[a.idx(q)] = d + 1;
                    queue.push_back(q);
                }
            }
        }
        let mut path = Vec::new();
        let mut at = from;
        while path.len() < DETOUR_TICKS as usize {
            let here = dist[a.idx(at)];
            let next = Dir::ALL
                .into_iter()
                .map(|d| at.step(d))
                .filter(|&q| {
                    q != me && dist[a.idx(q)] < here && a.tile(q) == Tile::Floor && !self.blocked(q)
                })
                .min_by_key(|&q| dist[a.idx(q)]);
            match next {
                Some(q) => {
                    path.push(q);
                    at = q;
                }
                None => break,
            }
        }
        path.reverse();
        path
    }

    /// Pushes the agent up to `KNOCKBACK` cells away from `from` along the dominant axis; walls stop it,
    /// fire does not.
    fn knock_back(&mut self, from: Pos) {
        let me = self.agent.pos;
        let (dx, dz) = (me.x - from.x, me.z - from.z);
        let d = if dx.abs() >= dz.abs() {
            if dx >= 0 {
                Dir::East
            } else {
                Dir::West
            }
        } else if dz >= 0 {
            Dir::South
        } else {
            Dir::North
        };
        for _ in 0..KNOCKBACK {
            let to = self.agent.pos.step(d);
            if self.blocked(to) {
                break;
            }
            self.agent.pos = to;
        }
    }

    fn cows_act(&mut self) {
        for i in 0..self.cows.len() {
            if self.rng.below(COW_WANDER) != 0 {
                continue;
            }
            let d = Dir::ALL[self.rng.below(4) as usize];
            let to = self.cows[i].pos.step(d);
            if self.arena.tile(to) == Tile::Floor && !self.blocked(to) && to != self.agent.pos {
                self.cows[i].pos = to;
            }
        }
    }

    /// The nearest entity of a kind and its distance (Euclidean, cells).
    pub fn nearest(&self, k: Kind) -> Option<(Pos, f32)> {
        let me = self.agent.pos;
        let best = |it: &mut dyn Iterator<Item = Pos>| {
            it.map(|p| (p, p.dist(me)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
        };
        match k {
            Kind::Fire => {
                let d = self.arena.fire_dist[self.arena.idx(me)];
                d.is_finite().then(|| (self.nearest_fire_tile(), d))
            }
            Kind::Hostile => best(&mut self.hostiles.iter().map(|m| m.pos)),
            Kind::Cow => best(&mut self.cows.iter().map(|m| m.pos)),
            Kind::Apple => best(&mut self.trees.iter().filter(|t| t.apples > 0).map(|t| t.pos)),
            Kind::Tree => best(&mut self.trees.iter().map(|t| t.pos)),
        }
    }

    fn nearest_fire_tile(&self) -> Pos {
        let me = self.agent.pos;
        let d = self.arena.fire_dist[self.arena.idx(me)];
        let r = d.ceil() as i32;
        for z in -r..=r {
            for x in -r..=r {
                let p = Pos::new(me.x + x, me.z + z);
                if self.arena.tile(p) == Tile::Fire && (p.dist(me) - d).abs() < 1e-4 {
                    return p;
                }
            }
        }
        me
    }

    /// Recomputes the sensor frame (slot layout: dist[5], visible[5], has[4], count[4], health,
    /// hunger, attacked).
    fn sense(&mut self) {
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
    pub fn observe(&self, target: Kind, out: &mut [f32]) {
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
}

impl World {
    /// The arena as text: `#` wall, `~` fire, `^>v<` the agent, `H` an awake hostile (`h` idle),
    /// `C` a cow, `T` a tree.
    pub fn render(&self) -> String {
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
