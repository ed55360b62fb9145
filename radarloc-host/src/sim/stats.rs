//! Statistics of raw polar scans, the same figures as
//! `shared/reference/README.md` gives for real ones.

use crate::dataset::oxford::RadarScan;

/// Range bands of the profile, in bins.
pub const BANDS: [(usize, usize); 9] = [
    (0, 400),
    (400, 800),
    (800, 1200),
    (1200, 1600),
    (1600, 2000),
    (2000, 2400),
    (2400, 2800),
    (2800, 3200),
    (3200, 3768),
];

/// The figures of a set of scans.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ScanStats {
    /// Scans.
    pub scans: usize,
    /// Percentiles 1, 10, 50, 90, 99, 99.9 and the maximum.
    pub percentiles: [u8; 7],
    /// Mean power.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
    /// Share of bins above 60, 80 and 100.
    pub share_above: [f64; 3],
    /// Mean power per band of [`BANDS`].
    pub band_mean: [f64; 9],
    /// 90th percentile per band.
    pub band_p90: [u8; 9],
}

fn percentile(hist: &[u64; 256], total: u64, q: f64) -> u8 {
    let target = (q * total as f64).ceil().max(1.0) as u64;
    let mut seen = 0;
    for (v, &c) in hist.iter().enumerate() {
        seen += c;
        if seen >= target {
            return v as u8;
        }
    }
    255
}

impl ScanStats {
    /// Statistics over `scans` (power bins only, metadata excluded).
    pub fn of(scans: &[RadarScan]) -> Self {
        let mut hist = [0u64; 256];
        let mut bands = [[0u64; 256]; 9];
        for scan in scans {
            for row in scan.rows() {
                for (b, &v) in row.power.iter().enumerate() {
                    hist[usize::from(v)] += 1;
                    if let Some(band) = BANDS.iter().position(|&(lo, hi)| b >= lo && b < hi) {
                        bands[band][usize::from(v)] += 1;
                    }
                }
            }
        }
        let total: u64 = hist.iter().sum();
        let mean_of = |h: &[u64; 256]| {
            let n: u64 = h.iter().sum();
            h.iter()
                .enumerate()
                .map(|(v, &c)| v as f64 * c as f64)
                .sum::<f64>()
                / n.max(1) as f64
        };
        let mean = mean_of(&hist);
        let var = hist
            .iter()
            .enumerate()
            .map(|(v, &c)| (v as f64 - mean).powi(2) * c as f64)
            .sum::<f64>()
            / total.max(1) as f64;
        let above = |t: usize| hist[t + 1..].iter().sum::<u64>() as f64 / total.max(1) as f64;
        let max = hist.iter().rposition(|&c| c > 0).unwrap_or(0) as u8;
        Self {
            scans: scans.len(),
            percentiles: [
                percentile(&hist, total, 0.01),
                percentile(&hist, total, 0.10),
                percentile(&hist, total, 0.50),
                percentile(&hist, total, 0.90),
                percentile(&hist, total, 0.99),
                percentile(&hist, total, 0.999),
                max,
            ],
            mean,
            std: var.sqrt(),
            share_above: [above(60), above(80), above(100)],
            band_mean: core::array::from_fn(|i| mean_of(&bands[i])),
            band_p90: core::array::from_fn(|i| percentile(&bands[i], bands[i].iter().sum(), 0.9)),
        }
    }

    /// The real scans' figures (`shared/reference/README.md`, 11 scans).
    pub const REAL: Self = Self {
        scans: 11,
        percentiles: [0, 0, 6, 29, 74, 106, 136],
        mean: 11.6,
        std: 15.3,
        share_above: [0.020, 0.0071, 0.0017],
        band_mean: [18.5, 17.4, 15.7, 13.4, 11.7, 9.3, 7.4, 6.8, 6.2],
        band_p90: [48, 44, 38, 33, 28, 21, 18, 17, 15],
    };

    /// A Markdown table: these figures beside `other`'s.
    pub fn table(&self, label: &str, other: &Self, other_label: &str) -> String {
        let p = |s: &Self| {
            s.percentiles
                .iter()
                .map(u8::to_string)
                .collect::<Vec<_>>()
                .join(" / ")
        };
        let sh = |s: &Self| {
            format!(
                "{:.2} % / {:.2} % / {:.2} %",
                100.0 * s.share_above[0],
                100.0 * s.share_above[1],
                100.0 * s.share_above[2]
            )
        };
        let bm = |s: &Self| {
            s.band_mean
                .iter()
                .map(|v| format!("{v:.1}"))
                .collect::<Vec<_>>()
                .join(" / ")
        };
        let bp = |s: &Self| {
            s.band_p90
                .iter()
                .map(u8::to_string)
                .collect::<Vec<_>>()
                .join(" / ")
        };
        format!(
            "| figure | {other_label} ({} scans) | {label} ({} scans) |\n| --- | --- | --- |\n\
             | percentiles 1 / 10 / 50 / 90 / 99 / 99.9 / max | {} | {} |\n\
             | mean, std | {:.1}, {:.1} | {:.1}, {:.1} |\n\
             | share of bins > 60 / > 80 / > 100 | {} | {} |\n\
             | mean by range band (400 bins each, last 568) | {} | {} |\n\
             | p90 by range band | {} | {} |\n",
            other.scans,
            self.scans,
            p(other),
            p(self),
            other.mean,
            other.std,
            self.mean,
            self.std,
            sh(other),
            sh(self),
            bm(other),
            bm(self),
            bp(other),
            bp(self)
        )
    }
}
