//! One traversal of the route: its name, split, weather, motion, which
//! parking slots are taken, and its own moving road users.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::days::DayScene;
use super::geom::{rectangle, Kind, Primitive, Shape, Vec2};
use super::radar::Condition;
use super::route::{Motion, Path};
use super::scene::StaticIndex;
use super::sensor::SensorDay;
use super::town::{materials, Town, PAVEMENT, ROAD_HALF_WIDTH};
use super::SimVersion;

/// Training, validation or held-out test traversal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Used for training.
    Train,
    /// Held out.
    Test,
    /// Held out from training, used to choose epochs and settings (never
    /// one of the test traversals).
    Validation,
    /// Held out, and driven where no training traversal drove: the route
    /// backwards, in the other lane (reported apart from the test split).
    Generalization,
}

/// Which way a traversal drives the route.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// The route's own direction (every training traversal).
    #[default]
    Forward,
    /// Backwards, keeping left: the other side of every road.
    Reverse,
}

impl Direction {
    /// Whether this is [`Direction::Forward`] (`sim.json` leaves it out then).
    pub fn is_forward(&self) -> bool {
        *self == Self::Forward
    }
}

/// What a traversal is, as written to `world.json` and `<seq>/sim.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraversalSpec {
    /// Folder name, dataset style (`2019-01-14-12-05-52`).
    pub name: String,
    /// Train, validation or test.
    pub split: Split,
    /// Weather.
    pub condition: Condition,
    /// RNG seed of everything that differs between traversals.
    pub seed: u64,
    /// UNIX µs of t = 0.
    pub start_us: i64,
    /// Which way it drives.
    #[serde(default, skip_serializing_if = "Direction::is_forward")]
    pub direction: Direction,
}

/// A road user moving along a straight road.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mover {
    /// What it is.
    pub kind: MoverKind,
    /// Position at t = 0.
    pub origin: Vec2,
    /// Direction of travel (unit).
    pub direction: Vec2,
    /// Speed, m/s.
    pub speed: f64,
    /// Distance after which it wraps back to `origin` (the road's length).
    pub span: f64,
    /// Distance from `origin` at t = 0.
    pub phase: f64,
}

/// Kinds of road users.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MoverKind {
    /// Car.
    Car,
    /// Bus.
    Bus,
    /// Rigid lorry (simulator `v2`).
    Lorry,
    /// Cyclist.
    Cyclist,
    /// Pedestrian.
    Pedestrian,
}

impl Mover {
    /// Its primitives at `t`.
    pub fn at(&self, t: f64) -> Vec<Primitive> {
        let c = self.origin.add(
            self.direction
                .scale((self.phase + self.speed * t).rem_euclid(self.span)),
        );
        let h = self.direction.y.atan2(self.direction.x);
        let m = |shape| Primitive {
            shape,
            material: materials::CAR,
            kind: Kind::Mover,
        };
        match self.kind {
            MoverKind::Car => rectangle(c, h, 4.5, 1.8).map(m).to_vec(),
            MoverKind::Bus => rectangle(c, h, 11.0, 2.5).map(m).to_vec(),
            MoverKind::Lorry => rectangle(c, h, 10.0, 2.55).map(m).to_vec(),
            MoverKind::Cyclist | MoverKind::Pedestrian => vec![Primitive {
                shape: Shape::Circle {
                    c,
                    r: if self.kind == MoverKind::Cyclist {
                        0.45
                    } else {
                        0.3
                    },
                },
                material: materials::PERSON,
                kind: Kind::Mover,
            }],
        }
    }
}

/// A traversal ready to simulate.
#[derive(Clone, Debug)]
pub struct Traversal {
    /// Its spec.
    pub spec: TraversalSpec,
    /// How it drives.
    pub motion: Motion,
    /// The static world plus the cars parked this time, indexed.
    pub scene: StaticIndex,
    /// Its road users.
    pub movers: Vec<Mover>,
    /// What this day changes in the scene (`v2`; `None` in `v1`).
    pub day: Option<DayScene>,
    /// The sensor on this traversal ([`SensorDay::V1`] in `v1`).
    pub sensor: SensorDay,
}

/// Mover kinds by percentile of a draw in 0..100: `v1`.
const V1_KINDS: [(u32, MoverKind); 4] = [
    (54, MoverKind::Car),
    (62, MoverKind::Bus),
    (77, MoverKind::Cyclist),
    (99, MoverKind::Pedestrian),
];
/// `v2`: lorries too (UK urban traffic counts: about 5 % goods vehicles
/// over 3.5 t, 2–3 % buses; cyclists and pedestrians as `v1`).
const V2_KINDS: [(u32, MoverKind); 5] = [
    (51, MoverKind::Car),
    (57, MoverKind::Bus),
    (63, MoverKind::Lorry),
    (77, MoverKind::Cyclist),
    (99, MoverKind::Pedestrian),
];

