//! The minecraft world's dynamics: one `step` per tick, deterministic given the seed.

use super::arena::Arena;
use super::rules::*;
use super::scenario::{Facing, Range, Scenario};
use crate::rng::Rng;
use crate::world::grid::{Dir, Occupancy, Pos, Router};
use std::sync::Arc;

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

#[derive(Clone, Debug)]
pub struct Minecraft {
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
    pub(super) sensors: Vec<f64>,
    /// Reused search buffers.
    router: Router,
    /// Per arena cell, whether an entity stands there, while a search runs (else all false): one
    /// lookup instead of a scan of every entity for each cell the search enters.
    occupied: Occupancy,
}

impl Minecraft {
    /// A fresh episode of `scenario` on `arena` (built from it), with starts drawn from `seed`.
    pub fn new(scenario: &Scenario, arena: Arc<Arena>, seed: u64) -> Minecraft {
        let mut rng = Rng::new(seed);
        let a = &scenario.agent;
        let mut taken: Vec<Pos> = Vec::new();
        let place = |rng: &mut Rng, x: Range, z: Range, taken: &mut Vec<Pos>| {
            // Redraw a few times to avoid stacking entities; then the range's first free cell
            // (scenario validation leaves every entity one, placed in this order, unless
            // overlapping ranges of earlier entities happened to take them all).
            let mut p = Pos::new(rng.between(x.0, x.1), rng.between(z.0, z.1));
            for _ in 0..16 {
                if !taken.contains(&p) {
                    break;
                }
                p = Pos::new(rng.between(x.0, x.1), rng.between(z.0, z.1));
            }
            if taken.contains(&p) {
                let free = (z.0..=z.1)
                    .flat_map(|cz| (x.0..=x.1).map(move |cx| Pos::new(cx, cz)))
                    .find(|c| !taken.contains(c));
                p = free.unwrap_or(p);
            }
            taken.push(p);
            p
        };
        let agent_pos = place(&mut rng, a.x, a.z, &mut taken);
        let facing = facing_of(a.facing, &mut rng);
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
        let mut w = Minecraft {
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
            sensors: vec![0.0; super::vocabulary::VOCABULARY.slot_count()],
            router: Router::default(),
            occupied: Occupancy::default(),
        };
        w.separate(scenario);
        w.sense();
        w
    }

    /// Moves entities that the draws left on one another's cells to free cells of their start
    /// ranges, moving others within theirs where that makes room (Kuhn's augmenting paths; scenario
    /// validation guarantees the room). Draws that collided with nobody stay as they are.
    fn separate(&mut self, s: &Scenario) {
        let ranges: Vec<(Range, Range)> = std::iter::once((s.agent.x, s.agent.z))
            .chain(s.hostiles.iter().map(|m| (m.x, m.z)))
            .chain(s.cows.iter().map(|m| (m.x, m.z)))
            .chain(s.trees.iter().map(|t| (t.x, t.z)))
            .collect();
        let mut at: Vec<Pos> = std::iter::once(self.agent.pos)
            .chain(self.hostiles.iter().map(|m| m.pos))
            .chain(self.cows.iter().map(|m| m.pos))
            .chain(self.trees.iter().map(|t| t.pos))
            .collect();
        let mut owner: std::collections::HashMap<Pos, usize> = Default::default();
        let mut homeless = Vec::new();
        for (e, &p) in at.iter().enumerate() {
            match owner.entry(p) {
                std::collections::hash_map::Entry::Occupied(_) => homeless.push(e),
                std::collections::hash_map::Entry::Vacant(v) => {
                    v.insert(e);
                }
            }
        }
        if homeless.is_empty() {
            return;
        }
        for e in homeless {
            let mut seen = std::collections::HashSet::new();
            rehome(e, &ranges, &mut at, &mut owner, &mut seen);
        }
        let mut it = at.into_iter();
        self.agent.pos = it.next().expect("the agent");
        for m in self.hostiles.iter_mut().chain(self.cows.iter_mut()) {
            m.pos = it.next().expect("one per mob");
        }
        for t in &mut self.trees {
            t.pos = it.next().expect("one per tree");
        }
    }

    pub(super) fn blocked(&self, p: Pos) -> bool {
        self.arena.tile(p) == Tile::Wall
            || self.hostiles.iter().any(|m| m.pos == p)
            || self.cows.iter().any(|m| m.pos == p)
            || self.trees.iter().any(|t| t.pos == p)
    }

    /// Advances the world by one tick under the agent's control.
    pub fn advance(&mut self, c: Control) {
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
            let free = |w: &Minecraft, to: Pos| {
                to != me && w.arena.tile(to) == Tile::Floor && !w.blocked(to)
            };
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

    /// The arena index of every entity's cell.
    fn entity_cells(&self) -> impl Iterator<Item = usize> + Clone + '_ {
        let a = &self.arena;
        self.hostiles
            .iter()
            .map(|m| m.pos)
            .chain(self.cows.iter().map(|m| m.pos))
            .chain(self.trees.iter().map(|t| t.pos))
            .map(|p| a.idx(p))
    }

