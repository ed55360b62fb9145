//! The simulator's physics and bookkeeping: point targets land where they
//! are, walls hide what is behind them, traversals differ only in what
//! should differ.

use super::geom::{Kind, Material, Primitive, Shape, Vec2};
use super::radar::{Condition, Radar, Scene};
use super::scene::StaticIndex;
use super::{SimConfig, SimVersion, World};
use crate::frontend::{convert, lut_for};
use radarloc_core::{CartesianGrid, ScanGeometry};

const OPAQUE_WALL: Material = Material {
    reflectivity_db: 26.0,
    roughness: 0.8,
    transmission: 0.0,
};
const POLE: Material = Material {
    reflectivity_db: 40.0,
    roughness: 1.0,
    transmission: 0.0,
};

fn pole(c: Vec2) -> Primitive {
    Primitive {
        shape: Shape::Circle { c, r: 0.15 },
        material: POLE,
        kind: Kind::Pole,
    }
}

/// A scan from a vehicle standing at the origin facing north.
fn still_scan(prims: Vec<Primitive>) -> crate::dataset::oxford::RadarScan {
    let index = StaticIndex::new(prims);
    let scene = Scene {
        statics: &index,
        dynamic: &[],
    };
    Radar::default().scan(scene, &|_| [0.0; 6], 0.0, 1_000_000, Condition::Sun, 7)
}

#[test]
fn a_point_target_lands_at_its_cartesian_pixel() {
    let grid = CartesianGrid::new(256, 0.5);
    let lut = lut_for(ScanGeometry::CTS350X, grid).unwrap();
    for (north, east) in [(30.0, 10.0), (-20.0, 25.0), (12.0, -40.0)] {
        let scan = still_scan(vec![pole(Vec2::new(north, east))]);
        let image = convert(&lut, &scan, true).unwrap().image;
        // Brightest pixel away from the near-range ring.
        let w = 256usize;
        let (best, _) = image
            .iter()
            .enumerate()
            .filter(|(i, _)| {
                let (r, c) = ((i / w) as f64 - 127.5, (i % w) as f64 - 127.5);
                r.hypot(c) > 8.0
            })
            .max_by_key(|(_, &v)| v)
            .unwrap();
        // Row 0 is forward (north here), columns run to the right (east).
        let (row, col) = ((best / w) as f64, (best % w) as f64);
        let (want_row, want_col) = (127.5 - north / 0.5, 127.5 + east / 0.5);
        assert!(
            (row - want_row).abs() <= 1.5 && (col - want_col).abs() <= 1.5,
            "target at ({north}, {east}) m: brightest pixel ({row}, {col}), expected ({want_row}, {want_col})"
        );
    }
}

/// Mean power of the bins within ±0.5 m of `range_m` on the rows within ±3° of north.
fn power_near(scan: &crate::dataset::oxford::RadarScan, range_m: f64) -> f64 {
    let g = ScanGeometry::CTS350X;
    let (lo, hi) = (
        ((range_m - 0.5) / g.range_resolution_m) as usize,
        ((range_m + 0.5) / g.range_resolution_m) as usize,
    );
    let mut values = Vec::new();
    for (k, row) in scan.rows().enumerate() {
        let az = (g.first_azimuth_rad() + k as f64 * g.azimuth_step_rad()).to_degrees();
        if !(3.0..357.0).contains(&az) {
            values.extend(row.power[lo..hi].iter().map(|&v| f64::from(v)));
        }
    }
    values.iter().sum::<f64>() / values.len() as f64
}

#[test]
fn a_wall_hides_what_is_behind_it() {
    let target = pole(Vec2::new(30.0, 0.0));
    let wall = Primitive {
        shape: Shape::Segment {
            a: Vec2::new(15.0, -6.0),
            b: Vec2::new(15.0, 6.0),
        },
        material: OPAQUE_WALL,
        kind: Kind::Wall,
    };
    let open = power_near(&still_scan(vec![target]), 30.0);
    let hidden = power_near(&still_scan(vec![target, wall]), 30.0);
    let empty = power_near(&still_scan(vec![]), 30.0);
    assert!(
        open > empty + 30.0,
        "visible pole {open:.1} vs empty {empty:.1}"
    );
    assert!(
        hidden < empty + 3.0,
        "hidden pole {hidden:.1} vs empty {empty:.1}"
    );
    // The wall itself is seen.
    assert!(power_near(&still_scan(vec![target, wall]), 15.0) > empty + 30.0);
}

#[test]
fn traversals_share_the_static_world_and_differ_in_what_moves() {
    // `v1`: the static world is the same on every day (in `v2` foliage and
    // roadworks change too: `days.rs`'s tests).
    let cfg = SimConfig {
        traversals: 2,
        scans: Some(2),
        route_km: 0.8,
        version: SimVersion::V1,
        ..SimConfig::default()
    };
    let world = World::generate(cfg.seed, cfg.route_km, cfg.version);
    let specs = world.traversal_specs(&cfg);
    let (a, b) = (
        world.traversal(specs[0].clone(), cfg.scans),
        world.traversal(specs[1].clone(), cfg.scans),
    );
    let statics = |t: &super::traversal::Traversal| {
        t.scene
            .primitives()
            .iter()
            .filter(|p| p.is_static())
            .copied()
            .collect::<Vec<_>>()
    };
    assert_eq!(statics(&a), statics(&b), "the static world is the same");
    assert_eq!(statics(&a), world.town.statics);
    let parked = |t: &super::traversal::Traversal| {
        t.scene
            .primitives()
            .iter()
            .filter(|p| p.kind == Kind::ParkedCar)
            .copied()
            .collect::<Vec<_>>()
    };
    assert_ne!(parked(&a), parked(&b), "parked cars change");
    assert_ne!(a.movers, b.movers, "road users differ");
    assert_ne!(a.motion.lane_offset, b.motion.lane_offset);
    assert_ne!(a.motion.start_s, b.motion.start_s);
    assert_ne!(a.spec.condition, b.spec.condition);
    // Every mover is somewhere else a second later.
    for m in &a.movers {
        assert_ne!(m.at(0.0), m.at(1.0));
    }
}

#[test]
fn the_route_is_closed_and_long_enough() {
    for km in [0.8, 2.0] {
        let world = World::generate(3, km, SimVersion::V1);
        assert!(
            world.path.length() >= km * 1000.0 * 0.9,
            "{} m for {km} km",
            world.path.length()
        );
        let (start, _) = world.path.at(0.0);
        let (end, _) = world.path.at(world.path.length() - 0.01);
        assert!(start.sub(end).norm() < 0.5, "closed loop");
        // Consecutive samples are close: no jumps at corners.
        let mut s = 0.0;
        while s < world.path.length() {
            let (p, _) = world.path.at(s);
            let (q, _) = world.path.at(s + 0.25);
            assert!(p.sub(q).norm() < 0.4, "jump at {s}");
            s += 0.25;
        }
    }
}
