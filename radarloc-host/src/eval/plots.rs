//! Plots as PNG (plotters, bitmap backend): cumulative distributions of the
//! errors and top-view trajectories. Text uses DejaVu Sans from the system
//! fonts when present.

use std::path::Path;

use plotters::prelude::*;

use crate::eval::ScanResult;

type PlotResult = Result<(), Box<dyn std::error::Error>>;

fn register_font() {
    use std::sync::Once;
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for p in [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
        ] {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return;
                }
            }
        }
    });
}

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// `images` side by side, top-aligned, 8 white columns apart, on white
/// (`None` without images).
pub fn montage(
    images: &[crate::dataset::oxford::GreyImage],
) -> Option<crate::dataset::oxford::GreyImage> {
    const GAP: usize = 8;
    let h = images.iter().map(|i| i.height as usize).max()?;
    let w: usize =
        images.iter().map(|i| i.width as usize).sum::<usize>() + GAP * (images.len() - 1);
    let mut pixels = vec![255u8; w * h];
    let mut x0 = 0;
    for img in images {
        let iw = img.width as usize;
        if iw > 0 {
            for (y, row) in img.pixels.chunks_exact(iw).enumerate().take(h) {
                pixels[y * w + x0..y * w + x0 + iw].copy_from_slice(row);
            }
        }
        x0 += iw + GAP;
    }
    Some(crate::dataset::oxford::GreyImage {
        width: w as u32,
        height: h as u32,
        pixels,
    })
}

/// Cumulative distributions of translation (left) and rotation (right)
/// errors, one line per named result set.
pub fn error_cdfs(path: &Path, sets: &[(&str, &[ScanResult])]) -> PlotResult {
    register_font();
    let root = BitMapBackend::new(path, (1200, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(600);
    for (area, rotation) in [(left, false), (right, true)] {
        let values = |r: &[ScanResult]| -> Vec<f64> {
            let mut v: Vec<f64> = r
                .iter()
                .map(|x| {
                    if rotation {
                        x.rotation_deg
                    } else {
                        x.translation_m
                    }
                })
                .collect();
            v.sort_by(f64::total_cmp);
            v
        };
        let max = sets
            .iter()
            .flat_map(|(_, r)| values(r))
            .fold(1e-6, f64::max)
            * 1.05;
        let mut chart = ChartBuilder::on(&area)
            .caption(
                if rotation {
                    "rotation error CDF"
                } else {
                    "translation error CDF"
                },
                ("sans-serif", 22),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..max, 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_desc(if rotation {
                "error (degrees)"
            } else {
                "error (m)"
            })
            .y_desc("share of scans")
            .draw()?;
        for (i, (name, r)) in sets.iter().enumerate() {
            let v = values(r);
            let n = v.len().max(1) as f64;
            let c = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    v.iter().enumerate().map(|(k, &x)| (x, (k + 1) as f64 / n)),
                    c.stroke_width(2),
                ))?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// Top view (north up) of the ground truth and the estimated positions.
pub fn trajectory(path: &Path, title: &str, sets: &[(&str, &[ScanResult])]) -> PlotResult {
    register_font();
    let all: Vec<[f64; 2]> = sets
        .iter()
        .flat_map(|(_, r)| {
            r.iter()
                .flat_map(|x| [[x.truth.p[1], x.truth.p[0]], [x.p[1], x.p[0]]])
        })
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for [x, y] in &all {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let span = (x1 - x0).max(y1 - y0).max(1.0) * 0.55;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let root = BitMapBackend::new(path, (800, 800)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(cx - span..cx + span, cy - span..cy + span)?;
    chart
        .configure_mesh()
        .x_desc("easting (m)")
        .y_desc("northing (m)")
        .draw()?;
    if let Some((_, r)) = sets.first() {
        chart
            .draw_series(LineSeries::new(
                r.iter().map(|x| (x.truth.p[1], x.truth.p[0])),
                BLACK.stroke_width(2),
            ))?
            .label("ground truth")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    for (i, (name, r)) in sets.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(
                r.iter()
                    .map(|x| Circle::new((x.p[1], x.p[0]), 2, c.filled())),
            )?
            .label(*name)
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    root.present()?;
    Ok(())
}

/// Translation error against scan index, one line per series, log scale,
/// with the 10 m line (the kidnapping experiment).
pub fn error_series(path: &Path, title: &str, series: &[(&str, Vec<f64>)]) -> PlotResult {
    register_font();
    let n = series
        .iter()
        .map(|(_, v)| v.len())
        .max()
        .unwrap_or(1)
        .max(2);
    let max = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .fold(20.0, f64::max)
        * 1.5;
    let root = BitMapBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(1..n, (0.1..max).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("scan (4 Hz)")
        .y_desc("translation error (m)")
        .draw()?;
    chart
        .draw_series(LineSeries::new([(1, 10.0), (n, 10.0)], BLACK.mix(0.5)))?
        .label("10 m")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
    for (i, (name, v)) in series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                v.iter().enumerate().map(|(k, &e)| (k + 1, e.max(0.1))),
                c.stroke_width(2),
            ))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    root.present()?;
    Ok(())
}
