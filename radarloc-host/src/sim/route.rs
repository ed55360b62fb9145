//! The route as a smooth path (corners rounded), and a traversal's motion
//! along it: start point, lane offset, a speed profile that slows for
//! corners and stops at some junctions, gentle hills for z, roll and pitch.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::geom::Vec2;
use super::town::Town;

/// Path sample spacing, m.
const DS: f64 = 0.25;
/// Corner radius of the centreline, m.
const CORNER_RADIUS: f64 = 11.0;

/// A closed path sampled every `DS` metres.
#[derive(Clone, Debug)]
pub struct Path {
    points: Vec<Vec2>,
    headings: Vec<f64>,
    /// Arc length of each junction along the path.
    pub junctions: Vec<f64>,
    /// Corner (turning) junctions among them.
    pub corners: Vec<bool>,
}

impl Path {
    /// The route of `town` with rounded corners.
    pub fn of(town: &Town) -> Self {
        let v: Vec<Vec2> = town.route.iter().map(|&j| town.junction(j)).collect();
        let n = v.len();
        let mut points = Vec::new();
        let mut junctions = Vec::new();
        let mut corners = Vec::new();
        for k in 0..n {
            let (prev, cur, next) = (v[(k + n - 1) % n], v[k], v[(k + 1) % n]);
            let (d_in, d_out) = (unit(cur.sub(prev)), unit(next.sub(cur)));
            let turn = d_in.cross(d_out);
            let straight = turn.abs() < 1e-9;
            // Enter the corner arc CORNER_RADIUS before the junction.
            let r = if straight { 0.0 } else { CORNER_RADIUS };
            let seg_start = cur.add(d_in.scale(-(cur.sub(prev).norm() - prev_radius(&v, k))));
            let seg_end = cur.add(d_in.scale(-r));
            push_line(&mut points, seg_start, seg_end);
            junctions.push(points.len() as f64 * DS);
            corners.push(!straight);
            if !straight {
                // Quarter arc from seg_end to cur + d_out·r.
                let centre = seg_end.add(if turn > 0.0 {
                    d_in.left().scale(-r)
                } else {
                    d_in.left().scale(r)
                });
                let a0 = seg_end.sub(centre);
                let arc = std::f64::consts::FRAC_PI_2 * r;
                let steps = (arc / DS).round() as usize;
                let sign = if turn > 0.0 { 1.0 } else { -1.0 };
                for s in 0..steps {
                    let phi = sign * std::f64::consts::FRAC_PI_2 * s as f64 / steps as f64;
                    let (c, sn) = (phi.cos(), phi.sin());
                    points.push(centre.add(Vec2::new(a0.x * c - a0.y * sn, a0.x * sn + a0.y * c)));
                }
            }
        }
        let m = points.len();
        let headings = (0..m)
            .map(|i| {
                let d = points[(i + 1) % m].sub(points[(i + m - 1) % m]);
                d.y.atan2(d.x)
            })
            .collect();
        Self {
            points,
            headings,
            junctions,
            corners,
        }
    }

    /// Length, m.
    pub fn length(&self) -> f64 {
        self.points.len() as f64 * DS
    }

    /// Position and heading at arc length `s` (wrapping).
    pub fn at(&self, s: f64) -> (Vec2, f64) {
        let m = self.points.len();
        let u = (s / DS).rem_euclid(m as f64);
        let i = u.floor() as usize % m;
        let f = u - u.floor();
        let (a, b) = (self.points[i], self.points[(i + 1) % m]);
        let (ha, hb) = (self.headings[i], self.headings[(i + 1) % m]);
        let dh = crate::dataset::oxford::wrap_angle(hb - ha);
        (
            a.add(b.sub(a).scale(f)),
            crate::dataset::oxford::wrap_angle(ha + dh * f),
        )
    }

    /// Signed curvature-ish corner proximity: distance to the nearest corner junction.
    fn corner_distance(&self, s: f64) -> f64 {
        let l = self.length();
        self.junctions
            .iter()
            .zip(&self.corners)
            .filter(|(_, &c)| c)
            .map(|(&j, _)| {
                let d = (s - j).rem_euclid(l);
                d.min(l - d)
            })
            .fold(f64::INFINITY, f64::min)
    }
}

fn unit(v: Vec2) -> Vec2 {
    v.scale(1.0 / v.norm())
}

/// The corner radius used at junction k−1 (to start the next straight after its arc).
fn prev_radius(v: &[Vec2], k: usize) -> f64 {
    let n = v.len();
    let (a, b, c) = (v[(k + n - 2) % n], v[(k + n - 1) % n], v[k]);
    if unit(b.sub(a)).cross(unit(c.sub(b))).abs() < 1e-9 {
        0.0
    } else {
        CORNER_RADIUS
    }
}

fn push_line(points: &mut Vec<Vec2>, a: Vec2, b: Vec2) {
    let len = b.sub(a).norm();
    let steps = (len / DS).round() as usize;
    for s in 0..steps {
        points.push(a.add(b.sub(a).scale(s as f64 / steps as f64)));
    }
}

/// How one traversal drives the route.
#[derive(Clone, Debug)]
pub struct Motion {
    /// Arc length at t = 0.
    pub start_s: f64,
    /// Lateral offset to the left of the centreline (UK: keep left), m.
    pub lane_offset: f64,
    /// Cruise speed, m/s.
    pub cruise: f64,
    /// +1 along the route, −1 driving it backwards.
    sign: f64,
    /// (time, arc length) table, 0.05 s apart.
    table: Vec<f64>,
    /// Hill phases.
    hills: [f64; 4],
}

