//! The procedural town: a grid of roads, blocks lined with facades (with
//! gaps, alleys and recesses), walls, fences and hedges, pavements with
//! poles, signs and trees, parking slots along the kerbs, and a closed route
//! around a random simply connected set of blocks.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::geom::{rectangle, Kind, Material, Primitive, Shape, Vec2};

/// Half the width of a road between kerbs, m.
pub const ROAD_HALF_WIDTH: f64 = 6.0;
/// Pavement width, m.
pub const PAVEMENT: f64 = 3.0;

/// Surface presets.
pub mod materials {
    use super::Material;

    /// Brick or concrete facade.
    pub const FACADE: Material = Material {
        reflectivity_db: 30.0,
        roughness: 0.55,
        transmission: 0.0,
    };
    /// Glass-and-metal shop front: strong, specular.
    pub const SHOPFRONT: Material = Material {
        reflectivity_db: 36.0,
        roughness: 0.25,
        transmission: 0.0,
    };
    /// Garden or boundary wall.
    pub const WALL: Material = Material {
        reflectivity_db: 26.0,
        roughness: 0.7,
        transmission: 0.35,
    };
    /// Metal railing: strong but partly transparent.
    pub const FENCE: Material = Material {
        reflectivity_db: 28.0,
        roughness: 0.4,
        transmission: 0.45,
    };
    /// Lamp post or sign post.
    pub const POLE: Material = Material {
        reflectivity_db: 38.0,
        roughness: 1.0,
        transmission: 0.0,
    };
    /// Tree trunk.
    pub const TRUNK: Material = Material {
        reflectivity_db: 24.0,
        roughness: 1.0,
        transmission: 0.0,
    };
    /// Foliage: weak, diffuse, mostly transparent.
    pub const CANOPY: Material = Material {
        reflectivity_db: 14.0,
        roughness: 1.0,
        transmission: 0.75,
    };
    /// Hedge.
    pub const HEDGE: Material = Material {
        reflectivity_db: 18.0,
        roughness: 1.0,
        transmission: 0.5,
    };
    /// Car body.
    pub const CAR: Material = Material {
        reflectivity_db: 34.0,
        roughness: 0.3,
        transmission: 0.3,
    };
    /// Small street clutter (bins, bollards, bicycles, window frames).
    pub const CLUTTER: Material = Material {
        reflectivity_db: 22.0,
        roughness: 1.0,
        transmission: 0.6,
    };
    /// Kerb stones: a weak, low line along the road edge.
    pub const KERB: Material = Material {
        reflectivity_db: 6.0,
        roughness: 1.0,
        transmission: 0.85,
    };
    /// Person or cyclist.
    pub const PERSON: Material = Material {
        reflectivity_db: 16.0,
        roughness: 1.0,
        transmission: 0.2,
    };
}

/// A place a car may be parked in a traversal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParkingSlot {
    /// Centre.
    pub centre: Vec2,
    /// Heading along the kerb.
    pub heading: f64,
}

impl ParkingSlot {
    /// The car's sides.
    pub fn car(&self) -> [Primitive; 4] {
        rectangle(self.centre, self.heading, 4.4, 1.8).map(|shape| Primitive {
            shape,
            material: materials::CAR,
            kind: Kind::ParkedCar,
        })
    }
}

/// The road grid and the town on it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Town {
    /// Northings of the east–west roads.
    pub rows: Vec<f64>,
    /// Eastings of the north–south roads.
    pub cols: Vec<f64>,
    /// Everything that does not move.
    pub statics: Vec<Primitive>,
    /// Kerbside parking.
    pub parking: Vec<ParkingSlot>,
    /// The route: junctions (row index, column index) of a closed loop,
    /// clockwise seen from above (the loop's blocks on the right), the first
    /// not repeated at the end.
    pub route: Vec<(usize, usize)>,
}

fn prim(shape: Shape, material: Material, kind: Kind) -> Primitive {
    Primitive {
        shape,
        material,
        kind,
    }
}

fn seg(a: Vec2, b: Vec2, material: Material, kind: Kind) -> Primitive {
    prim(Shape::Segment { a, b }, material, kind)
}

