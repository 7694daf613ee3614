"""Crafter (Hafner 2021, PyPI `crafter`) as a btc world: the real `crafter` package simulates; this
file gives btc sensors over it, scripted skills and a learned leaf's observation
(docs/crafter.md).

    world crafter in "../worlds/crafter/crafter_world.py"

The sensors read Crafter's semantic map (materials and creatures by cell), which the benchmark's
agents do not see: they get pixels. That, the action table and the scripted skills put a btc tree
in the scoreboard's "external knowledge" category.

A scenario sets Crafter's `area` (64), `length` (10,000 steps, the episode's end) and the radius
of the sensors' search (`sight`, cells walked); `max_steps` is btc's own limit. Pixels are never
rendered: the observation btc's leaves learn from is the semantic map around the player.
"""

from __future__ import annotations

import random
from collections import defaultdict, deque
from typing import Dict, List, Optional, Tuple

import numpy as np

import btc
import crafter
from crafter import constants, objects

ACTIONS: List[str] = list(constants.actions)
A = {name: i for i, name in enumerate(ACTIONS)}
MOVES = {(-1, 0): A["move_left"], (1, 0): A["move_right"], (0, -1): A["move_up"], (0, 1): A["move_down"]}
ITEMS: List[str] = list(constants.items)
ACHIEVEMENTS: List[str] = list(constants.achievements)
MATERIALS: List[str] = list(constants.materials)
CREATURES = {"cow": objects.Cow, "zombie": objects.Zombie, "skeleton": objects.Skeleton, "plant": objects.Plant}
# What `dist(...)` finds: a material or a creature to stand next to (a ripe plant to eat).
THINGS: List[str] = ["water", "grass", "stone", "tree", "coal", "iron", "diamond", "table", "furnace", "sand", "cow", "zombie", "skeleton", "plant", "ripe_plant"]
THREATS: List[str] = ["zombie", "skeleton", "arrow", "lava"]
FAR = 99.0
# The learned leaf's view: the cells Crafter's own local view shows (9 wide, 7 high).
VIEW_W, VIEW_H = 9, 7
CHANNELS: List[str] = MATERIALS + ["cow", "zombie", "skeleton", "arrow", "plant"]
PLACEABLE = {name: info["where"] for name, info in constants.place.items()}
WALKABLE = set(constants.walkable)
# What a zombie walks on or an arrow flies over (Crafter's `walkable`, and an arrow's water and
# lava): a cell of anything else is a wall to both.
OPEN = WALKABLE | {"water", "lava"}
# The largest walled-in region the player counts as a shelter: Crafter spawns a zombie at least 6
# cells from the player, so none spawns inside one of 6 cells.
ROOM = 6


