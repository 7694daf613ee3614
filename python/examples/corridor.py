"""A world written in Python: a robot crosses a corridor, through a door it must open first,
past a cleaning robot that sweeps back and forth beyond the door and, at the far end of each
sweep, rests a while in an alcove off the corridor: the robot can only get past it then.
Touching the cleaner ends the episode (`bumped`); coming within one cell of it (out of its
alcove) violates `clear`.

    import btc, corridor                    # registers world `corridor`
    tree = btc.compile("corridor.bts")
    btc.run(tree, scenario=1, episodes=100, config="scripted")
    env = btc.make_env(tree, "cross", "nr_ee")
"""

import random

import btc

BACK, STAY, FORWARD = 0, 1, 2


class Corridor(btc.World):
    vocabulary = btc.Vocabulary(
        name="corridor",
        version="corridor-1",
        nouns={"place": ["door", "exit"]},
        sensors=[
            btc.Sensor("at", "bool", param="place", doc="the robot is at the door or at the exit"),
            btc.Sensor("door_open", "bool", doc="the door is open"),
            btc.Sensor("clear", "bool", doc="the cleaner is more than one cell away"),
            btc.Sensor("pos", "num", doc="the robot's cell"),
        ],
        skills=[
            btc.Skill("go_to", param="place", doc="a step towards the place"),
            btc.Skill("open_door", doc="opens the door when at it"),
            btc.Skill("back_off", doc="a step away from the cleaner"),
        ],
        primitive_actions=["back", "stay", "forward"],
        observation=[
            "pos/length",
            "cleaner/length",
            "cleaner heading (-1/1)",
            "cleaner resting in its alcove (0/1)",
            "door open (0/1)",
            "clear (0/1)",
        ],
        observation_bounds=[(0, 1), (0, 1), (-1, 1), (0, 1), (0, 1), (0, 1)],
        outcomes=[btc.Outcome("bumped", "the robot touched the cleaner")],
        outcome_heading="bumps",
        figures=[
            btc.Figure("door_opened", "share", "the robot opened the door in the episode"),
            btc.Figure("cells_to_exit", "mean", "how far the robot was from the exit at the end"),
        ],
    )

    @staticmethod
    def check_scenario(s):
        for field in ("length", "door", "cleaner_every", "cleaner_rest", "start_max"):
            if not isinstance(s.get(field), int) or s[field] < 0:
                raise btc.ScenarioError(f"`{field}` must be a whole number of cells or ticks", field)
        lo_hi = s.get("cleaner")
        if not (isinstance(lo_hi, list) and len(lo_hi) == 2 and all(isinstance(x, int) for x in lo_hi)):
            raise btc.ScenarioError("`cleaner` is the (first, last) cell of its sweep", "cleaner")
        lo, hi = lo_hi
        if not s["start_max"] < s["door"] < lo <= hi < s["length"]:
            raise btc.ScenarioError("need start_max < door < cleaner's first <= last < length", "cleaner")
        if s["cleaner_every"] < 1:
            raise btc.ScenarioError("the cleaner moves a cell every `cleaner_every` >= 1 ticks", "cleaner_every")

    def __init__(self, scenario, seed):
        super().__init__(scenario, seed)
        rng = random.Random(seed)
        self.length = scenario["length"]
        self.door = scenario["door"]
        self.lo, self.hi = scenario["cleaner"]
        self.every = scenario["cleaner_every"]
        self.rest = scenario["cleaner_rest"]
        self.pos = rng.randint(0, scenario["start_max"])
        self.cleaner = rng.randint(self.lo, self.hi)
        self.heading = rng.choice([-1, 1])
        self.resting = 0
        self.door_open = False
        self.t = 0
        self.bumped = False

    def _clear(self):
        return self.resting > 0 or abs(self.pos - self.cleaner) > 1

    def sensors(self):
        return [
            self.pos == self.door,
            self.pos == self.length,
            self.door_open,
            self._clear(),
            self.pos,
        ]

    def act(self, skill, arg):
        if skill == "go_to":
            target = self.door if arg == "door" else self.length
            return FORWARD if self.pos < target else BACK if self.pos > target else STAY
        if skill == "open_door":
            return 3 if self.pos == self.door and not self.door_open else None
        if skill == "back_off":
            return BACK if self.cleaner >= self.pos else FORWARD
        raise ValueError(f"no skill {skill}")

    def observe(self, skill, arg):
        n = self.length
        return [
            self.pos / n,
            self.cleaner / n,
            float(self.heading),
            float(self.resting > 0),
            float(self.door_open),
            float(self._clear()),
        ]

    def step(self, control):
        was = (self.pos, self.cleaner, self.resting > 0)
        if control == 3:
            self.door_open = True
        elif control in (BACK, FORWARD):
            nxt = self.pos + (1 if control == FORWARD else -1)
            blocked = not self.door_open and self.pos <= self.door < nxt
            if 0 <= nxt <= self.length and not blocked:
                self.pos = nxt
        self.t += 1
        if self.resting > 0:
            self.resting -= 1
        elif self.t % self.every == 0:
            if not self.lo <= self.cleaner + self.heading <= self.hi:
                self.heading = -self.heading
            self.cleaner += self.heading
            if self.cleaner == self.hi and self.heading > 0:
                self.resting = self.rest
        on_corridor = self.resting == 0 and not was[2]
        met = self.pos == self.cleaner or (self.pos, self.cleaner) == (was[1], was[0])
        self.bumped = self.bumped or (on_corridor and met)

    def outcome(self):
        return "bumped" if self.bumped else None

    def figures(self):
        return [float(self.door_open), float(self.length - self.pos)]

    def trace(self):
        return {"robot": self.pos, "cleaner": self.cleaner, "resting": self.resting > 0, "door_open": self.door_open}

    def render(self):
        cells = ["."] * (self.length + 1)
        cells[self.door] = "|" if not self.door_open else "/"
        cells[self.cleaner] = "c" if self.resting else "C"
        cells[self.pos] = "R"
        return "".join(cells) + "\n"

    def status(self):
        return f"pos={self.pos} cleaner={self.cleaner}"

    def backdrop(self):
        floor = [{"kind": "rect", "x": x, "y": 0, "fill": "#eee"} for x in range(self.length + 1)]
        return floor + [{"kind": "rect", "x": self.door, "y": -1, "h": 3, "fill": "#963"}]

    def shapes(self):
        return [{"kind": "circle", "x": self.cleaner + 0.5, "y": 0.5, "w": 0.8, "fill": "#d00"},
                {"kind": "rect", "x": self.pos, "y": 0, "fill": "#14f", "label": "agent"}]


btc.register_world(Corridor)