/// Grows a simply connected set of blocks (no holes, no diagonal-only
/// contacts) until its boundary is at least `perimeter` edges long.
fn grow_blocks(nr: usize, nc: usize, perimeter: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<bool>> {
    let mut inside = vec![vec![false; nc]; nr];
    inside[nr / 2][nc / 2] = true;
    let edges = |s: &Vec<Vec<bool>>| {
        let mut n = 0;
        for i in 0..nr {
            for j in 0..nc {
                if s[i][j] {
                    let out = |di: i64, dj: i64| {
                        let (a, b) = (i as i64 + di, j as i64 + dj);
                        a < 0
                            || b < 0
                            || a >= nr as i64
                            || b >= nc as i64
                            || !s[a as usize][b as usize]
                    };
                    n += [(-1, 0), (1, 0), (0, -1), (0, 1)]
                        .iter()
                        .filter(|&&(a, b)| out(a, b))
                        .count();
                }
            }
        }
        n
    };
    let ok = |s: &Vec<Vec<bool>>| {
        // No diagonal pinch anywhere, and the outside is connected (no holes).
        for i in 0..nr.saturating_sub(1) {
            for j in 0..nc.saturating_sub(1) {
                let (a, b, c, d) = (s[i][j], s[i][j + 1], s[i + 1][j], s[i + 1][j + 1]);
                if (a && d && !b && !c) || (b && c && !a && !d) {
                    return false;
                }
            }
        }
        let mut seen = vec![vec![false; nc + 2]; nr + 2];
        let mut stack = vec![(0usize, 0usize)];
        let free = |i: usize, j: usize| i == 0 || j == 0 || i > nr || j > nc || !s[i - 1][j - 1];
        while let Some((i, j)) = stack.pop() {
            if seen[i][j] || !free(i, j) {
                continue;
            }
            seen[i][j] = true;
            if i > 0 {
                stack.push((i - 1, j));
            }
            if j > 0 {
                stack.push((i, j - 1));
            }
            if i <= nr {
                stack.push((i + 1, j));
            }
            if j <= nc {
                stack.push((i, j + 1));
            }
        }
        (0..nr).all(|i| (0..nc).all(|j| s[i][j] || seen[i + 1][j + 1]))
    };
    let mut guard = 0;
    while edges(&inside) < perimeter && guard < 100_000 {
        guard += 1;
        let (i, j) = (rng.random_range(0..nr), rng.random_range(0..nc));
        if inside[i][j] {
            continue;
        }
        let adjacent = [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)]
            .iter()
            .any(|&(a, b)| {
                let (x, y) = (i as i64 + a, j as i64 + b);
                x >= 0 && y >= 0 && x < nr as i64 && y < nc as i64 && inside[x as usize][y as usize]
            });
        if !adjacent {
            continue;
        }
        inside[i][j] = true;
        if !ok(&inside) {
            inside[i][j] = false;
        }
    }
    inside
}

/// The boundary of `inside` as a clockwise loop of grid vertices.
fn boundary(inside: &[Vec<bool>]) -> Vec<(usize, usize)> {
    use std::collections::HashMap;
    let nr = inside.len();
    let nc = inside.first().map_or(0, Vec::len);
    let at = |i: i64, j: i64| {
        i >= 0 && j >= 0 && (i as usize) < nr && (j as usize) < nc && inside[i as usize][j as usize]
    };
    // Directed edges with the set on the right (vertex = (row line, column
    // line)); without pinches every vertex has one outgoing edge.
    let mut next: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
    for (i, row) in inside.iter().enumerate() {
        for (j, _) in row.iter().enumerate().filter(|(_, &cell)| cell) {
            let (ii, jj) = (i as i64, j as i64);
            // South side of the cell is row line i, north side row line i+1
            // (rows increase northwards); west column line j, east j+1.
            if !at(ii - 1, jj) {
                next.insert((i, j + 1), (i, j)); // along row line i, westward
            }
            if !at(ii + 1, jj) {
                next.insert((i + 1, j), (i + 1, j + 1)); // eastward
            }
            if !at(ii, jj - 1) {
                next.insert((i, j), (i + 1, j)); // northward
            }
            if !at(ii, jj + 1) {
                next.insert((i + 1, j + 1), (i, j + 1)); // southward
            }
        }
    }
    let Some(&start) = next.keys().min() else {
        return Vec::new();
    };
    let mut route = vec![start];
    let mut v = next[&start];
    while v != start && route.len() <= next.len() {
        route.push(v);
        v = next[&v];
    }
    // Every vertex is a junction of the road grid (a possible stop).
    route
}

