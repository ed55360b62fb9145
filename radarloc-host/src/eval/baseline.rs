//! The reference row no one can argue with: raw-pixel nearest-neighbour
//! relocalization. The database is every training scan's Cartesian image on
//! the model's input grid (the core's front end, as the network sees it)
//! with its pose; a query takes the pose of the database image with the
//! highest normalized correlation. What it costs on a device grows with
//! the mapped route (one image per scan of every mapped traversal), where
//! RadarLoc's flash and MACs do not.

use crate::inputs::SequenceData;
use crate::pose::Target;

/// A database of images and their poses.
#[derive(Clone, Debug)]
pub struct NearestNeighbour {
    pixels: usize,
    /// Images, concatenated.
    images: Vec<u8>,
    /// Per image: Σ pixel and ‖pixel − mean‖ (for the correlation).
    stats: Vec<(u64, f64)>,
    targets: Vec<Target>,
}

/// What one query costs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct QueryCost {
    /// Database images compared.
    pub images: usize,
    /// Multiply-accumulates (one per pixel per database image).
    pub macs: u64,
    /// Database bytes on a device: each image (u8) and its pose (7 × f32).
    pub database_bytes: u64,
}

fn stats(image: &[u8]) -> (u64, f64) {
    let n = image.len().max(1) as f64;
    let sum: u64 = image.iter().map(|&p| u64::from(p)).sum();
    let sq: u64 = image.iter().map(|&p| u64::from(p) * u64::from(p)).sum();
    let mean = sum as f64 / n;
    (sum, (sq as f64 - n * mean * mean).max(0.0).sqrt())
}

fn dot(a: &[u8], b: &[u8]) -> u64 {
    // u8·u8 ≤ 65 025: 64 px fit a u32 partial sum many times over.
    a.chunks(64)
        .zip(b.chunks(64))
        .map(|(x, y)| {
            x.iter()
                .zip(y)
                .map(|(&p, &q)| u32::from(p) * u32::from(q))
                .sum::<u32>() as u64
        })
        .sum()
}

impl NearestNeighbour {
    /// The database of `seqs` (all images the same size).
    pub fn new(seqs: &[SequenceData]) -> Self {
        let pixels = seqs
            .iter()
            .flat_map(|s| s.images.first())
            .map(Vec::len)
            .next()
            .unwrap_or(0);
        let mut db = Self {
            pixels,
            images: Vec::new(),
            stats: Vec::new(),
            targets: Vec::new(),
        };
        for s in seqs {
            for (image, target) in s.images.iter().zip(&s.targets) {
                if image.len() == pixels {
                    db.images.extend_from_slice(image);
                    db.stats.push(stats(image));
                    db.targets.push(*target);
                }
            }
        }
        db
    }

    /// Database images.
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    /// Whether the database is empty.
    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// What one query costs.
    pub fn cost(&self) -> QueryCost {
        QueryCost {
            images: self.len(),
            macs: (self.len() * self.pixels) as u64,
            database_bytes: (self.len() * (self.pixels + 7 * 4)) as u64,
        }
    }

    /// The pose of the best-correlated database image (`None` if the
    /// database is empty or `image` has another size), and its correlation.
    pub fn query(&self, image: &[u8]) -> Option<(Target, f64)> {
        if image.len() != self.pixels || self.is_empty() {
            return None;
        }
        let n = self.pixels as f64;
        let (qs, qn) = stats(image);
        let mut best: Option<(usize, f64)> = None;
        for (k, (db, &(ds, dn))) in self
            .images
            .chunks_exact(self.pixels)
            .zip(&self.stats)
            .enumerate()
        {
            let cov = dot(image, db) as f64 - qs as f64 * ds as f64 / n;
            let denom = qn * dn;
            let ncc = if denom > 0.0 { cov / denom } else { -1.0 };
            if best.is_none_or(|(_, b)| ncc > b) {
                best = Some((k, ncc));
            }
        }
        best.and_then(|(k, c)| self.targets.get(k).map(|t| (*t, c)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(images: Vec<Vec<u8>>) -> SequenceData {
        let n = images.len();
        SequenceData {
            name: "s".into(),
            targets: (0..n)
                .map(|i| Target {
                    p: [i as f64, 0.0, 0.0],
                    log_q: [0.0; 3],
                })
                .collect(),
            timestamps: (0..n as i64).collect(),
            images,
        }
    }

    #[test]
    fn finds_the_correlated_image_whatever_its_brightness() {
        let a: Vec<u8> = (0..64).map(|i| (i * 3 % 50) as u8).collect();
        let b: Vec<u8> = (0..64).map(|i| (i * 7 % 31) as u8).collect();
        let c: Vec<u8> = (0..64).map(|i| (i % 2 * 40) as u8).collect();
        let db = NearestNeighbour::new(&[seq(vec![a.clone(), b.clone(), c])]);
        // b scaled and offset: normalized correlation 1 with b.
        let q: Vec<u8> = b.iter().map(|&p| p * 2 + 10).collect();
        let (t, ncc) = db.query(&q).unwrap();
        assert_eq!(t.p[0], 1.0);
        assert!((ncc - 1.0).abs() < 1e-9, "{ncc}");
        assert_eq!(db.query(&a).unwrap().0.p[0], 0.0);
        assert!(db.query(&a[..10]).is_none());
        assert_eq!(db.cost().macs, 3 * 64);
        assert_eq!(db.cost().database_bytes, 3 * (64 + 28));
    }
}