    /// Runs `f` with the router and, per arena cell, whether an entity stands there.
    pub(super) fn route<R>(&mut self, f: impl FnOnce(&Minecraft, &[bool], &mut Router) -> R) -> R {
        let mut router = std::mem::take(&mut self.router);
        let mut occupied = std::mem::take(&mut self.occupied);
        let cells = self.arena.tiles.len();
        let r = occupied.with(cells, self.entity_cells(), |o| f(self, o, &mut router));
        self.occupied = occupied;
        self.router = router;
        r
    }

    /// Up to DETOUR_TICKS steps of a shortest fire-free way from `from` towards the agent, next step last.
    fn hostile_detour(&mut self, from: Pos) -> Vec<Pos> {
        self.route(|w, occupied, router| {
            let a = &*w.arena;
            // `blocked` for a floor cell: an entity stands on it.
            let open = |q: Pos| a.tile(q) == Tile::Floor && !occupied[a.idx(q)];
            let me = w.agent.pos;
            let mut path = Vec::new();
            let Some(dist) = router.field(a, &[me], from, |q| q == from || open(q)) else {
                return path;
            };
            let mut at = from;
            while path.len() < DETOUR_TICKS as usize {
                let here = dist[a.idx(at)];
                let next = Dir::ALL
                    .into_iter()
                    .map(|d| at.step(d))
                    .filter(|&q| q != me && dist[a.idx(q)] < here && open(q))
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
        })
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

    /// The first fire tile, in row-major order, at the nearest fire distance: per row only the
    /// two columns at that distance are looked at, not the whole square around the agent.
    fn nearest_fire_tile(&self) -> Pos {
        let me = self.agent.pos;
        let d = self.arena.fire_dist[self.arena.idx(me)];
        let r = d.ceil() as i32;
        // Distances are square roots of integers; far below 5,000 cells no other integer's root
        // lies within 1e-4 of this one.
        let d2 = (d as f64 * d as f64).round() as i64;
        for z in -r..=r {
            let rest = d2 - (z as i64) * (z as i64);
            if rest < 0 {
                continue;
            }
            let x = (rest as f64).sqrt().round() as i64;
            if x * x != rest {
                continue;
            }
            let x = x as i32;
            for x in if x == 0 { vec![0] } else { vec![-x, x] } {
                let p = Pos::new(me.x + x, me.z + z);
                if self.arena.tile(p) == Tile::Fire && (p.dist(me) - d).abs() < 1e-4 {
                    return p;
                }
            }
        }
        me
    }
}

/// Finds entity `e` a cell of its range no other entity holds, moving holders within their own
/// ranges; `false` (and `e` left where it is) when there is none.
fn rehome(
    e: usize,
    ranges: &[(Range, Range)],
    at: &mut [Pos],
    owner: &mut std::collections::HashMap<Pos, usize>,
    seen: &mut std::collections::HashSet<Pos>,
) -> bool {
    let (x, z) = ranges[e];
    for cz in z.0..=z.1 {
        for cx in x.0..=x.1 {
            let c = Pos::new(cx, cz);
            if owner.get(&c) == Some(&e) || !seen.insert(c) {
                continue;
            }
            let free = match owner.get(&c).copied() {
                None => true,
                Some(o) => rehome(o, ranges, at, owner, seen),
            };
            if free {
                owner.insert(c, e);
                at[e] = c;
                return true;
            }
        }
    }
    false
}

/// The start heading a scenario asks for (drawn when it says `Any`).
fn facing_of(f: Facing, rng: &mut Rng) -> Dir {
    match f {
        Facing::North => Dir::North,
        Facing::East => Dir::East,
        Facing::South => Dir::South,
        Facing::West => Dir::West,
        Facing::Any => Dir::ALL[rng.below(4) as usize],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Scenario as _;

    /// The nearest fire tile is the one a scan of the whole square around the agent finds first.
    #[test]
    fn the_nearest_fire_tile_is_the_first_of_the_square_scan() {
        let mut rng = Rng::new(5);
        for case in 0..200 {
            let half = 3 + rng.below(40) as i32;
            let fires: Vec<String> = (0..1 + rng.below(6))
                .map(|_| {
                    let (x, z) = (rng.between(-half, half), rng.between(-half, half));
                    if rng.below(3) == 0 {
                        format!("Plus(x: {x}, z: {z}, arm: {})", rng.below(half as u32))
                    } else {
                        format!("Tile(x: {x}, z: {z})")
                    }
                })
                .collect();
            let text = format!(
                "Scenario(name: \"t\", half: {half}, fire: [{}], agent: (x: Range(-{half}, {half}), z: Range(-{half}, {half}), facing: Any), max_steps: 10)",
                fires.join(", ")
            );
            let s = Scenario::from_ron(&text).unwrap();
            let arena = Arc::new(Arena::build(&s));
            for seed in 0..20 {
                let w = Minecraft::new(&s, arena.clone(), case * 100 + seed);
                let me = w.agent.pos;
                let d = arena.fire_dist[arena.idx(me)];
                let r = d.ceil() as i32;
                let scan = (-r..=r)
                    .flat_map(|z| (-r..=r).map(move |x| Pos::new(me.x + x, me.z + z)))
                    .find(|&p| arena.tile(p) == Tile::Fire && (p.dist(me) - d).abs() < 1e-4)
                    .unwrap_or(me);
                assert_eq!(w.nearest_fire_tile(), scan, "{text} seed {seed}");
            }
        }
    }
}
