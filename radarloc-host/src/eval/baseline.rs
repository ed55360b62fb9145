//! The reference row no one can argue with: raw-pixel nearest-neighbour
//! relocalization. The database is every training scan's Cartesian image on
//! the model's input grid (the core's front end, as the network sees it)
//! with its pose; a query takes the pose of the database image with the
//! highest normalized correlation. What it costs on a device grows with
//! the mapped route (one image per scan of every mapped traversal), where
//! RadarLoc's flash and MACs do not.
//!
//! The flash-matched baseline ([`flash_matched`]) is the comparison a user
//! choosing between the two needs: a database no larger than the blob,
//! of keyframes (every k-th training scan) as thumbnails (the input image
//! averaged down to s × s), the thumbnail size and the traversals it
//! spans chosen on the validation traversal.

use crate::inputs::SequenceData;
use crate::pose::Target;

/// A database of images and their poses.
#[derive(Clone, Debug)]
pub struct NearestNeighbour {
    /// Thumbnail side (`None`: full images).
    thumbnail: Option<usize>,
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
            thumbnail: None,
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

    /// A database of every `every`-th image of `seqs` (in order, across
    /// them), each averaged down to `side` × `side` (square images).
    pub fn thumbnails(seqs: &[SequenceData], side: usize, every: usize) -> Self {
        let side = side.max(1);
        let mut db = Self {
            thumbnail: Some(side),
            pixels: side * side,
            images: Vec::new(),
            stats: Vec::new(),
            targets: Vec::new(),
        };
        let all = seqs.iter().flat_map(|s| s.images.iter().zip(&s.targets));
        for (image, target) in all.step_by(every.max(1)) {
            if let Some(t) = thumbnail(image, side) {
                db.stats.push(stats(&t));
                db.images.extend_from_slice(&t);
                db.targets.push(*target);
            }
        }
        db
    }

    /// The thumbnail side, if this is a thumbnail database.
    pub fn thumbnail_side(&self) -> Option<usize> {
        self.thumbnail
    }

