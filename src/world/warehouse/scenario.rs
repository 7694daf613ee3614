//! Warehouse scenarios as data: the floor plan (shelves, the delivery zone, the dock), where the
//! robot and the packages start, and the people's routes, read from RON files.

use crate::world::{Key, ScenarioError, ScenarioErrors};
use serde::{Deserialize, Serialize};

/// An inclusive integer range a start coordinate is drawn from (uniformly).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
pub struct Range(pub i32, pub i32);

/// The cells `x..x + w` by `z..z + h`.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Rect {
    pub x: i32,
    pub z: i32,
    pub w: i32,
    pub h: i32,
}

impl Rect {
    pub fn contains(&self, x: i32, z: i32) -> bool {
        (self.x..self.x + self.w).contains(&x) && (self.z..self.z + self.h).contains(&z)
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Cell {
    pub x: i32,
    pub z: i32,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotStart {
    pub x: Range,
    pub z: Range,
    /// Battery at the start, in percent.
    pub battery: Range,
    /// Already holding a package.
    #[serde(default)]
    pub carrying: bool,
}

/// A package on a shelf cell drawn from the ranges.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PackageStart {
    pub x: Range,
    pub z: Range,
}

/// A person walking back and forth along straight legs between `points` (each leg along one axis),
/// starting at a random cell of the route in a random direction.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Route {
    pub points: Vec<Cell>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Interior cells: x in `0..width`, z in `0..height`; walls lie just outside.
    pub width: i32,
    pub height: i32,
    #[serde(default)]
    pub shelves: Vec<Rect>,
    pub zone: Rect,
    pub dock: Cell,
    pub robot: RobotStart,
    #[serde(default)]
    pub packages: Vec<PackageStart>,
    #[serde(default)]
    pub people: Vec<Route>,
    /// Step limit of an evaluation episode.
    pub max_steps: u32,
}

/// The largest floor a scenario may have, per side.
pub const MAX_SIDE: i32 = 200;
/// The most people a scenario may have.
pub const MAX_PEOPLE: usize = 100;

impl crate::world::Scenario for Scenario {
    fn from_ron(text: &str) -> Result<Scenario, ScenarioErrors> {
        let s: Scenario = crate::world::parse_ron(text)?;
        s.validate()?;
        Ok(s)
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn max_steps(&self) -> u32 {
        self.max_steps
    }

    fn contents(&self) -> String {
        let mut s = self.clone();
        s.name.clear();
        s.description.clear();
        serde_json::to_string(&s).expect("scenarios serialise")
    }
}

impl Scenario {
    pub fn shelf_at(&self, x: i32, z: i32) -> bool {
        self.shelves.iter().any(|r| r.contains(x, z))
    }

    fn inside(&self, x: i32, z: i32) -> bool {
        (0..self.width).contains(&x) && (0..self.height).contains(&z)
    }

    /// Every cell of the ranges.
    fn cells(x: Range, z: Range) -> impl Iterator<Item = (i32, i32)> {
        (z.0..=z.1).flat_map(move |zz| (x.0..=x.1).map(move |xx| (xx, zz)))
    }

