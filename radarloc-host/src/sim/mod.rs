//! The FMCW radar world simulator: a procedural town, traversals of a
//! closed route through it, and a Navtech CTS350-X model, written in the
//! Oxford Radar RobotCar layout so that the same code reads simulated and
//! real sequences.
//!
//! - [`town`]: roads, blocks, facades, walls, fences, hedges, poles, trees,
//!   parking; the route.
//! - [`route`]: the route as a smooth path; a traversal's motion on it.
//! - [`traversal`]: what differs between traversals (lane, speed, start,
//!   direction, parked cars, road users, weather).
//! - [`days`]: what else changes between days (`v2`): parking occupancy
//!   and vans, traffic with lorries and vehicles driving with the car,
//!   roadworks, foliage by season.
//! - [`radar`]: the sensor model; [`sensor`]: the `v2` sensor effects
//!   (aspect-dependent texture, interference, gain, encoder jitter).
//!   [`scene`]: ray casting. [`geom`]: 2-D shapes.
//! - [`records`]: INS, GPS and radar odometry from the motion.
//! - [`stats`]: statistics of scans beside the real ones.
//! - [`map`]: a top-view picture of the town and the route.
//! - [`simulate`]: the whole dataset, deterministic from the seed.

pub mod days;
pub mod geom;
pub mod map;
pub mod radar;
pub mod records;
pub mod route;
pub mod scene;
pub mod sensor;
pub mod stats;
pub mod town;
pub mod traversal;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

use crate::dataset::oxford::{
    write_csv, write_timestamps, OxfordError, RadarScan, Result, ScanTimestamp, Sequence,
};
use radar::{Condition, Radar, Scene, TURN_US};
use route::Path as RoutePath;
use town::Town;
use traversal::{Direction, Split, Traversal, TraversalSpec};

/// Which simulator made a dataset. `v1` stays reproducible bit for bit so
/// that its figures stay comparable; `v2` (the default) adds the days that
/// differ ([`days`]) and the sensor effects ([`sensor`]), and spreads the
/// traversals over a year.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimVersion {
    /// The first simulator (the benchmark of the models shipped before `v2`).
    V1,
    /// Days that differ as real ones do.
    #[default]
    V2,
}

impl SimVersion {
    /// Whether this is `v1` (`world.json` then omits the version).
    pub fn is_v1(&self) -> bool {
        *self == Self::V1
    }

    /// `v1` or `v2`.
    pub fn tag(self) -> &'static str {
        match self {
            Self::V1 => "v1",
            Self::V2 => "v2",
        }
    }
}

impl std::str::FromStr for SimVersion {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "v1" => Ok(Self::V1),
            "v2" => Ok(Self::V2),
            _ => Err(format!("unknown simulator version {s} (v1 or v2)")),
        }
    }
}

impl std::fmt::Display for SimVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.tag())
    }
}

/// What to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Seed of the town and of every traversal.
    pub seed: u64,
    /// Route length, km (at least).
    pub route_km: f64,
    /// Traversals; the first half (rounded up) are training traversals.
    pub traversals: usize,
    /// Validation traversals appended after `traversals` (so the others
    /// stay the same traversals whatever this is).
    pub validation: usize,
    /// Further training traversals appended after the validation ones.
    pub extra_train: usize,
    /// Generalization traversals appended after those: the route driven
    /// backwards, on the other side of every road.
    pub generalization: usize,
    /// The simulator.
    pub version: SimVersion,
    /// Scans per traversal (`None`: one full loop of the route).
    pub scans: Option<usize>,
    /// Write only the traversals of these names (empty: all). The others
    /// are still generated (cheap) so every traversal stays the one its
    /// index makes, and `world.json` still describes them all.
    pub only: Vec<String>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            route_km: 2.0,
            traversals: 10,
            validation: 0,
            extra_train: 0,
            generalization: 0,
            version: SimVersion::V2,
            scans: None,
            only: Vec::new(),
        }
    }
}

