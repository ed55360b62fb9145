//! Ray casting against the world: static primitives in a uniform grid
//! walked cell by cell (so hits come out in range order and occlusion is
//! exact), plus a short list of per-scan dynamic primitives.

use super::geom::{Hit, Primitive, Vec2};

/// Grid cell size, m.
const CELL: f64 = 8.0;

/// Static primitives indexed by grid cell.
#[derive(Clone, Debug)]
pub struct StaticIndex {
    origin: Vec2,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    prims: Vec<Primitive>,
}

impl StaticIndex {
    /// Indexes `prims`.
    pub fn new(prims: Vec<Primitive>) -> Self {
        let (mut lo, mut hi) = (Vec2::new(f64::MAX, f64::MAX), Vec2::new(f64::MIN, f64::MIN));
        for p in &prims {
            let (a, b) = p.bounds();
            lo = Vec2::new(lo.x.min(a.x), lo.y.min(a.y));
            hi = Vec2::new(hi.x.max(b.x), hi.y.max(b.y));
        }
        if prims.is_empty() {
            (lo, hi) = (Vec2::default(), Vec2::new(1.0, 1.0));
        }
        let origin = Vec2::new(lo.x - CELL, lo.y - CELL);
        let nx = ((hi.x - origin.x) / CELL).ceil() as usize + 2;
        let ny = ((hi.y - origin.y) / CELL).ceil() as usize + 2;
        let mut cells = vec![Vec::new(); nx * ny];
        for (i, p) in prims.iter().enumerate() {
            let (a, b) = p.bounds();
            let (x0, y0) = ((a.x - origin.x) / CELL, (a.y - origin.y) / CELL);
            let (x1, y1) = ((b.x - origin.x) / CELL, (b.y - origin.y) / CELL);
            for cx in x0 as usize..=x1 as usize {
                for cy in y0 as usize..=y1 as usize {
                    cells[cx * ny + cy].push(i as u32);
                }
            }
        }
        Self {
            origin,
            nx,
            ny,
            cells,
            prims,
        }
    }

    /// The primitives.
    pub fn primitives(&self) -> &[Primitive] {
        &self.prims
    }

    /// Calls `f` with the hits of the ray `o + t·d`, `t < t_max`, in range
    /// order, until `f` returns false. `dynamic` primitives are merged in.
    pub fn cast(
        &self,
        o: Vec2,
        d: Vec2,
        t_max: f64,
        dynamic: &[Primitive],
        mut f: impl FnMut(&Hit, &Primitive) -> bool,
    ) {
        let mut dyn_hits: Vec<(Hit, usize)> = dynamic
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.intersect(o, d, 0.05, t_max).map(|h| (h, i)))
            .collect();
        dyn_hits.sort_by(|a, b| a.0.t.total_cmp(&b.0.t));
        let mut dyn_next = 0;
        let mut cell_hits: Vec<(Hit, u32)> = Vec::new();
        // Amanatides–Woo grid walk.
        let g = o.sub(self.origin).scale(1.0 / CELL);
        let (mut cx, mut cy) = (g.x.floor() as i64, g.y.floor() as i64);
        let step = |v: f64| if v >= 0.0 { 1i64 } else { -1 };
        let (sx, sy) = (step(d.x), step(d.y));
        let next = |c: i64, s: i64, p: f64, v: f64| {
            if v.abs() < 1e-12 {
                f64::INFINITY
            } else {
                let boundary = (c + i64::from(s > 0)) as f64;
                (boundary - p) * CELL / v
            }
        };
        let (mut tx, mut ty) = (next(cx, sx, g.x, d.x), next(cy, sy, g.y, d.y));
        let dtx = if d.x.abs() < 1e-12 {
            f64::INFINITY
        } else {
            CELL / d.x.abs()
        };
        let dty = if d.y.abs() < 1e-12 {
            f64::INFINITY
        } else {
            CELL / d.y.abs()
        };
        let mut t_enter = 0.0f64;
        while t_enter < t_max {
            let t_exit = tx.min(ty).min(t_max);
            cell_hits.clear();
            if cx >= 0 && cy >= 0 && (cx as usize) < self.nx && (cy as usize) < self.ny {
                for &i in &self.cells[cx as usize * self.ny + cy as usize] {
                    let p = &self.prims[i as usize];
                    if let Some(h) = p.intersect(o, d, 0.05, t_max) {
                        // Only hits inside this cell: a primitive spanning
                        // cells is reported once, in order.
                        if h.t >= t_enter && h.t < t_exit {
                            cell_hits.push((h, i));
                        }
                    }
                }
            }
            cell_hits.sort_by(|a, b| a.0.t.total_cmp(&b.0.t));
            for (h, i) in &cell_hits {
                while let Some((dh, di)) = dyn_hits.get(dyn_next) {
                    if dh.t > h.t {
                        break;
                    }
                    dyn_next += 1;
                    if !f(dh, &dynamic[*di]) {
                        return;
                    }
                }
                if !f(h, &self.prims[*i as usize]) {
                    return;
                }
            }
            if tx < ty {
                cx += sx;
                t_enter = tx;
                tx += dtx;
            } else {
                cy += sy;
                t_enter = ty;
                ty += dty;
            }
        }
        for (dh, di) in &dyn_hits[dyn_next..] {
            if !f(dh, &dynamic[*di]) {
                return;
            }
        }
    }
}