    /// Every number in range, every count within its limit: every problem found, a check left
    /// out only where one it rests on failed (the floor's size, a rectangle or range itself).
    fn validate(&self) -> Result<(), ScenarioErrors> {
        use Key::{Field as F, Index as I};
        let mut errors = ScenarioErrors(Vec::new());
        let range_err =
            |path: &[Key], msg: String, hint: &str| ScenarioError::range(path, msg, hint);
        for (what, v) in [("width", self.width), ("height", self.height)] {
            if !(5..=MAX_SIDE).contains(&v) {
                errors.push(ScenarioError::limit(
                    &[F(what)],
                    format!("`{what}` must be between 5 and {MAX_SIDE}, got {v}"),
                    "the floor's size in cells, walls not counted",
                ));
            }
        }
        // Every other check reads places against the floor's size.
        if !errors.0.is_empty() {
            return errors.into_result();
        }
        let rect_inside = |path: &[Key], what: &str, r: &Rect| {
            if r.w < 1
                || r.h < 1
                || !self.inside(r.x, r.z)
                || !self.inside(r.x + r.w - 1, r.z + r.h - 1)
            {
                Some(range_err(path, format!("{what} ({}, {}, {}x{}) must be at least 1x1 and lie on the floor (0..{}, 0..{})", r.x, r.z, r.w, r.h, self.width, self.height), "x, z is the rectangle's corner, w and h its size"))
            } else {
                None
            }
        };
        if self.shelves.len() > MAX_SHELVES {
            errors.push(ScenarioError::limit(
                &[F("shelves")],
                format!("at most {MAX_SHELVES} shelves, got {}", self.shelves.len()),
                "one rectangle may cover a whole rack",
            ));
            return errors.into_result();
        }
        for (i, r) in self.shelves.iter().enumerate() {
            errors
                .0
                .extend(rect_inside(&[F("shelves"), I(i)], "shelf", r));
        }
        match rect_inside(&[F("zone")], "zone", &self.zone) {
            Some(e) => errors.push(e),
            None => {
                let zone = self.zone;
                if Self::cells(
                    Range(zone.x, zone.x + zone.w - 1),
                    Range(zone.z, zone.z + zone.h - 1),
                )
                .any(|(x, z)| self.shelf_at(x, z))
                {
                    errors.push(range_err(
                        &[F("zone")],
                        "the delivery zone overlaps a shelf".into(),
                        "the zone is floor the robot drives onto",
                    ));
                }
            }
        }
        let d = self.dock;
        if !self.inside(d.x, d.z) || self.shelf_at(d.x, d.z) {
            errors.push(range_err(
                &[F("dock")],
                format!("the dock ({}, {}) must be a floor cell", d.x, d.z),
                "the robot charges standing on it",
            ));
        }
        let range = |path: &[Key], what: &str, x: Range, z: Range| {
            if x.0 > x.1 || z.0 > z.1 || !self.inside(x.0, z.0) || !self.inside(x.1, z.1) {
                Some(range_err(
                    path,
                    format!(
                        "{what} ranges ({}, {}) x ({}, {}) must be ordered and lie on the floor",
                        x.0, x.1, z.0, z.1
                    ),
                    "start ranges are inclusive",
                ))
            } else {
                None
            }
        };
        let r = &self.robot;
        match range(&[F("robot")], "robot", r.x, r.z) {
            Some(e) => errors.push(e),
            None => {
                if Self::cells(r.x, r.z).any(|(x, z)| self.shelf_at(x, z)) {
                    errors.push(range_err(
                        &[F("robot")],
                        "the robot's start ranges cover a shelf".into(),
                        "the robot starts on the floor",
                    ));
                }
            }
        }
        if r.battery.0 > r.battery.1 || r.battery.0 < 1 || r.battery.1 > 100 {
            errors.push(range_err(
                &[F("robot"), F("battery")],
                format!(
                    "robot battery range ({}, {}) must be ordered and lie in 1..=100",
                    r.battery.0, r.battery.1
                ),
                "the battery's charge in percent",
            ));
        }
        if self.packages.len() > MAX_PACKAGES {
            errors.push(ScenarioError::limit(
                &[F("packages")],
                format!(
                    "at most {MAX_PACKAGES} packages, got {}",
                    self.packages.len()
                ),
                "each package is a shelf cell",
            ));
        } else {
            for (i, p) in self.packages.iter().enumerate() {
                match range(&[F("packages"), I(i)], "package", p.x, p.z) {
                    Some(e) => errors.push(e),
                    None => {
                        if !Self::cells(p.x, p.z).all(|(x, z)| self.shelf_at(x, z)) {
                            errors.push(range_err(
                                &[F("packages"), I(i)],
                                "a package's ranges must cover shelf cells only".into(),
                                "packages wait on shelves",
                            ));
                        }
                    }
                }
            }
        }
        if self.people.len() > MAX_PEOPLE {
            errors.push(ScenarioError::limit(
                &[F("people")],
                format!("at most {MAX_PEOPLE} people, got {}", self.people.len()),
                "every person walks each tick",
            ));
            return errors.into_result();
        }
        for (i, route) in self.people.iter().enumerate() {
            let pts = &route.points;
            let at = [F("people"), I(i), F("points")];
            if !(2..=MAX_ROUTE_POINTS).contains(&pts.len()) {
                errors.push(range_err(
                    &at,
                    format!(
                        "a route needs 2 to {MAX_ROUTE_POINTS} points, got {}",
                        pts.len()
                    ),
                    "a person walks back and forth between the first and the last",
                ));
                continue;
            }
            for (k, leg) in pts.windows(2).enumerate() {
                let (a, b) = (leg[0], leg[1]);
                let at = [F("people"), I(i), F("points"), I(k + 1)];
                if (a.x != b.x && a.z != b.z) || (a.x == b.x && a.z == b.z) {
                    errors.push(range_err(
                        &at,
                        format!(
                            "route leg ({}, {}) -> ({}, {}) must run along one axis",
                            a.x, a.z, b.x, b.z
                        ),
                        "consecutive points share x or z",
                    ));
                    continue;
                }
                let xs = Range(a.x.min(b.x), a.x.max(b.x));
                let zs = Range(a.z.min(b.z), a.z.max(b.z));
                match range(&at, "route", xs, zs) {
                    Some(e) => errors.push(e),
                    None => {
                        if Self::cells(xs, zs).any(|(x, z)| self.shelf_at(x, z)) {
                            errors.push(range_err(
                                &at,
                                format!(
                                    "route leg ({}, {}) -> ({}, {}) crosses a shelf",
                                    a.x, a.z, b.x, b.z
                                ),
                                "people walk the aisles",
                            ));
                        }
                    }
                }
            }
        }
        errors.into_result()
    }
}

/// At most this many shelf rectangles, packages and points on a route.
pub const MAX_SHELVES: usize = 1000;
pub const MAX_PACKAGES: usize = 100;
pub const MAX_ROUTE_POINTS: usize = 100;