/// The town, its route and the radar.
#[derive(Clone, Debug)]
pub struct World {
    /// Seed.
    pub seed: u64,
    /// The town.
    pub town: Town,
    /// The route's path.
    pub path: RoutePath,
    /// The sensor.
    pub radar: Radar,
    /// The simulator version its traversals are drawn with.
    pub version: SimVersion,
}

impl World {
    /// The world of `seed` with a route of at least `route_km`.
    pub fn generate(seed: u64, route_km: f64, version: SimVersion) -> Self {
        let town = Town::generate(seed, route_km * 1000.0);
        let path = RoutePath::of(&town);
        Self {
            seed,
            town,
            path,
            radar: Radar::default(),
            version,
        }
    }

    /// The traversal specs of `cfg`: dataset-style names, splits and weather.
    pub fn traversal_specs(&self, cfg: &SimConfig) -> Vec<TraversalSpec> {
        let train = cfg.traversals.div_ceil(2);
        let val_end = cfg.traversals + cfg.validation;
        let extra_end = val_end + cfg.extra_train;
        (0..extra_end + cfg.generalization)
            .map(|k| {
                let (split, i) = if k < train {
                    (Split::Train, k)
                } else if k < cfg.traversals {
                    (Split::Test, k - train)
                } else if k < val_end {
                    (Split::Validation, k - cfg.traversals)
                } else if k < extra_end {
                    // Continues the base training traversals' weather cycle.
                    (Split::Train, train + k - val_end)
                } else {
                    (Split::Generalization, k - extra_end)
                };
                let condition = match split {
                    Split::Train => [Condition::Sun, Condition::Overcast, Condition::Rain][i % 3],
                    Split::Test => [Condition::Rain, Condition::Sun, Condition::Overcast][i % 3],
                    Split::Validation => {
                        [Condition::Overcast, Condition::Rain, Condition::Sun][i % 3]
                    }
                    Split::Generalization => {
                        [Condition::Sun, Condition::Overcast, Condition::Rain][i % 3]
                    }
                };
                // One traversal a day from 2019-01-10 (`v1`), or one every
                // 13 days, round the year (`v2`: the seasons differ), at a
                // seeded time of day.
                let seed = self.seed.wrapping_mul(1_000_003).wrapping_add(k as u64 + 1);
                let second_of_day =
                    8 * 3600 + (seed.wrapping_mul(2_654_435_761) % (9 * 3600)) as i64;
                let days_after = match self.version {
                    SimVersion::V1 => k as i64,
                    SimVersion::V2 => 13 * k as i64,
                };
                let (year, month, day_of_month) = civil_from_days(17_906 + days_after);
                let start_us = (1_547_078_400 + days_after * 86_400 + second_of_day) * 1_000_000;
                let (h, m, s) = (
                    second_of_day / 3600,
                    second_of_day / 60 % 60,
                    second_of_day % 60,
                );
                TraversalSpec {
                    name: format!("{year}-{month:02}-{day_of_month:02}-{h:02}-{m:02}-{s:02}"),
                    split,
                    condition,
                    seed,
                    start_us,
                    direction: if split == Split::Generalization {
                        Direction::Reverse
                    } else {
                        Direction::Forward
                    },
                }
            })
            .collect()
    }

    /// Seconds of motion a traversal of `scans` needs (one loop if `None`).
    fn duration(&self, scans: Option<usize>) -> f64 {
        match scans {
            Some(n) => n as f64 * TURN_US as f64 * 1e-6 + 2.0,
            // One loop at the slowest cruise speed, with stops.
            None => self.path.length() / 5.0 + 120.0,
        }
    }

    /// The traversal of `spec`, long enough for `scans`.
    pub fn traversal(&self, spec: TraversalSpec, scans: Option<usize>) -> Traversal {
        Traversal::new(
            spec,
            &self.town,
            &self.path,
            self.duration(scans),
            self.seed,
            self.version,
        )
    }

