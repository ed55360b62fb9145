//! What changes in the scene between two days on one route (simulator
//! `v2`): how full the kerbside parking is and with what, how much traffic
//! there is (lorries among it, and vehicles that drive ahead of or behind
//! the car for a while and hide what lies beyond them), roadworks and other
//! temporary objects, and how much foliage the trees carry at that time of
//! year. Everything is drawn from the traversal's seed and date, so a
//! traversal is the same every time it is simulated.
//!
//! The parameters and their sources are in `docs/simulator.md` ("Days that
//! differ"); the ranges are chosen to span what the sources report, not
//! fitted to a figure.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::geom::{rectangle, Kind, Material, Primitive, Shape, Vec2};
use super::route::Path;
use super::town::{materials, ParkingSlot, Town, ROAD_HALF_WIDTH};

/// A parked vehicle's footprint and what it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Parked {
    /// A car, 4.4 m × 1.8 m (the `v1` only kind).
    Car,
    /// A panel van, 5.5 m × 2.0 m.
    Van,
}

/// The roadworks and temporary objects of one site.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Roadworks {
    /// Arc length of the site's start along the route, m.
    pub along_m: f64,
    /// Its length along the road, m.
    pub length_m: f64,
    /// Left (+1) or right (−1) of the route's direction.
    pub side: f64,
    /// Whether a skip stands at the site.
    pub skip: bool,
}

/// A vehicle that drives ahead of or behind the car for a while.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Companion {
    /// When it joins, s from the traversal's start.
    pub from_s: f64,
    /// When it leaves.
    pub to_s: f64,
    /// Gap between the two centres along the route, m (negative: behind).
    pub gap_m: f64,
    /// Its length and width, m.
    pub size_m: [f64; 2],
}

/// Everything of the scene that one day changes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DayScene {
    /// Share of the parking slots taken.
    pub parking_occupancy: f64,
    /// Share of the parked vehicles that are vans.
    pub van_share: f64,
    /// Road users relative to the `v1` count.
    pub traffic_factor: f64,
    /// Foliage on the trees: 0 bare (winter), 1 full leaf (summer).
    pub foliage: f64,
    /// Roadworks sites.
    pub roadworks: Vec<Roadworks>,
    /// Vehicles driving with the car.
    pub companions: Vec<Companion>,
}

/// Parking occupancy range: UK kerbside surveys report from about 40 %
/// (off-peak, residential daytime) to over 90 % (evenings, town centres).
pub const OCCUPANCY: (f64, f64) = (0.4, 0.92);
/// Traffic relative to `v1`: quiet Sunday morning to peak hour.
pub const TRAFFIC: (f64, f64) = (0.5, 1.8);
/// Roadworks sites per km of route on one day.
pub const ROADWORKS_PER_KM: (f64, f64) = (0.5, 2.5);
/// Vehicles joining the car per minute of driving.
pub const COMPANIONS_PER_MIN: f64 = 1.2;

/// Foliage at `day_of_year` (0 = 1 January): bare from December to
/// March, full from June to September, leaf-out in April–May and leaf-fall
/// in October–November (UK deciduous street trees).
pub fn foliage_at(day_of_year: f64) -> f64 {
    let ramp = |x: f64, a: f64, b: f64| ((x - a) / (b - a)).clamp(0.0, 1.0);
    let d = day_of_year.rem_euclid(365.0);
    let up = ramp(d, 90.0, 151.0);
    let down = 1.0 - ramp(d, 274.0, 335.0);
    // Smoothstep: leaf-out and leaf-fall start and end slowly.
    let f = up.min(down);
    f * f * (3.0 - 2.0 * f)
}

