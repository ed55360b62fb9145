//! `map.png`: the town from above (north up), every primitive drawn by
//! kind, the route, and each traversal's start.

use std::path::Path;

use super::geom::{Kind, Shape, Vec2};
use super::traversal::Traversal;
use super::World;
use crate::dataset::oxford::{OxfordError, Result};

/// Metres per pixel.
const SCALE: f64 = 0.5;

struct Canvas {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
    origin: Vec2,
    top: f64,
}

impl Canvas {
    fn pixel(&mut self, p: Vec2, c: [u8; 3]) {
        let x = ((p.y - self.origin.y) / SCALE) as i64;
        let y = ((self.top - p.x) / SCALE) as i64;
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    fn line(&mut self, a: Vec2, b: Vec2, c: [u8; 3]) {
        let steps = (b.sub(a).norm() / (SCALE * 0.5)).ceil().max(1.0) as usize;
        for s in 0..=steps {
            self.pixel(a.add(b.sub(a).scale(s as f64 / steps as f64)), c);
        }
    }

    fn disc(&mut self, c: Vec2, r: f64, col: [u8; 3]) {
        let r = r.max(SCALE);
        let n = (r / SCALE).ceil() as i64;
        for dx in -n..=n {
            for dy in -n..=n {
                let d = Vec2::new(dx as f64 * SCALE, dy as f64 * SCALE);
                if d.norm() <= r {
                    self.pixel(c.add(d), col);
                }
            }
        }
    }
}

/// Draws the map.
pub fn write_map(world: &World, traversals: &[Traversal], path: &Path) -> Result<()> {
    let t = &world.town;
    let (x0, x1) = (
        t.rows[0] - 20.0,
        t.rows.last().copied().unwrap_or(0.0) + 20.0,
    );
    let (y0, y1) = (
        t.cols[0] - 20.0,
        t.cols.last().copied().unwrap_or(0.0) + 20.0,
    );
    let (w, h) = (((y1 - y0) / SCALE) as usize, ((x1 - x0) / SCALE) as usize);
    let mut c = Canvas {
        w,
        h,
        rgb: vec![245; w * h * 3],
        origin: Vec2::new(x0, y0),
        top: x1,
    };
    // Roads.
    for &x in &t.rows {
        for k in -12..=12 {
            c.line(
                Vec2::new(x + k as f64 * 0.5, y0),
                Vec2::new(x + k as f64 * 0.5, y1),
                [215, 215, 215],
            );
        }
    }
    for &y in &t.cols {
        for k in -12..=12 {
            c.line(
                Vec2::new(x0, y + k as f64 * 0.5),
                Vec2::new(x1, y + k as f64 * 0.5),
                [215, 215, 215],
            );
        }
    }
    for p in &t.statics {
        let col = match p.kind {
            Kind::Facade => [60, 60, 70],
            Kind::Wall => [140, 100, 70],
            Kind::Fence => [70, 110, 160],
            Kind::Hedge | Kind::Canopy => [110, 170, 100],
            Kind::Trunk => [90, 60, 30],
            Kind::Pole => [200, 40, 40],
            Kind::Clutter => [150, 150, 150],
            Kind::Kerb => [180, 180, 180],
            Kind::ParkedCar | Kind::Mover => [230, 150, 0],
        };
        match p.shape {
            Shape::Segment { a, b } => c.line(a, b, col),
            Shape::Circle { c: centre, r } => c.disc(centre, r, col),
        }
    }
    for slot in &t.parking {
        c.disc(slot.centre, 0.8, [230, 180, 90]);
    }
    let l = world.path.length();
    let mut s = 0.0;
    while s < l {
        let (p, _) = world.path.at(s);
        c.disc(p, 0.7, [220, 30, 160]);
        s += 0.5;
    }
    for tr in traversals {
        let [n, e, ..] = tr.motion.pose(&world.path, 0.0);
        c.disc(Vec2::new(n, e), 4.0, [20, 20, 220]);
    }
    let file = std::fs::File::create(path).map_err(|e| OxfordError::io(path, e))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc
        .write_header()
        .map_err(|e| OxfordError::io(path, std::io::Error::other(e)))?;
    writer
        .write_image_data(&c.rgb)
        .map_err(|e| OxfordError::io(path, std::io::Error::other(e)))
}