    /// Scan `index` of traversal `tr`.
    pub fn scan(&self, tr: &Traversal, index: usize) -> RadarScan {
        let t0 = index as f64 * TURN_US as f64 * 1e-6;
        let [n, e, ..] = tr.motion.pose(&self.path, t0);
        let movers = tr.movers_at(&self.path, t0 + 0.125, geom::Vec2::new(n, e), 175.0);
        let scene = Scene {
            statics: &tr.scene,
            dynamic: &movers,
        };
        let pose = |t: f64| tr.motion.pose(&self.path, t);
        let seed = tr.spec.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ index as u64;
        self.radar.scan_with(
            scene,
            &pose,
            t0,
            tr.spec.start_us + (t0 * 1e6).round() as i64,
            tr.spec.condition,
            seed,
            &tr.sensor,
        )
    }

    /// Scans in traversal `tr` for `scans` (one loop of the route if `None`).
    pub fn scans_in(&self, tr: &Traversal, scans: Option<usize>) -> usize {
        scans.unwrap_or_else(|| {
            let turn = TURN_US as f64 * 1e-6;
            let mut k = 0;
            let d0 = tr.motion.pose(&self.path, 0.0);
            let mut travelled = 0.0;
            let mut last = d0;
            while travelled < self.path.length() && (k as f64) * turn < tr.motion.duration() - 1.0 {
                k += 1;
                let p = tr.motion.pose(&self.path, k as f64 * turn);
                travelled += (p[0] - last[0]).hypot(p[1] - last[1]);
                last = p;
            }
            k
        })
    }
}

/// What `world.json` holds.
#[derive(Debug, Serialize)]
struct WorldFile<'a> {
    #[serde(skip_serializing_if = "SimVersion::is_v1")]
    version: SimVersion,
    seed: u64,
    route_length_m: f64,
    route_junctions: usize,
    town_extent_m: [f64; 2],
    objects: std::collections::BTreeMap<String, usize>,
    parking_slots: usize,
    traversals: Vec<TraversalFile<'a>>,
}

#[derive(Debug, Serialize)]
struct TraversalFile<'a> {
    #[serde(flatten)]
    spec: &'a TraversalSpec,
    scans: usize,
    lane_offset_m: f64,
    cruise_mps: f64,
    start_along_route_m: f64,
    road_users: usize,
    parked_cars: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    day: Option<&'a days::DayScene>,
    #[serde(skip_serializing_if = "sensor::SensorDay::is_v1")]
    sensor: sensor::SensorDay,
}