impl DayScene {
    /// The day of traversal `seed` on `day_of_year`, on `path` (`duration`
    /// seconds of driving).
    pub fn draw(seed: u64, day_of_year: f64, path: &Path, duration: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xDA75_CE7E);
        let parking_occupancy = rng.random_range(OCCUPANCY.0..OCCUPANCY.1);
        let van_share = rng.random_range(0.05..0.25);
        let traffic_factor = rng.random_range(TRAFFIC.0..TRAFFIC.1);
        let km = path.length() / 1000.0;
        let sites =
            (km * rng.random_range(ROADWORKS_PER_KM.0..ROADWORKS_PER_KM.1)).round() as usize;
        let roadworks = (0..sites)
            .map(|_| Roadworks {
                along_m: rng.random_range(0.0..path.length()),
                length_m: rng.random_range(12.0..36.0),
                side: if rng.random_bool(0.5) { 1.0 } else { -1.0 },
                skip: rng.random_bool(0.5),
            })
            .collect();
        let mut companions = Vec::new();
        let mut t = 0.0;
        loop {
            // Exponential waits: joining vehicles form a Poisson process.
            t += -(1.0 - rng.random::<f64>()).ln() * 60.0 / COMPANIONS_PER_MIN;
            if t >= duration {
                break;
            }
            let stay = rng.random_range(8.0..40.0);
            let ahead = rng.random_bool(0.6);
            let gap = rng.random_range(9.0..28.0);
            // Cars, buses, rigid lorries (their lengths and widths).
            let size_m = match rng.random_range(0..10) {
                0..=4 => [4.5, 1.8],
                5..=6 => [11.0, 2.5],
                _ => [10.0, 2.55],
            };
            companions.push(Companion {
                from_s: t,
                to_s: t + stay,
                gap_m: if ahead { gap } else { -gap },
                size_m,
            });
            t += stay;
        }
        Self {
            parking_occupancy,
            van_share,
            traffic_factor,
            foliage: foliage_at(day_of_year),
            roadworks,
            companions,
        }
    }

    /// The town's statics as this day has them: foliage scaled, plus
    /// roadworks; then the vehicles parked today.
    pub fn statics(&self, town: &Town, path: &Path, rng: &mut ChaCha8Rng) -> Vec<Primitive> {
        let mut out: Vec<Primitive> = town.statics.iter().map(|p| self.season(*p)).collect();
        for site in &self.roadworks {
            out.extend(site.primitives(path));
        }
        for slot in &town.parking {
            if rng.random_bool(self.parking_occupancy) {
                let kind = if rng.random_bool(self.van_share) {
                    Parked::Van
                } else {
                    Parked::Car
                };
                out.extend(parked(slot, kind));
            }
        }
        out
    }

    /// A canopy or hedge with this day's foliage. Leaves add backscatter
    /// and attenuate what is behind them (ITU-R P.833: attenuation through
    /// trees in leaf is several times that out of leaf); a bare tree is its
    /// branches (kept: the canopy's scatterers) and a thin crown.
    fn season(&self, p: Primitive) -> Primitive {
        let f = self.foliage;
        match (p.kind, p.shape) {
            (Kind::Canopy, Shape::Circle { c, r }) if p.material == materials::CANOPY => {
                Primitive {
                    shape: Shape::Circle {
                        c,
                        r: r * (0.7 + 0.3 * f),
                    },
                    material: Material {
                        reflectivity_db: 9.0 + 8.0 * f,
                        roughness: 1.0,
                        transmission: 0.9 - 0.25 * f,
                    },
                    kind: p.kind,
                }
            }
            (Kind::Hedge, _) => Primitive {
                material: Material {
                    reflectivity_db: p.material.reflectivity_db - 3.0 + 5.0 * f,
                    transmission: (p.material.transmission + 0.15 - 0.25 * f).clamp(0.1, 0.9),
                    ..p.material
                },
                ..p
            },
            _ => p,
        }
    }

    /// The companions' primitives at `t` beside a car at arc length
    /// `s_car` (`sign` −1 when it drives the route backwards) in lane
    /// `lane` (m left of the centreline, along its own travel).
    pub fn companions_at(
        &self,
        path: &Path,
        t: f64,
        s_car: f64,
        sign: f64,
        lane: f64,
    ) -> Vec<Primitive> {
        self.companions
            .iter()
            .filter(|c| t >= c.from_s && t < c.to_s)
            .flat_map(|c| {
                let (centre, yaw) = path.at(s_car + sign * c.gap_m);
                let yaw = if sign < 0.0 {
                    yaw + std::f64::consts::PI
                } else {
                    yaw
                };
                let at = centre.add(Vec2::heading(yaw).left().scale(lane));
                rectangle(at, yaw, c.size_m[0], c.size_m[1]).map(|shape| Primitive {
                    shape,
                    material: materials::CAR,
                    kind: Kind::Mover,
                })
            })
            .collect()
    }
}

/// The sides of a vehicle of `kind` parked in `slot`.
pub fn parked(slot: &ParkingSlot, kind: Parked) -> [Primitive; 4] {
    let [l, w] = match kind {
        Parked::Car => [4.4, 1.8],
        Parked::Van => [5.5, 2.0],
    };
    rectangle(slot.centre, slot.heading, l, w).map(|shape| Primitive {
        shape,
        material: materials::CAR,
        kind: Kind::ParkedCar,
    })
}