def _view_names() -> List[str]:
    out = []
    for dy in range(-(VIEW_H // 2), VIEW_H // 2 + 1):
        for dx in range(-(VIEW_W // 2), VIEW_W // 2 + 1):
            out.extend(f"view[{dx},{dy}] {c} (0/1)" for c in CHANNELS)
    return out


OBSERVATION: List[str] = (
    _view_names()
    + [f"{item}/9" for item in ITEMS]
    + ["daylight", "sleeping (0/1)"]
    + [f"facing {d} (0/1)" for d in ("left", "right", "up", "down")]
)


class Crafter(btc.World):
    vocabulary = btc.Vocabulary(
        name="crafter",
        version="crafter-1.8.3-btc-2",
        nouns={
            "item": ITEMS,
            "thing": THINGS,
            "threat": THREATS,
            "achievement": ACHIEVEMENTS,
            "station": ["table", "furnace"],
            "placed": ["stone", "table", "furnace", "plant"],
            "tool": ["wood_pickaxe", "stone_pickaxe", "iron_pickaxe", "wood_sword", "stone_sword", "iron_sword"],
        },
        sensors=[
            btc.Sensor("inv", "num", param="item", doc="how many of the item the player holds (health, food, drink and energy too), 0-9"),
            btc.Sensor("dist", "num", param="thing", doc="steps to walk to stand next to the nearest one, within the scenario's `sight`; 99 when none"),
            btc.Sensor("threat", "num", param="threat", doc="Manhattan distance to the nearest one (cells); 99 when none within 12"),
            btc.Sensor("near", "bool", param="station", doc="within the 3x3 cells round the player, as Crafter's `make` requires"),
            btc.Sensor("done", "bool", param="achievement", doc="the achievement was unlocked in this episode"),
            btc.Sensor("daylight", "num", doc="Crafter's daylight, 0 (night) to 1"),
            btc.Sensor("sleeping", "bool", doc="the player sleeps"),
            btc.Sensor("enclosure", "num", doc=f"cells of the region the player stands in that a zombie or an arrow could enter, walls all round; 99 when more than {ROOM} (not walled in)"),
        ],
        skills=[
            btc.Skill("collect", param="thing", doc="walk to the nearest one, face it and `do` (a creature: strike it; water: drink; a ripe plant: eat)"),
            btc.Skill("place", param="placed", doc="face a cell Crafter lets the thing be placed on, and place it"),
            btc.Skill("make", param="tool", doc="make the tool (fails unless Crafter's requirements hold)"),
            btc.Skill("sleep", doc="sleep (Crafter wakes the player when energy is full or it is hurt)"),
            btc.Skill("shelter", doc="wall the player into two cells: dig two cells into stone (or find a corridor as narrow), step back and place a stone in the way in; with no such place in reach, explore"),
            btc.Skill("flee", doc="a step away from the nearest zombie, skeleton or arrow"),
            btc.Skill("explore", doc="walk towards a far cell drawn at random, to find what is not in sight"),
            btc.Skill("revisit", param="thing", doc="walk back to where the nearest one was last in sight (a plant: wait there for it to ripen); explore when none was"),
            btc.Skill("random", doc="a uniformly random one of Crafter's 17 actions (the benchmark's random agent)"),
        ],
        primitive_actions=ACTIONS,
        observation=OBSERVATION,
        # One-hot cells and facing, counts over their maximum of 9, daylight: all in [0, 1].
        observation_bounds=[(0.0, 1.0)] * len(OBSERVATION),
        outcomes=[btc.Outcome("died", "the player's health reached 0")],
        outcome_heading="deaths",
        figures=[btc.Figure(a, "share", f"`{a}` unlocked in the episode") for a in ACHIEVEMENTS]
        + [
            btc.Figure("reward", "mean", "Crafter's episode reward: +1 per achievement unlocked the first time, +-0.1 per health point"),
            btc.Figure("length", "mean", "the episode's steps"),
        ],
    )

    @staticmethod
    def check_scenario(s):
        for field in ("area", "length", "sight"):
            if not isinstance(s.get(field), int) or s[field] < 1:
                raise btc.ScenarioError(f"`{field}` must be a whole number of at least 1", field)
        if s["max_steps"] > s["length"]:
            raise btc.ScenarioError("`max_steps` must not pass Crafter's episode `length`", "max_steps")
        if s["area"] < 16:
            raise btc.ScenarioError("`area` must be at least 16 (Crafter's world is `area` x `area` cells)", "area")

    def __init__(self, scenario, seed):
        super().__init__(scenario, seed)
        area = scenario["area"]
        self.env = _Env(area=(area, area), length=scenario["length"], seed=seed % (2**31 - 1))
        self.env.reset()
        order_chunks(self.env._world)
        self.sight = scenario["sight"]
        self.rng = random.Random(seed)
        self.reward = 0.0
        self.steps = 0
        self.waypoint: Optional[Tuple[int, int]] = None
        # The shelter being built: the cell outside its way in, and the way in.
        self.shelter: Optional[Tuple[Tuple[int, int], Tuple[int, int]]] = None
        # Where each thing was last in sight.
        self.seen: Dict[str, Tuple[int, int]] = {}
        self._look()

    # -- what the player sees ------------------------------------------------------------------

    @property
    def player(self):
        return self.env._player

    @property
    def world(self):
        return self.env._world

    def _snapshot(self) -> None:
        """The world's cells as plain lists, read once a step: the search below reads thousands of
        cells, and Crafter's `world[pos]` costs more than the step itself."""
        w = self.world
        self._materials = w._mat_map.tolist()
        self._names = [w._mat_names[i] for i in range(len(w._mat_names))]
        self._size = (len(self._materials), len(self._materials[0]))
        kinds: Dict[Tuple[int, int], str] = {}
        for obj in w.objects:
            if obj is self.player:
                continue
            if isinstance(obj, objects.Plant):
                kind = "ripe_plant" if obj.ripe else "plant"
            elif isinstance(obj, objects.Arrow):
                kind = "arrow"
            else:
                kind = next((n for n, cls in CREATURES.items() if isinstance(obj, cls)), "other")
            kinds[(int(obj.pos[0]), int(obj.pos[1]))] = kind
        self._kinds = kinds

    def _kind(self, pos) -> Tuple[Optional[str], Optional[str]]:
        """The material at `pos` and the kind of creature on it, if any (as of this step)."""
        x, y = pos
        if not (0 <= x < self._size[0] and 0 <= y < self._size[1]):
            return None, None
        return self._names[self._materials[x][y]], self._kinds.get((x, y))

    def _look(self) -> None:
        """One breadth-first search from the player over the cells it can walk (within `sight`
        steps): for each thing, the steps to stand next to the nearest one and the first move
        there, and the target's cell."""
        self._snapshot()
        start = tuple(int(v) for v in self.player.pos)
        self.found: Dict[str, Tuple[int, Tuple[int, int], Optional[Tuple[int, int]]]] = {}
        first: Dict[Tuple[int, int], Optional[Tuple[int, int]]] = {start: None}
        steps = {start: 0}
        queue = deque([start])
        wanted = set(THINGS)
        while queue and wanted:
            cell = queue.popleft()
            d = steps[cell]
            for dx, dy in MOVES:
                nxt = (cell[0] + dx, cell[1] + dy)
                material, creature = self._kind(nxt)
                if material is None:
                    continue
                for thing in (material, creature):
                    if thing in wanted:
                        wanted.discard(thing)
                        # How to get there: the first move, or (standing next to it) its direction.
                        self.found[thing] = (d, nxt, first[cell])
                if nxt in steps or d >= self.sight or creature is not None or material not in WALKABLE:
                    continue
                steps[nxt] = d + 1
                first[nxt] = first[cell] if first[cell] is not None else (dx, dy)
                queue.append(nxt)
        for thing, (_, target, _) in self.found.items():
            self.seen[thing] = target
        # The cells walked to, in the order found, with the first move to each.
        self._first = first
        self.enclosure = self._enclosure(start)
        # A ripe plant is a plant too.
        if "ripe_plant" in self.found and "plant" not in self.found:
            self.found["plant"] = self.found["ripe_plant"]
        px, py = start
        self.threats = {t: FAR for t in THREATS}
        for obj in self.world.objects:
            kind = "zombie" if isinstance(obj, objects.Zombie) else "skeleton" if isinstance(obj, objects.Skeleton) else "arrow" if isinstance(obj, objects.Arrow) else None
            if kind:
                d = abs(int(obj.pos[0]) - px) + abs(int(obj.pos[1]) - py)
                if d <= 12:
                    self.threats[kind] = min(self.threats[kind], float(d))
        # The window clamped at the map's edges (Crafter's own `nearby` slices from x - 12, which
        # is empty within 12 cells of the top or left edge).
        x0, y0 = max(0, px - 12), max(0, py - 12)
        lava = np.argwhere(self.world._mat_map[x0: px + 13, y0: py + 13] == self.world._mat_ids["lava"])
        if len(lava):
            self.threats["lava"] = float(np.abs(lava + np.array([x0, y0]) - np.array(start)).sum(axis=1).min())

    def _enclosure(self, start: Tuple[int, int]) -> float:
        """The cells of the region round `start` that a zombie or an arrow could enter; FAR when it
        has more than ROOM (creatures move, so a cell with one counts as open)."""
        seen = {start}
        todo = [start]
        while todo:
            c = todo.pop()
            for dx, dy in MOVES:
                n = (c[0] + dx, c[1] + dy)
                if n not in seen and self._kind(n)[0] in OPEN:
                    seen.add(n)
                    if len(seen) > ROOM:
                        return FAR
                    todo.append(n)
        return float(len(seen))

    def sensors(self):
        p = self.player
        inv = [float(p.inventory[i]) for i in ITEMS]
        dist = [float(self.found[t][0]) if t in self.found else FAR for t in THINGS]
        threat = [self.threats[t] for t in THREATS]
        nearby, _ = self.world.nearby(p.pos, 1)
        near = [float("table" in nearby), float("furnace" in nearby)]
        done = [float(p.achievements[a] > 0) for a in ACHIEVEMENTS]
        return inv + dist + threat + near + done + [float(self.world.daylight), float(p.sleeping), self.enclosure]

    # -- skills --------------------------------------------------------------------------------

    def _toward(self, thing: str) -> Optional[int]:
        """The action that brings the player to face `thing` and strike it: `do` when facing it,
        a move (turning towards it, or walking) otherwise; None when none is in sight."""
        if thing not in self.found:
            return None
        d, target, move = self.found[thing]
        p = self.player
        facing = (int(p.pos[0]) + p.facing[0], int(p.pos[1]) + p.facing[1])
        if d == 0 and facing == target:
            return A["do"]
        if d == 0:
            return MOVES[(target[0] - int(p.pos[0]), target[1] - int(p.pos[1]))]
        return MOVES[move]

    def act(self, skill, arg):
        p = self.player
        if skill == "collect":
            return self._toward(arg)
        if skill == "place":
            where = PLACEABLE[arg]
            facing = (int(p.pos[0]) + p.facing[0], int(p.pos[1]) + p.facing[1])
            material, creature = self._kind(facing)
            uses = constants.place[arg]["uses"]
            if any(p.inventory[k] < v for k, v in uses.items()):
                return None
            if material in where and creature is None:
                return A[f"place_{arg}"]
            # Turn to (or step towards) a neighbour where it can go.
            for dx, dy in self.rng.sample(list(MOVES), 4):
                m, c = self._kind((int(p.pos[0]) + dx, int(p.pos[1]) + dy))
                if m in where and c is None:
                    return MOVES[(dx, dy)]
            return None
        if skill == "make":
            return A[f"make_{arg}"]
        if skill == "sleep":
            return A["sleep"]
        if skill == "shelter":
            return self._shelter()
        if skill == "flee":
            return self._flee()
        if skill == "explore":
            return self._explore()
        if skill == "revisit":
            return self._revisit(arg)
        if skill == "random":
            return self.rng.randrange(len(ACTIONS))
        raise ValueError(f"no skill `{skill}`")

    # -- the shelter: a corridor two cells long, walls on each side and at its end --------------

    def _wall(self, cell) -> bool:
        material, creature = self._kind(cell)
        return material is not None and material not in OPEN and creature is None

    def _opens(self, cell) -> bool:
        """The cell can be one of the shelter's two: free to walk, or stone to dig."""
        material, creature = self._kind(cell)
        if creature is not None:
            return False
        return material in WALKABLE or (material == "stone" and self.player.inventory["wood_pickaxe"] > 0)

    def _shelter_fits(self, outside, d) -> bool:
        """Whether the two cells beyond `outside` in direction `d` make a shelter: each can be
        walked or dug, the walls beside them and beyond them stand, and a stone is at hand for
        the way in (dug stone is one)."""
        ox, oy = outside
        side = (d[1], d[0])
        cells = [(ox + d[0], oy + d[1]), (ox + 2 * d[0], oy + 2 * d[1])]
        if not all(self._opens(c) for c in cells):
            return False
        walls = [(ox + 3 * d[0], oy + 3 * d[1])]
        walls += [(c[0] + k * side[0], c[1] + k * side[1]) for c in cells for k in (-1, 1)]
        if not all(self._wall(w) for w in walls):
            return False
        dug = any(self._kind(c)[0] == "stone" for c in cells)
        return dug or self.player.inventory["stone"] > 0

    def _shelter(self) -> Optional[int]:
        """The next action of building a shelter, or of looking for a place for one."""
        if self.enclosure <= ROOM:
            return A["noop"]
        p = self.player
        here = (int(p.pos[0]), int(p.pos[1]))
        facing = (here[0] + p.facing[0], here[1] + p.facing[1])
        if self.shelter is not None:
            outside, d = self.shelter
            inner = (outside[0] + d[0], outside[1] + d[1])
            end = (inner[0] + d[0], inner[1] + d[1])
            # Inside, the way in faced: place the stone (it is walled in then).
            if here == inner and facing == outside:
                material, creature = self._kind(outside)
                if material in PLACEABLE["stone"] and creature is None and p.inventory["stone"] > 0:
                    return A["place_stone"]
                self.shelter = None
            elif (outside not in self._first and here not in (inner, end)) or not self._shelter_fits(outside, d):
                self.shelter = None
        if self.shelter is None:
            self.shelter = next(((o, d) for o in self._first for d in MOVES if self._shelter_fits(o, d)), None)
            if self.shelter is None:
                # None in reach: walk on (through stone too) to find one.
                return self._explore()
        outside, d = self.shelter
        inner = (outside[0] + d[0], outside[1] + d[1])
        end = (inner[0] + d[0], inner[1] + d[1])
        back = (-d[0], -d[1])
        if here == end:
            return MOVES[back]
        if here in (outside, inner):
            ahead = (here[0] + d[0], here[1] + d[1])
            if facing == ahead and self._kind(ahead)[0] == "stone":
                return A["do"]
            return MOVES[d]
        return MOVES[self._first[outside]]

    def _flee(self) -> Optional[int]:
        """A step that keeps the player farthest from zombies, skeletons, arrows and lava within 4
        cells; None when none is there."""
        p = self.player
        px, py = int(p.pos[0]), int(p.pos[1])
        danger = [o.pos for o in self.world.objects if isinstance(o, (objects.Zombie, objects.Skeleton, objects.Arrow)) and abs(int(o.pos[0]) - px) + abs(int(o.pos[1]) - py) <= 4]
        danger += [(px + dx, py + dy) for dx in range(-4, 5) for dy in range(-4, 5) if self.world[(px + dx, py + dy)][0] == "lava"]
        if not danger:
            return None
        best, best_d = None, -1.0
        for (dx, dy), action in MOVES.items():
            cell = (int(p.pos[0]) + dx, int(p.pos[1]) + dy)
            material, creature = self._kind(cell)
            if material not in WALKABLE or creature is not None:
                continue
            d = min(abs(cell[0] - int(x)) + abs(cell[1] - int(y)) for x, y in danger)
            if d > best_d:
                best, best_d = action, d
        return best if best is not None else A["noop"]

    def _revisit(self, thing: str) -> int:
        p = self.player
        here = (int(p.pos[0]), int(p.pos[1]))
        where = self.seen.get(thing)
        if where is None and thing == "ripe_plant":
            where = self.seen.get("plant")
        if where is None:
            return self._explore()
        if abs(where[0] - here[0]) + abs(where[1] - here[1]) <= 1:
            # There, and what was wanted is not: a plant ripens in time, anything else is gone.
            if thing == "ripe_plant" and self._kinds.get(where) == "plant":
                return A["noop"]
            self.seen.pop(thing, None)
            if thing == "ripe_plant":
                self.seen.pop("plant", None)
            return self._explore()
        self.waypoint = where
        return self._explore()

    def _explore(self) -> int:
        p = self.player
        here = (int(p.pos[0]), int(p.pos[1]))
        if self.waypoint is None or self.waypoint == here or self.rng.random() < 0.02:
            area = self.world.area
            self.waypoint = (self.rng.randrange(area[0]), self.rng.randrange(area[1]))
        dx, dy = self.waypoint[0] - here[0], self.waypoint[1] - here[1]
        options = []
        if dx:
            options.append((int(np.sign(dx)), 0))
        if dy:
            options.append((0, int(np.sign(dy))))
        facing = (here[0] + p.facing[0], here[1] + p.facing[1])
        for move in options:
            cell = (here[0] + move[0], here[1] + move[1])
            m, c = self._kind(cell)
            if m in WALKABLE and c is None:
                return MOVES[move]
            # Through stone, with a pickaxe: out of a shelter, and into the mountains.
            if m == "stone" and c is None and p.inventory["wood_pickaxe"] > 0:
                return A["do"] if facing == cell else MOVES[move]
        # Blocked: a free step to the side, or a new waypoint.
        free = [mv for mv in MOVES if self._kind((here[0] + mv[0], here[1] + mv[1]))[0] in WALKABLE]
        self.waypoint = None
        return MOVES[self.rng.choice(free)] if free else A["noop"]

    def observe(self, skill, arg):
        p = self.player
        px, py = int(p.pos[0]), int(p.pos[1])
        out: List[float] = []
        k = len(CHANNELS)
        for dy in range(-(VIEW_H // 2), VIEW_H // 2 + 1):
            for dx in range(-(VIEW_W // 2), VIEW_W // 2 + 1):
                cell = [0.0] * k
                material, creature = self._kind((px + dx, py + dy))
                if material is not None:
                    cell[MATERIALS.index(material)] = 1.0
                if creature in ("cow", "zombie", "skeleton", "arrow"):
                    cell[CHANNELS.index(creature)] = 1.0
                elif creature in ("plant", "ripe_plant"):
                    cell[CHANNELS.index("plant")] = 1.0
                out.extend(cell)
        out.extend(p.inventory[i] / 9.0 for i in ITEMS)
        out.extend([float(self.world.daylight), float(p.sleeping)])
        out.extend(float(tuple(p.facing) == d) for d in ((-1, 0), (1, 0), (0, -1), (0, 1)))
        return out

    # -- the world steps -----------------------------------------------------------------------

    def step(self, control):
        _, reward, done, _ = self.env.step(A["noop"] if control is None else control)
        self.reward += reward
        self.steps += 1
        self.over = done
        self._look()

    def outcome(self):
        return "died" if self.player.health <= 0 else None

    def figures(self):
        p = self.player
        return [float(p.achievements[a] > 0) for a in ACHIEVEMENTS] + [self.reward, float(self.steps)]

    def trace(self):
        p = self.player
        near = {t: d for t, d in self.threats.items() if d < FAR}
        return {"pos": [int(p.pos[0]), int(p.pos[1])], "health": p.health, "food": p.inventory["food"], "drink": p.inventory["drink"], "energy": p.inventory["energy"], "sleeping": bool(p.sleeping), "threats": near}

    def status(self):
        p = self.player
        inv = " ".join(f"{k}={v}" for k, v in p.inventory.items() if v)
        return f"pos={tuple(int(v) for v in p.pos)} {inv}"

    def render(self):
        p = self.player
        px, py = int(p.pos[0]), int(p.pos[1])
        glyph = {"water": "~", "grass": ".", "stone": "#", "path": "_", "sand": ":", "tree": "T", "lava": "!", "coal": "c", "iron": "i", "diamond": "D", "table": "t", "furnace": "f"}
        rows = []
        for dy in range(-4, 5):
            row = ""
            for dx in range(-6, 7):
                material, creature = self._kind((px + dx, py + dy))
                if (dx, dy) == (0, 0):
                    row += "@"
                elif creature:
                    row += {"cow": "C", "zombie": "Z", "skeleton": "S", "arrow": "*"}.get(creature, "p")
                else:
                    row += glyph.get(material, " ")
            rows.append(row)
        return "\n".join(rows) + "\n"

    def backdrop(self):
        colours = {"water": "#3b7dd8", "grass": "#7cbd5a", "stone": "#8a8a8a", "path": "#c9b99a", "sand": "#e8d9a0", "tree": "#2f6b2f", "lava": "#e0521b", "coal": "#333", "iron": "#c98e6b", "diamond": "#7fe0e0", "table": "#8b5a2b", "furnace": "#555"}
        mat = self.world._mat_map
        names = self.world._mat_names
        return [{"kind": "rect", "x": int(x), "y": int(y), "fill": colours.get(names[mat[x, y]], "#000")} for x in range(mat.shape[0]) for y in range(mat.shape[1]) if names[mat[x, y]] != "grass"]

    def shapes(self):
        out = []
        colours = {objects.Cow: "#f5f5f5", objects.Zombie: "#2e8b57", objects.Skeleton: "#ddd", objects.Arrow: "#aaa", objects.Plant: "#9c6"}
        for obj in self.world.objects:
            if obj is self.player:
                continue
            out.append({"kind": "circle", "x": float(obj.pos[0]) + 0.5, "y": float(obj.pos[1]) + 0.5, "w": 0.8, "fill": colours.get(type(obj), "#f0f")})
        p = self.player
        out.append({"kind": "rect", "x": int(p.pos[0]), "y": int(p.pos[1]), "fill": "#d22", "label": "agent"})
        return out


class _OrderedSet:
    """A set that iterates in the order its members came in."""

    def __init__(self, items=()):
        self._members = dict.fromkeys(items)

    def add(self, x):
        self._members[x] = None

    def remove(self, x):
        del self._members[x]

    def discard(self, x):
        self._members.pop(x, None)

    def __iter__(self):
        return iter(list(self._members))

    def __len__(self):
        return len(self._members)

    def __contains__(self, x):
        return x in self._members


def order_chunks(world) -> None:
    """Makes a Crafter world's chunks hold their creatures in a deterministic order.

    Crafter keeps each chunk's creatures in a `set`, whose order follows the objects' memory
    addresses, and despawns `creatures[random.randint(0, len(creatures))]` of a list read from it:
    which cow or zombie leaves then depends on where Python put the objects, and one seed gives
    different worlds in different processes. Ordered by when each creature joined the world (its
    index in the world's object list) and then by arrival, the draw is as uniform as before and the
    same in every process."""
    index = world._obj_map
    chunks = defaultdict(_OrderedSet)
    for key, members in world._chunks.items():
        chunks[key] = _OrderedSet(sorted(members, key=lambda o: int(index[tuple(o.pos)])))
    world._chunks = chunks


class _Env(crafter.Env):
    """Crafter's own environment, its dynamics untouched, without the pixels: the observation it
    would render each step is what this world does not read.

    Rendering is not free of consequence: at night (daylight under 0.5) Crafter's local view draws
    its noise from the world's own generator (`engine.LocalView._noise`), the one that spawns
    zombies and moves creatures. So the same numbers are drawn here, unseen, and the world stays
    the benchmark's draw for draw (python/tests/test_crafter.py steps both side by side)."""

    def _obs(self):
        if self._world.daylight < 0.5:
            unit = self._size // self._view
            self._world.random.uniform(32, 127, tuple(self._local_view._grid * unit))
        return None


btc.register_world(Crafter)
