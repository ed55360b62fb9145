//! The FMCW radar world simulator: a procedural town, traversals of a
//! closed route through it, and a Navtech CTS350-X model, written in the
//! Oxford Radar RobotCar layout so that the same code reads simulated and
//! real sequences.
//!
//! - [`town`]: roads, blocks, facades, walls, fences, hedges, poles, trees,
//!   parking; the route.
//! - [`route`]: the route as a smooth path; a traversal's motion on it.
//! - [`traversal`]: what differs between traversals (lane, speed, start,
//!   parked cars, road users, weather).
//! - [`radar`]: the sensor model. [`scene`]: ray casting. [`geom`]: 2-D shapes.
//! - [`records`]: INS, GPS and radar odometry from the motion.
//! - [`stats`]: statistics of scans beside the real ones.
//! - [`map`]: a top-view picture of the town and the route.
//! - [`simulate`]: the whole dataset, deterministic from the seed.

pub mod geom;
pub mod map;
pub mod radar;
pub mod records;
pub mod route;
pub mod scene;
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
use traversal::{Split, Traversal, TraversalSpec};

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
}

impl World {
    /// The world of `seed` with a route of at least `route_km`.
    pub fn generate(seed: u64, route_km: f64) -> Self {
        let town = Town::generate(seed, route_km * 1000.0);
        let path = RoutePath::of(&town);
        Self {
            seed,
            town,
            path,
            radar: Radar::default(),
        }
    }

    /// The traversal specs of `cfg`: dataset-style names, splits and weather.
    pub fn traversal_specs(&self, cfg: &SimConfig) -> Vec<TraversalSpec> {
        let train = cfg.traversals.div_ceil(2);
        let val_end = cfg.traversals + cfg.validation;
        (0..val_end + cfg.extra_train)
            .map(|k| {
                let (split, i) = if k < train {
                    (Split::Train, k)
                } else if k < cfg.traversals {
                    (Split::Test, k - train)
                } else if k < val_end {
                    (Split::Validation, k - cfg.traversals)
                } else {
                    // Continues the base training traversals' weather cycle.
                    (Split::Train, train + k - val_end)
                };
                let condition = match split {
                    Split::Train => [Condition::Sun, Condition::Overcast, Condition::Rain][i % 3],
                    Split::Test => [Condition::Rain, Condition::Sun, Condition::Overcast][i % 3],
                    Split::Validation => {
                        [Condition::Overcast, Condition::Rain, Condition::Sun][i % 3]
                    }
                };
                // One traversal a day from 2019-01-10, at a seeded time of day.
                let seed = self.seed.wrapping_mul(1_000_003).wrapping_add(k as u64 + 1);
                let second_of_day =
                    8 * 3600 + (seed.wrapping_mul(2_654_435_761) % (9 * 3600)) as i64;
                let day = 10 + k as i64;
                // Days past the 31st run into February (k ≥ 22).
                let (month, day_of_month) = if day > 31 { (2, day - 31) } else { (1, day) };
                let start_us = (1_547_078_400 + (day - 10) * 86_400 + second_of_day) * 1_000_000;
                let (h, m, s) = (
                    second_of_day / 3600,
                    second_of_day / 60 % 60,
                    second_of_day % 60,
                );
                TraversalSpec {
                    name: format!("2019-{month:02}-{day_of_month:02}-{h:02}-{m:02}-{s:02}"),
                    split,
                    condition,
                    seed,
                    start_us,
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
        )
    }

    /// Scan `index` of traversal `tr`.
    pub fn scan(&self, tr: &Traversal, index: usize) -> RadarScan {
        let t0 = index as f64 * TURN_US as f64 * 1e-6;
        let [n, e, ..] = tr.motion.pose(&self.path, t0);
        let movers = tr.movers_at(t0 + 0.125, geom::Vec2::new(n, e), 175.0);
        let scene = Scene {
            statics: &tr.scene,
            dynamic: &movers,
        };
        let pose = |t: f64| tr.motion.pose(&self.path, t);
        let seed = tr.spec.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ index as u64;
        self.radar.scan(
            scene,
            &pose,
            t0,
            tr.spec.start_us + (t0 * 1e6).round() as i64,
            tr.spec.condition,
            seed,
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
    let world = World::generate(cfg.seed, cfg.route_km);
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

#[cfg(test)]
mod tests;