impl Town {
    /// A town whose route is at least `route_m` metres long.
    pub fn generate(seed: u64, route_m: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x70_57_4E);
        let pitch = 95.0;
        let perimeter = (route_m / pitch).ceil().max(4.0) as usize;
        let n = perimeter / 3 + 3;
        let lines = |rng: &mut ChaCha8Rng| {
            let mut v = vec![0.0];
            for _ in 0..=n {
                let last = *v.last().unwrap_or(&0.0);
                v.push(last + rng.random_range(80.0..115.0));
            }
            v
        };
        let rows = lines(&mut rng);
        let cols = lines(&mut rng);
        let inside = grow_blocks(n, n, perimeter, &mut rng);
        let route = boundary(&inside);
        let mut town = Town {
            rows,
            cols,
            statics: Vec::new(),
            parking: Vec::new(),
            route,
        };
        for i in 0..n {
            for j in 0..n {
                town.furnish_block(i, j, &mut rng);
            }
        }
        town.furnish_streets(&mut rng);
        town
    }

    /// Junction (row line, column line) in metres.
    pub fn junction(&self, v: (usize, usize)) -> Vec2 {
        Vec2::new(self.rows[v.0], self.cols[v.1])
    }

    /// Buildings, walls, fences and hedges along the four sides of block (i, j).
    fn furnish_block(&mut self, i: usize, j: usize, rng: &mut ChaCha8Rng) {
        let inset = ROAD_HALF_WIDTH + PAVEMENT;
        let (x0, x1) = (self.rows[i] + inset, self.rows[i + 1] - inset);
        let (y0, y1) = (self.cols[j] + inset, self.cols[j + 1] - inset);
        // Each side: start, end, inward normal.
        let corners = [
            Vec2::new(x0, y0),
            Vec2::new(x1, y0),
            Vec2::new(x1, y1),
            Vec2::new(x0, y1),
        ];
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let side = b.sub(a);
            let len = side.norm();
            let dir = side.scale(1.0 / len);
            let centre = Vec2::new((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            let mut inward = dir.left();
            if inward.dot(centre.sub(a)) < 0.0 {
                inward = inward.scale(-1.0);
            }
            let mut s = 0.0;
            while s < len - 4.0 {
                let plot = rng.random_range(8.0..26.0f64).min(len - s);
                let p = |u: f64, depth: f64| a.add(dir.scale(s + u)).add(inward.scale(depth));
                match rng.random_range(0..100) {
                    0..=49 => {
                        // A building: facade at a setback, maybe a recess, side walls.
                        let setback = rng.random_range(0.0..4.0);
                        let base = if rng.random_bool(0.25) {
                            materials::SHOPFRONT
                        } else {
                            materials::FACADE
                        };
                        let material = Material {
                            reflectivity_db: base.reflectivity_db + rng.random_range(-6.0..6.0),
                            ..base
                        };
                        if plot > 12.0 && rng.random_bool(0.4) {
                            let (u0, u1) = (plot * 0.3, plot * 0.7);
                            let r = setback + rng.random_range(1.0..2.5);
                            for (from, to) in [
                                ((0.0, setback), (u0, setback)),
                                ((u0, setback), (u0, r)),
                                ((u0, r), (u1, r)),
                                ((u1, r), (u1, setback)),
                                ((u1, setback), (plot, setback)),
                            ] {
                                self.statics.push(seg(
                                    p(from.0, from.1),
                                    p(to.0, to.1),
                                    material,
                                    Kind::Facade,
                                ));
                            }
                        } else {
                            self.statics.push(seg(
                                p(0.0, setback),
                                p(plot, setback),
                                material,
                                Kind::Facade,
                            ));
                        }
                        let depth = setback + rng.random_range(8.0..14.0);
                        self.statics.push(seg(
                            p(0.0, setback),
                            p(0.0, depth),
                            materials::FACADE,
                            Kind::Facade,
                        ));
                        self.statics.push(seg(
                            p(plot, setback),
                            p(plot, depth),
                            materials::FACADE,
                            Kind::Facade,
                        ));
                    }
                    50..=63 => self.statics.push(seg(
                        p(0.0, 0.2),
                        p(plot, 0.2),
                        materials::WALL,
                        Kind::Wall,
                    )),
                    64..=75 => self.statics.push(seg(
                        p(0.0, 0.1),
                        p(plot, 0.1),
                        materials::FENCE,
                        Kind::Fence,
                    )),
                    76..=85 => self.statics.push(seg(
                        p(0.0, 0.5),
                        p(plot, 0.5),
                        materials::HEDGE,
                        Kind::Hedge,
                    )),
                    _ => {} // an open lot or alley
                }
                // Small scatterers in front of the plot and behind it.
                for _ in 0..(plot / 1.5) as usize {
                    let c = p(rng.random_range(0.0..plot), rng.random_range(-2.5..12.0));
                    let material = Material {
                        reflectivity_db: rng.random_range(8.0..28.0),
                        ..materials::CLUTTER
                    };
                    self.statics.push(prim(
                        Shape::Circle {
                            c,
                            r: rng.random_range(0.05..0.3),
                        },
                        material,
                        Kind::Clutter,
                    ));
                }
                s += plot
                    + if rng.random_bool(0.45) {
                        rng.random_range(2.0..8.0)
                    } else {
                        0.0
                    };
            }
        }
    }

    /// Poles, signs, trees and parking slots along every street.
    fn furnish_streets(&mut self, rng: &mut ChaCha8Rng) {
        let kerb = ROAD_HALF_WIDTH + 0.6;
        let (nr, nc) = (self.rows.len(), self.cols.len());
        // Streets: (start, end) of every road segment between junctions.
        let mut streets = Vec::new();
        for i in 0..nr {
            for j in 0..nc - 1 {
                streets.push((self.junction((i, j)), self.junction((i, j + 1))));
            }
        }
        for j in 0..nc {
            for i in 0..nr - 1 {
                streets.push((self.junction((i, j)), self.junction((i + 1, j))));
            }
        }
        for (a, b) in streets {
            let d = b.sub(a);
            let len = d.norm();
            let dir = d.scale(1.0 / len);
            let heading = dir.y.atan2(dir.x);
            let trees = rng.random_bool(0.4);
            for side in [-1.0, 1.0] {
                let n = dir.left().scale(side * ROAD_HALF_WIDTH);
                let (from, to) = (
                    a.add(dir.scale(ROAD_HALF_WIDTH)).add(n),
                    a.add(dir.scale(len - ROAD_HALF_WIDTH)).add(n),
                );
                self.statics
                    .push(seg(from, to, materials::KERB, Kind::Kerb));
            }
            let parked = rng.random_range(0.0..0.7);
            for side in [-1.0, 1.0] {
                let n = dir.left().scale(side);
                let at = |s: f64, off: f64| a.add(dir.scale(s)).add(n.scale(off));
                let mut s = ROAD_HALF_WIDTH + PAVEMENT + rng.random_range(0.0..20.0);
                while s < len - ROAD_HALF_WIDTH - PAVEMENT {
                    let c = at(s, kerb);
                    self.statics.push(prim(
                        Shape::Circle { c, r: 0.12 },
                        materials::POLE,
                        Kind::Pole,
                    ));
                    if rng.random_bool(0.3) {
                        // A sign plate beside the post.
                        self.statics.push(seg(
                            c.add(dir.scale(-0.3)),
                            c.add(dir.scale(0.3)),
                            materials::POLE,
                            Kind::Pole,
                        ));
                    }
                    s += rng.random_range(22.0..40.0);
                }
                if trees {
                    let mut s = ROAD_HALF_WIDTH + PAVEMENT + rng.random_range(3.0..10.0);
                    while s < len - ROAD_HALF_WIDTH - PAVEMENT {
                        let c = at(s, kerb + 1.2);
                        self.statics.push(prim(
                            Shape::Circle {
                                c,
                                r: rng.random_range(0.2..0.4),
                            },
                            materials::TRUNK,
                            Kind::Trunk,
                        ));
                        self.statics.push(prim(
                            Shape::Circle {
                                c,
                                r: rng.random_range(1.8..3.0),
                            },
                            materials::CANOPY,
                            Kind::Canopy,
                        ));
                        // Branches: scatterers inside the canopy.
                        for _ in 0..6 {
                            let b = c.add(Vec2::new(
                                rng.random_range(-2.0..2.0),
                                rng.random_range(-2.0..2.0),
                            ));
                            self.statics.push(prim(
                                Shape::Circle { c: b, r: 0.08 },
                                materials::CLUTTER,
                                Kind::Canopy,
                            ));
                        }
                        s += rng.random_range(9.0..16.0);
                    }
                }
                let mut s = ROAD_HALF_WIDTH + PAVEMENT + 4.0;
                while s < len - ROAD_HALF_WIDTH - PAVEMENT - 4.0 {
                    if rng.random_bool(parked) {
                        self.parking.push(ParkingSlot {
                            centre: at(s, ROAD_HALF_WIDTH - 1.1),
                            heading,
                        });
                    }
                    s += 5.5;
                }
            }
        }
    }

    /// Route length (junction to junction, before corner rounding), m.
    pub fn route_length(&self) -> f64 {
        let n = self.route.len();
        (0..n)
            .map(|k| {
                self.junction(self.route[(k + 1) % n])
                    .sub(self.junction(self.route[k]))
                    .norm()
            })
            .sum()
    }
}