/// Writes one traversal's sequence folder; `tick` is called after each scan.
pub fn write_traversal(
    world: &World,
    tr: &Traversal,
    scans: usize,
    dir: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<()> {
    let mkdir = |p: &Path| std::fs::create_dir_all(p).map_err(|e| OxfordError::io(p, e));
    for sub in [Sequence::RADAR_DIR, "gps", "gt"] {
        mkdir(&dir.join(sub))?;
    }
    let mut stamps = Vec::with_capacity(scans);
    for k in 0..scans {
        let scan = world.scan(tr, k);
        let ts = scan.timestamp_us();
        let path = dir.join(Sequence::RADAR_DIR).join(format!("{ts}.png"));
        std::fs::write(&path, scan.encode_png_with(png::Compression::Fast))
            .map_err(|e| OxfordError::io(&path, e))?;
        stamps.push(ScanTimestamp {
            timestamp: ts,
            flag: 1,
        });
        tick();
    }
    write_timestamps(&dir.join(Sequence::TIMESTAMPS), &stamps)?;
    let start = tr.spec.start_us;
    let pose = |t: f64| tr.motion.pose(&world.path, t);
    let end = scans as f64 * TURN_US as f64 * 1e-6;
    let ins: Vec<_> = (-5..=((end * 50.0) as i64 + 5))
        .map(|i| records::ins_record(&pose, start, i as f64 / 50.0))
        .collect();
    write_csv(&dir.join(Sequence::INS), &ins)?;
    let gps: Vec<_> = (-1..=((end * 5.0) as i64 + 1))
        .map(|i| records::gps_record(&pose, start, i as f64 / 5.0))
        .collect();
    write_csv(&dir.join(Sequence::GPS), &gps)?;
    let odometry: Vec<_> = stamps
        .windows(2)
        .map(|w| records::odometry_record(&pose, start, w[1].timestamp, w[0].timestamp))
        .collect();
    write_csv(&dir.join(Sequence::ODOMETRY), &odometry)?;
    let json = serde_json::to_string_pretty(&tr.spec).unwrap_or_default();
    std::fs::write(dir.join("sim.json"), json).map_err(|e| OxfordError::io(dir, e))
}

/// Simulates the dataset of `cfg` into `out` (one folder per traversal,
/// `world.json`, `map.png`), using up to `threads` threads; `tick(done,
/// total)` is called after every scan.
pub fn simulate(
    cfg: &SimConfig,
    out: &Path,
    threads: usize,
    tick: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<PathBuf>> {
    let world = World::generate(cfg.seed, cfg.route_km, cfg.version);
    std::fs::create_dir_all(out).map_err(|e| OxfordError::io(out, e))?;
    let traversals: Vec<Traversal> = world
        .traversal_specs(cfg)
        .into_iter()
        .map(|s| world.traversal(s, cfg.scans))
        .collect();
    let counts: Vec<usize> = traversals
        .iter()
        .map(|t| world.scans_in(t, cfg.scans))
        .collect();
    let wanted = |t: &Traversal| cfg.only.is_empty() || cfg.only.contains(&t.spec.name);
    if let Some(name) = cfg
        .only
        .iter()
        .find(|n| traversals.iter().all(|t| &t.spec.name != *n))
    {
        return Err(OxfordError::UnknownTraversal {
            path: out.join(name),
        });
    }
    let total: usize = traversals
        .iter()
        .zip(&counts)
        .filter(|(t, _)| wanted(t))
        .map(|(_, c)| c)
        .sum();
    let done = AtomicUsize::new(0);
    let next = AtomicUsize::new(0);
    let dirs: Vec<PathBuf> = traversals.iter().map(|t| out.join(&t.spec.name)).collect();
    let results: Vec<Result<()>> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads.max(1))
            .map(|_| {
                s.spawn(|| {
                    let mut res = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::SeqCst);
                        let Some(tr) = traversals.get(i) else { break };
                        if !wanted(tr) {
                            continue;
                        }
                        let tick_one = || tick(done.fetch_add(1, Ordering::SeqCst) + 1, total);
                        res.push(write_traversal(&world, tr, counts[i], &dirs[i], &tick_one));
                    }
                    res
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_default())
            .collect()
    });
    results.into_iter().collect::<Result<Vec<()>>>()?;
    let mut objects = std::collections::BTreeMap::new();
    for p in &world.town.statics {
        *objects
            .entry(format!("{:?}", p.kind).to_lowercase())
            .or_insert(0) += 1;
    }
    let file = WorldFile {
        version: cfg.version,
        seed: cfg.seed,
        route_length_m: world.path.length(),
        route_junctions: world.town.route.len(),
        town_extent_m: [
            world.town.rows.last().copied().unwrap_or(0.0) - world.town.rows[0],
            world.town.cols.last().copied().unwrap_or(0.0) - world.town.cols[0],
        ],
        objects,
        parking_slots: world.town.parking.len(),
        traversals: traversals
            .iter()
            .zip(&counts)
            .map(|(t, &scans)| TraversalFile {
                spec: &t.spec,
                scans,
                lane_offset_m: t.motion.lane_offset,
                cruise_mps: t.motion.cruise,
                start_along_route_m: t.motion.start_s,
                road_users: t.movers.len(),
                parked_cars: t
                    .scene
                    .primitives()
                    .iter()
                    .filter(|p| p.kind == geom::Kind::ParkedCar)
                    .count()
                    / 4,
                day: t.day.as_ref(),
                sensor: t.sensor,
            })
            .collect(),
    };
    let json = serde_json::to_string_pretty(&file).unwrap_or_default();
    std::fs::write(out.join("world.json"), json).map_err(|e| OxfordError::io(out, e))?;
    map::write_map(&world, &traversals, &out.join("map.png"))?;
    Ok(traversals
        .iter()
        .zip(dirs)
        .filter(|(t, _)| wanted(t))
        .map(|(_, d)| d)
        .collect())
}

/// (year, month, day) of `days` after 1970-01-01 (proleptic Gregorian;
/// H. Hinnant's `civil_from_days`).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests;