/// Table step, s.
const DT: f64 = 0.05;

impl Motion {
    /// A seeded traversal of `path` lasting at least `duration` seconds,
    /// backwards if `reverse` (then on the other side of the road: the lane
    /// offset is to the left of its own travel).
    pub fn new(path: &Path, seed: u64, duration: f64, town_seed: u64, reverse: bool) -> Self {
        let sign = if reverse { -1.0 } else { 1.0 };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start_s = rng.random_range(0.0..path.length());
        let lane_offset = rng.random_range(2.4..3.6);
        let cruise = rng.random_range(7.0..10.5);
        let l = path.length();
        // Stops: some junctions, each for a few seconds.
        let stops: Vec<(f64, f64)> = path
            .junctions
            .iter()
            .filter_map(|&j| {
                let stop = rng.random_bool(0.3);
                let dwell = rng.random_range(2.0..7.0);
                // 6 m before the junction, in distance travelled.
                let at = if reverse {
                    (start_s - j).rem_euclid(l) - 6.0
                } else {
                    (j - 6.0 - start_s).rem_euclid(l)
                };
                stop.then_some((at, dwell))
            })
            .collect();
        // Speed limit along distance travelled d (0.5 m grid), then
        // deceleration- and acceleration-feasible.
        let dd = 0.5;
        let n = ((cruise * duration + 200.0) / dd) as usize;
        let mut v: Vec<f64> = (0..n)
            .map(|i| {
                let d = path.corner_distance(start_s + sign * (i as f64 * dd));
                if d < CORNER_RADIUS * 1.6 {
                    cruise.min(4.5)
                } else {
                    cruise
                }
            })
            .collect();
        let per_loop = ((l / dd).round() as usize).max(1);
        let mut dwell = vec![0.0f64; n];
        for &(d, w) in &stops {
            let mut i = (d / dd).round() as usize;
            while i < n {
                dwell[i] = w;
                i += per_loop;
            }
        }
        for (vi, &w) in v.iter_mut().zip(&dwell) {
            if w > 0.0 {
                *vi = 0.0;
            }
        }
        let (a_acc, a_dec) = (1.2, 2.0);
        for i in (0..n - 1).rev() {
            v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * a_dec * dd).sqrt());
        }
        for i in 1..n {
            v[i] = v[i].min((v[i - 1] * v[i - 1] + 2.0 * a_acc * dd).sqrt());
        }
        // Integrate: distance as a function of time, standing still at stops.
        let mut table = vec![0.0];
        let (mut t, mut d, mut next_t) = (0.0, 0.0, DT);
        let mut i = 0;
        while t < duration + 1.0 && i + 1 < n {
            let t_move = 2.0 * dd / (v[i] + v[i + 1]).max(0.5);
            let t_end = t + t_move + dwell[i + 1];
            while next_t <= t_end {
                let f = ((next_t - t) / t_move).min(1.0);
                table.push(d + dd * f);
                next_t += DT;
            }
            t = t_end;
            d += dd;
            i += 1;
        }
        let mut h = ChaCha8Rng::seed_from_u64(town_seed ^ 0xB111);
        let hills = [
            h.random_range(0.0..6.3),
            h.random_range(0.0..6.3),
            h.random_range(0.0..6.3),
            h.random_range(0.0..6.3),
        ];
        Self {
            start_s,
            lane_offset,
            cruise,
            sign,
            table,
            hills,
        }
    }

    /// +1 along the route, −1 backwards.
    pub fn sign(&self) -> f64 {
        self.sign
    }

    /// Arc length along the route at `t`.
    pub fn arc_at(&self, t: f64) -> f64 {
        self.start_s + self.sign * self.distance(t)
    }

    /// Duration covered, s.
    pub fn duration(&self) -> f64 {
        (self.table.len() - 1) as f64 * DT
    }

    /// Distance travelled at `t` seconds.
    fn distance(&self, t: f64) -> f64 {
        let u = (t / DT).clamp(0.0, (self.table.len() - 1) as f64);
        let i = (u.floor() as usize).min(self.table.len() - 2);
        let f = u - i as f64;
        self.table[i] + (self.table[i + 1] - self.table[i]) * f
    }

    /// Ground height (down, m) at a point: gentle hills.
    fn down(&self, p: Vec2) -> f64 {
        -(2.5 * (p.x / 420.0 + self.hills[0]).sin() + 1.8 * (p.y / 350.0 + self.hills[1]).sin())
    }

    /// 6-DoF pose [northing, easting, down, roll, pitch, yaw] (town frame) at `t`.
    pub fn pose(&self, path: &Path, t: f64) -> [f64; 6] {
        let (c, yaw) = path.at(self.arc_at(t));
        let yaw = if self.sign < 0.0 {
            crate::dataset::oxford::wrap_angle(yaw + std::f64::consts::PI)
        } else {
            yaw
        };
        let p = c.add(Vec2::heading(yaw).left().scale(self.lane_offset));
        let down = self.down(p);
        let f = Vec2::heading(yaw);
        let l = f.left();
        let e = 0.5;
        let pitch = (self.down(p.sub(f.scale(e))) - self.down(p.add(f.scale(e)))) / (2.0 * e);
        let roll = (self.down(p.add(l.scale(e))) - self.down(p.sub(l.scale(e)))) / (2.0 * e)
            + 0.002 * (t * 1.3 + self.hills[2]).sin();
        [p.x, p.y, down, roll, pitch.atan(), yaw]
    }
}