/// Day of the year (0 = 1 January) of UNIX µs `us`.
pub fn day_of_year(us: i64) -> f64 {
    let days = us as f64 * 1e-6 / 86_400.0;
    // 365.2425-day years from 1970-01-01.
    (days - 365.2425 * (days / 365.2425).floor()).max(0.0)
}

impl Traversal {
    /// Draws everything that is specific to this traversal.
    pub fn new(
        spec: TraversalSpec,
        town: &Town,
        path: &Path,
        duration: f64,
        town_seed: u64,
        version: SimVersion,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed ^ 0x7A_AE);
        let reverse = spec.direction == Direction::Reverse;
        let motion = Motion::new(path, spec.seed, duration, town_seed, reverse);
        let count = ((town.rows.len() + town.cols.len()) * 6) as u32;
        let (scene, movers, day, sensor) = match version {
            SimVersion::V1 => {
                let parked = town
                    .parking
                    .iter()
                    .filter(|_| rng.random_bool(0.65))
                    .flat_map(|slot| slot.car());
                let scene = StaticIndex::new(town.statics.iter().copied().chain(parked).collect());
                let movers = draw_movers(&mut rng, town, count, &V1_KINDS);
                (scene, movers, None, SensorDay::V1)
            }
            SimVersion::V2 => {
                let day = DayScene::draw(spec.seed, day_of_year(spec.start_us), path, duration);
                let scene = StaticIndex::new(day.statics(town, path, &mut rng));
                let count = (f64::from(count) * day.traffic_factor).round() as u32;
                let movers = draw_movers(&mut rng, town, count, &V2_KINDS);
                (scene, movers, Some(day), SensorDay::draw(spec.seed))
            }
        };
        Self {
            spec,
            motion,
            scene,
            movers,
            day,
            sensor,
        }
    }

    /// The movers near `centre` at `t` (within `reach` m, but none within
    /// 6 m: nothing drives through the sensor), and this day's vehicles
    /// driving with the car (`v2`).
    pub fn movers_at(&self, path: &Path, t: f64, centre: Vec2, reach: f64) -> Vec<Primitive> {
        let centre_of = |p: &Primitive| match p.shape {
            Shape::Segment { a, b } => a.add(b).scale(0.5),
            Shape::Circle { c, .. } => c,
        };
        let mut out = Vec::new();
        for m in &self.movers {
            let prims = m.at(t);
            let d = prims
                .first()
                .map_or(f64::INFINITY, |p| centre_of(p).sub(centre).norm());
            if d > 6.0 && d < reach {
                out.extend(prims);
            }
        }
        if let Some(day) = &self.day {
            out.extend(day.companions_at(
                path,
                t,
                self.motion.arc_at(t),
                self.motion.sign(),
                self.motion.lane_offset,
            ));
        }
        out
    }
}

/// `count` road users on the town's roads, kinds by `kinds` (percentile
/// upper bounds of a draw in 0..100).
fn draw_movers(
    rng: &mut ChaCha8Rng,
    town: &Town,
    count: u32,
    kinds: &[(u32, MoverKind)],
) -> Vec<Mover> {
    let (x0, x1) = (town.rows[0], *town.rows.last().unwrap_or(&0.0));
    let (y0, y1) = (town.cols[0], *town.cols.last().unwrap_or(&0.0));
    (0..count)
        .map(|_| {
            let draw: u32 = rng.random_range(0..100);
            let kind = kinds
                .iter()
                .find(|(upto, _)| draw <= *upto)
                .map_or(MoverKind::Pedestrian, |k| k.1);
            let forward = rng.random_bool(0.5);
            let sign = if forward { 1.0 } else { -1.0 };
            let (lateral, speed) = match kind {
                MoverKind::Car => (3.0, rng.random_range(5.0..12.0)),
                MoverKind::Bus | MoverKind::Lorry => (3.2, rng.random_range(5.0..9.0)),
                MoverKind::Cyclist => (ROAD_HALF_WIDTH - 1.0, rng.random_range(3.5..6.5)),
                MoverKind::Pedestrian => {
                    (ROAD_HALF_WIDTH + PAVEMENT * 0.5, rng.random_range(1.0..1.6))
                }
            };
            // Keep left: the lateral offset is to the left of travel.
            // An east–west or a north–south road, entered from its end.
            let (edge, direction, span) = if rng.random_bool(0.5) {
                let x = town.rows[rng.random_range(0..town.rows.len())];
                (
                    Vec2::new(x, if forward { y0 } else { y1 }),
                    Vec2::new(0.0, sign),
                    y1 - y0,
                )
            } else {
                let y = town.cols[rng.random_range(0..town.cols.len())];
                (
                    Vec2::new(if forward { x0 } else { x1 }, y),
                    Vec2::new(sign, 0.0),
                    x1 - x0,
                )
            };
            let mut m = Mover {
                kind,
                origin: edge.add(direction.left().scale(lateral)),
                direction,
                speed,
                span: span.max(1.0),
                phase: 0.0,
            };
            // Somewhere along its road at t = 0 (it wraps at the town's edge).
            m.phase = rng.random_range(0.0..m.span);
            m
        })
        .collect()
}
