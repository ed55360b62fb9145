//! 2-D geometry of the simulated world (metres; x = northing, y = easting)
//! and ray intersection with its primitives.

use serde::{Deserialize, Serialize};

/// A point or direction in the plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec2 {
    /// Northing.
    pub x: f64,
    /// Easting.
    pub y: f64,
}

// Named methods rather than operator traits: chains like `a.add(d.scale(t))`
// read in the order the geometry is described.
#[allow(clippy::should_implement_trait)]
impl Vec2 {
    /// A vector.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Unit vector at heading `a` (radians clockwise from north, as yaw).
    pub fn heading(a: f64) -> Self {
        Self::new(a.cos(), a.sin())
    }

    /// Sum.
    pub fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }

    /// Difference.
    pub fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }

    /// Scaled.
    pub fn scale(self, k: f64) -> Self {
        Self::new(self.x * k, self.y * k)
    }

    /// Dot product.
    pub fn dot(self, o: Self) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// z of the cross product.
    pub fn cross(self, o: Self) -> f64 {
        self.x * o.y - self.y * o.x
    }

    /// Length.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// The left normal of a direction (heading − 90°).
    pub fn left(self) -> Self {
        Self::new(self.y, -self.x)
    }
}

/// What a surface is made of, for the radar.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Backscatter strength at normal incidence, dB above the receiver floor
    /// at 10 m.
    pub reflectivity_db: f64,
    /// 0 = mirror-like (return only near normal incidence, strong multipath),
    /// 1 = fully diffuse (return at every incidence angle).
    pub roughness: f64,
    /// Power passing through (foliage, fences): 0 = opaque.
    pub transmission: f64,
}

/// The shape of a primitive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A wall, facade, fence or car side from `a` to `b`.
    Segment {
        /// One end.
        a: Vec2,
        /// Other end.
        b: Vec2,
    },
    /// A pole, trunk, canopy or person.
    Circle {
        /// Centre.
        c: Vec2,
        /// Radius.
        r: f64,
    },
}

/// What kind of thing a primitive belongs to (for the map and `world.json`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Building facade.
    Facade,
    /// Garden or boundary wall.
    Wall,
    /// Railing or fence.
    Fence,
    /// Lamp post, sign post.
    Pole,
    /// Tree trunk.
    Trunk,
    /// Tree canopy.
    Canopy,
    /// Hedge.
    Hedge,
    /// Kerb stones along a road edge.
    Kerb,
    /// Small street clutter: bins, bollards, bicycles, facade details.
    Clutter,
    /// Parked car.
    ParkedCar,
    /// A moving car, bus, cyclist or pedestrian.
    Mover,
}

/// One object of the world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Primitive {
    /// Geometry.
    pub shape: Shape,
    /// Surface.
    pub material: Material,
    /// What it is.
    pub kind: Kind,
}

/// Where a ray meets a primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray, m.
    pub t: f64,
    /// cos of the incidence angle (1 = normal).
    pub cos_incidence: f64,
    /// Unit surface normal facing the ray.
    pub normal: Vec2,
}

impl Primitive {
    /// Whether it is part of the static world (not parked, not moving).
    pub fn is_static(&self) -> bool {
        !matches!(self.kind, Kind::ParkedCar | Kind::Mover)
    }

    /// First intersection of the ray `o + t·d` (`d` unit) with `t` in `(t_min, t_max)`.
    pub fn intersect(&self, o: Vec2, d: Vec2, t_min: f64, t_max: f64) -> Option<Hit> {
        match self.shape {
            Shape::Segment { a, b } => {
                let s = b.sub(a);
                let denom = d.cross(s);
                if denom.abs() < 1e-12 {
                    return None;
                }
                let q = a.sub(o);
                let t = q.cross(s) / denom;
                let u = q.cross(d) / denom;
                if t <= t_min || t >= t_max || !(0.0..=1.0).contains(&u) {
                    return None;
                }
                let mut n = s.left().scale(1.0 / s.norm());
                if n.dot(d) > 0.0 {
                    n = n.scale(-1.0);
                }
                Some(Hit {
                    t,
                    cos_incidence: -n.dot(d),
                    normal: n,
                })
            }
            Shape::Circle { c, r } => {
                let oc = o.sub(c);
                let b = oc.dot(d);
                let disc = b * b - (oc.dot(oc) - r * r);
                if disc < 0.0 {
                    return None;
                }
                let t = -b - disc.sqrt();
                if t <= t_min || t >= t_max {
                    return None;
                }
                let n = o.add(d.scale(t)).sub(c).scale(1.0 / r);
                Some(Hit {
                    t,
                    cos_incidence: (-n.dot(d)).clamp(0.0, 1.0),
                    normal: n,
                })
            }
        }
    }

    /// Axis-aligned bounds (min, max).
    pub fn bounds(&self) -> (Vec2, Vec2) {
        match self.shape {
            Shape::Segment { a, b } => (
                Vec2::new(a.x.min(b.x), a.y.min(b.y)),
                Vec2::new(a.x.max(b.x), a.y.max(b.y)),
            ),
            Shape::Circle { c, r } => (Vec2::new(c.x - r, c.y - r), Vec2::new(c.x + r, c.y + r)),
        }
    }
}

/// The four sides of a rectangle centred at `c`, `length` along heading `h`.
pub fn rectangle(c: Vec2, h: f64, length: f64, width: f64) -> [Shape; 4] {
    let f = Vec2::heading(h).scale(length / 2.0);
    let l = Vec2::heading(h).left().scale(width / 2.0);
    let p = [
        c.add(f).add(l),
        c.add(f).sub(l),
        c.sub(f).sub(l),
        c.sub(f).add(l),
    ];
    core::array::from_fn(|i| Shape::Segment {
        a: p[i],
        b: p[(i + 1) % 4],
    })
}