/// Temporary barrier panels (steel mesh on feet): strong, partly open.
pub const BARRIER: Material = Material {
    reflectivity_db: 27.0,
    roughness: 0.5,
    transmission: 0.5,
};
/// Traffic cones: small, weak plastic.
pub const CONE: Material = Material {
    reflectivity_db: 12.0,
    roughness: 1.0,
    transmission: 0.4,
};
/// A steel skip: strong, opaque.
pub const SKIP: Material = Material {
    reflectivity_db: 36.0,
    roughness: 0.35,
    transmission: 0.0,
};

impl Roadworks {
    /// Barrier panels along the kerb lane (2 m panels with 0.2 m gaps),
    /// a taper of cones ahead of them, and a skip if there is one.
    pub fn primitives(&self, path: &Path) -> Vec<Primitive> {
        let mut out = Vec::new();
        let lateral = self.side * (ROAD_HALF_WIDTH - 1.4);
        let point = |s: f64, off: f64| {
            let (c, yaw) = path.at(s);
            (c.add(Vec2::heading(yaw).left().scale(off)), yaw)
        };
        let mut s = self.along_m;
        while s < self.along_m + self.length_m {
            let (a, _) = point(s, lateral);
            let (b, _) = point(s + 2.0, lateral);
            out.push(Primitive {
                shape: Shape::Segment { a, b },
                material: BARRIER,
                kind: Kind::Clutter,
            });
            s += 2.2;
        }
        // A taper of cones: from the kerb out to the barrier line.
        for k in 0..5 {
            let f = f64::from(k) / 4.0;
            let (c, _) = point(
                self.along_m - 12.0 + 3.0 * f64::from(k),
                self.side * (ROAD_HALF_WIDTH - 0.4 - f * 1.0),
            );
            out.push(Primitive {
                shape: Shape::Circle { c, r: 0.18 },
                material: CONE,
                kind: Kind::Clutter,
            });
        }
        if self.skip {
            let (c, yaw) = point(
                self.along_m + self.length_m * 0.5,
                self.side * (ROAD_HALF_WIDTH - 0.3),
            );
            out.extend(rectangle(c, yaw, 3.6, 1.8).map(|shape| Primitive {
                shape,
                material: SKIP,
                kind: Kind::Clutter,
            }));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SimConfig, SimVersion, World};

    fn world() -> World {
        World::generate(5, 0.8, SimVersion::V2)
    }

    #[test]
    fn foliage_follows_the_season() {
        assert_eq!(foliage_at(15.0), 0.0, "January: bare");
        assert_eq!(foliage_at(200.0), 1.0, "July: full leaf");
        let (april, may) = (foliage_at(110.0), foliage_at(140.0));
        assert!(0.0 < april && april < may && may < 1.0, "{april} {may}");
        assert!(foliage_at(300.0) < 1.0 && foliage_at(300.0) > foliage_at(330.0));
    }

    #[test]
    fn days_differ_in_parking_traffic_roadworks_and_companions() {
        let w = world();
        let days: Vec<DayScene> = (0..6)
            .map(|k| DayScene::draw(100 + k, 10.0, &w.path, 600.0))
            .collect();
        for d in &days {
            assert!((OCCUPANCY.0..OCCUPANCY.1).contains(&d.parking_occupancy));
            assert!((TRAFFIC.0..TRAFFIC.1).contains(&d.traffic_factor));
            // 10 minutes of driving at 1.2 a minute, each staying 8–40 s.
            assert!(!d.companions.is_empty());
            for c in &d.companions {
                assert!(c.to_s > c.from_s && c.gap_m.abs() >= 9.0);
            }
        }
        let occupancy: Vec<f64> = days.iter().map(|d| d.parking_occupancy).collect();
        let spread = occupancy.iter().fold(0.0f64, |a, &b| a.max(b))
            - occupancy.iter().fold(1.0f64, |a, &b| a.min(b));
        assert!(
            spread > 0.1,
            "occupancy differs between days: {occupancy:?}"
        );
        assert!(days.iter().map(|d| d.roadworks.len()).sum::<usize>() > 0);
    }

    #[test]
    fn parked_vehicles_follow_the_occupancy_and_include_vans() {
        let w = world();
        let mut day = DayScene::draw(7, 10.0, &w.path, 60.0);
        day.roadworks.clear();
        let count = |occupancy: f64| {
            let d = DayScene {
                parking_occupancy: occupancy,
                van_share: 0.5,
                ..day.clone()
            };
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let prims = d.statics(&w.town, &w.path, &mut rng);
            let parked: Vec<&Primitive> =
                prims.iter().filter(|p| p.kind == Kind::ParkedCar).collect();
            let long = parked
                .iter()
                .filter(|p| match p.shape {
                    Shape::Segment { a, b } => (b.sub(a).norm() - 5.5).abs() < 1e-9,
                    Shape::Circle { .. } => false,
                })
                .count();
            (parked.len() / 4, long)
        };
        let slots = w.town.parking.len() as f64;
        let (low, _) = count(0.4);
        let (high, vans) = count(0.9);
        assert!((low as f64 / slots - 0.4).abs() < 0.05, "{low} of {slots}");
        assert!(
            (high as f64 / slots - 0.9).abs() < 0.05,
            "{high} of {slots}"
        );
        // Each van has two 5.5 m sides; about half the vehicles are vans.
        assert!(
            (vans as f64 / 2.0 / high as f64 - 0.5).abs() < 0.08,
            "{vans} {high}"
        );
    }

    #[test]
    fn winter_trees_are_thinner_and_more_transparent() {
        let w = world();
        let canopy = |foliage: f64| {
            let d = DayScene {
                foliage,
                ..DayScene::draw(3, 10.0, &w.path, 60.0)
            };
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            d.statics(&w.town, &w.path, &mut rng)
                .into_iter()
                .find_map(|p| match p.shape {
                    Shape::Circle { r, .. } if p.kind == Kind::Canopy && r > 1.0 => {
                        Some((r, p.material))
                    }
                    _ => None,
                })
                .unwrap()
        };
        let ((r0, m0), (r1, m1)) = (canopy(0.0), canopy(1.0));
        assert!(r0 < r1);
        assert!(m0.reflectivity_db < m1.reflectivity_db);
        assert!(m0.transmission > m1.transmission);
    }

    #[test]
    fn roadworks_stand_beside_the_route_and_companions_ahead() {
        let w = world();
        let site = Roadworks {
            along_m: 100.0,
            length_m: 20.0,
            side: 1.0,
            skip: true,
        };
        let prims = site.primitives(&w.path);
        // Ten panels, five cones, a skip's four sides.
        assert_eq!(prims.len(), 10 + 5 + 4);
        let (c, _) = w.path.at(110.0);
        for p in &prims {
            let at = match p.shape {
                Shape::Segment { a, .. } => a,
                Shape::Circle { c, .. } => c,
            };
            assert!(at.sub(c).norm() < 30.0, "{at:?} near {c:?}");
        }
        let day = DayScene {
            companions: vec![Companion {
                from_s: 0.0,
                to_s: 10.0,
                gap_m: 15.0,
                size_m: [10.0, 2.55],
            }],
            ..DayScene::draw(3, 10.0, &w.path, 60.0)
        };
        let (car, _) = w.path.at(50.0);
        let ahead = day.companions_at(&w.path, 5.0, 50.0, 1.0, 3.0);
        assert_eq!(ahead.len(), 4);
        let Shape::Segment { a, b } = ahead[0].shape else {
            panic!()
        };
        let d = a.add(b).scale(0.5).sub(car).norm();
        assert!((10.0..21.0).contains(&d), "{d}");
        assert!(day.companions_at(&w.path, 11.0, 50.0, 1.0, 3.0).is_empty());
    }

    #[test]
    fn v2_traversals_carry_a_day_and_v1_ones_do_not() {
        for (version, has_day) in [(SimVersion::V1, false), (SimVersion::V2, true)] {
            let w = World::generate(5, 0.8, version);
            let cfg = SimConfig {
                traversals: 2,
                scans: Some(2),
                version,
                generalization: 1,
                ..SimConfig::default()
            };
            let specs = w.traversal_specs(&cfg);
            let t = w.traversal(specs[0].clone(), cfg.scans);
            assert_eq!(t.day.is_some(), has_day);
            assert_eq!(t.sensor.is_v1(), !has_day);
            let g = w.traversal(specs[2].clone(), cfg.scans);
            assert_eq!(
                g.spec.direction,
                super::super::traversal::Direction::Reverse
            );
            // Driving backwards: the heading is the route's plus 180°.
            let [.., yaw] = g.motion.pose(&w.path, 0.0);
            let (_, route_yaw) = w.path.at(g.motion.arc_at(0.0));
            let turn = crate::dataset::oxford::wrap_angle(yaw - route_yaw).abs();
            assert!((turn - std::f64::consts::PI).abs() < 1e-9, "{turn}");
        }
    }
}