    /// The pose of the best-correlated database image (`None` if the
    /// database is empty or `image` has another size), and its correlation.
    /// A thumbnail database averages `image` down first.
    pub fn query(&self, image: &[u8]) -> Option<(Target, f64)> {
        let small;
        let image = match self.thumbnail {
            Some(side) => {
                small = thumbnail(image, side)?;
                &small[..]
            }
            None => image,
        };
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

/// `image` (square, W × W) averaged down to `side` × `side` (rounded);
/// `None` if it is not square or smaller than `side`.
pub fn thumbnail(image: &[u8], side: usize) -> Option<Vec<u8>> {
    let w = (image.len() as f64).sqrt().round() as usize;
    if w * w != image.len() || w < side || side == 0 {
        return None;
    }
    let mut sum = vec![0u32; side * side];
    let mut count = vec![0u32; side * side];
    for (i, &p) in image.iter().enumerate() {
        let (y, x) = (i / w * side / w, i % w * side / w);
        sum[y * side + x] += u32::from(p);
        count[y * side + x] += 1;
    }
    Some(
        sum.iter()
            .zip(&count)
            .map(|(&s, &c)| ((s + c / 2) / c.max(1)) as u8)
            .collect(),
    )
}

/// One flash-matched candidate and how it did on the validation traversal.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FlashChoice {
    /// Thumbnail side, pixels.
    pub side: usize,
    /// Training traversals the keyframes are taken from (the first ones).
    pub traversals: usize,
    /// Every how many of their scans is a keyframe.
    pub every: usize,
    /// What a query costs.
    pub cost: QueryCost,
    /// Mean translation error on the validation traversal, m.
    pub val_mean_m: f64,
}

/// Thumbnail sides tried.
pub const FLASH_SIDES: [usize; 5] = [8, 12, 16, 24, 32];

/// The flash-matched baseline: for each thumbnail side in [`FLASH_SIDES`]
/// and database of the first 1, 4 or all of `train`, the densest keyframe
/// spacing whose database fits in `budget_bytes`; the candidate with the
/// lowest mean translation error on `val` wins. Returns it and every
/// candidate tried (`None` if none fits).
pub fn flash_matched(
    train: &[SequenceData],
    val: &SequenceData,
    budget_bytes: u64,
) -> Option<(NearestNeighbour, FlashChoice, Vec<FlashChoice>)> {
    let mut tried = Vec::new();
    let mut best: Option<(NearestNeighbour, FlashChoice)> = None;
    let mut spans = vec![1, 4, train.len()];
    spans.retain(|&n| n <= train.len() && n > 0);
    spans.dedup();
    for &side in &FLASH_SIDES {
        let per_image = (side * side + 7 * 4) as u64;
        let fits = (budget_bytes / per_image) as usize;
        for &n in &spans {
            let images: usize = train[..n].iter().map(|s| s.images.len()).sum();
            if fits == 0 || images == 0 {
                continue;
            }
            let every = images.div_ceil(fits);
            let db = NearestNeighbour::thumbnails(&train[..n], side, every);
            let errors: Vec<f64> = val
                .images
                .iter()
                .zip(&val.targets)
                .filter_map(|(image, truth)| {
                    let (t, _) = db.query(image)?;
                    Some(
                        (0..3)
                            .map(|k| (t.p[k] - truth.p[k]).powi(2))
                            .sum::<f64>()
                            .sqrt(),
                    )
                })
                .collect();
            if errors.is_empty() {
                continue;
            }
            let choice = FlashChoice {
                side,
                traversals: n,
                every,
                cost: db.cost(),
                val_mean_m: errors.iter().sum::<f64>() / errors.len() as f64,
            };
            tried.push(choice);
            if best
                .as_ref()
                .is_none_or(|(_, b)| choice.val_mean_m < b.val_mean_m)
            {
                best = Some((db, choice));
            }
        }
    }
    best.map(|(db, c)| (db, c, tried))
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

    #[test]
    fn thumbnails_average_and_the_flash_match_fits_its_budget() {
        // A 4 × 4 image of four flat quadrants → its 2 × 2 thumbnail.
        let q: Vec<u8> = (0..16)
            .map(|i| [10, 20, 30, 40][(i / 8) * 2 + (i % 4) / 2])
            .collect();
        assert_eq!(thumbnail(&q, 2).unwrap(), [10, 20, 30, 40]);
        assert!(thumbnail(&q[..15], 2).is_none());
        // 32 × 32 noise images, one per pose; the validation scans are
        // every 4th pose, so only a database with every 4th scan holds
        // them all.
        let image = |k: usize| -> Vec<u8> {
            (0..1024u64)
                .map(|i| ((i * 2_654_435_761 + k as u64 * 40_503) >> 7) as u8)
                .collect()
        };
        let train = seq((0..40).map(image).collect());
        let mut val = seq((0..40).step_by(4).map(image).collect());
        for (i, t) in val.targets.iter_mut().enumerate() {
            t.p[0] = (i * 4) as f64;
        }
        let budget = 10 * (8 * 8 + 28);
        let (db, choice, tried) = flash_matched(&[train], &val, budget).unwrap();
        assert!(choice.cost.database_bytes <= budget, "{choice:?}");
        assert!(tried.iter().all(|c| c.cost.database_bytes <= budget));
        assert_eq!(db.thumbnail_side(), Some(choice.side));
        assert_eq!(choice.side, 8, "the densest keyframes win: {tried:?}");
        assert_eq!(choice.val_mean_m, 0.0);
        assert_eq!(choice.every, 4);
        assert_eq!(db.len(), 10);
        // A keyframe is found exactly.
        assert_eq!(db.query(&image(8)).unwrap().0.p[0], 8.0);
    }
}
