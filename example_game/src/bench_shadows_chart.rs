//! The `bench shadows` chart: mean |ΔV| (averaged over the scenes) against the GPU ms of the
//! shadow passes plus the shading overhead, one point per technique × setting, coloured by
//! technique, the Pareto front (no other point both faster and more accurate) joined and
//! labelled.

use plotters::prelude::*;

use crate::bench_shadows::Row;

pub struct Point {
    pub technique: &'static str,
    pub setting: String,
    pub ms: f64,
    pub err: f64,
    pub pareto: bool,
}

/// One point per technique × setting (means over the scenes), Pareto flags set.
pub fn pareto_points(rows: &[Row]) -> Vec<Point> {
    let mut out: Vec<Point> = Vec::new();
    for r in rows {
        if out
            .iter()
            .any(|p| p.technique == r.technique && p.setting == r.setting)
        {
            continue;
        }
        let same: Vec<&Row> = rows
            .iter()
            .filter(|x| x.technique == r.technique && x.setting == r.setting)
            .collect();
        let n = same.len() as f64;
        out.push(Point {
            technique: r.technique,
            setting: r.setting.clone(),
            ms: same
                .iter()
                .map(|x| (x.shadow_ms + x.shading_ms).max(0.0))
                .sum::<f64>()
                / n,
            err: same.iter().map(|x| f64::from(x.mean_abs)).sum::<f64>() / n,
            pareto: false,
        });
    }
    for i in 0..out.len() {
        let dominated = (0..out.len()).any(|j| {
            j != i
                && out[j].ms <= out[i].ms
                && out[j].err <= out[i].err
                && (out[j].ms < out[i].ms || out[j].err < out[i].err)
        });
        out[i].pareto = !dominated;
    }
    out
}

pub fn time_vs_error(path: &str, points: &[Point]) -> Result<(), String> {
    let (mut x_hi, mut y_lo, mut y_hi) = (0.0f64, f64::INFINITY, 0.0f64);
    for p in points {
        x_hi = x_hi.max(p.ms);
        y_lo = y_lo.min(p.err);
        y_hi = y_hi.max(p.err);
    }
    crate::chart::save_png(path, (960, 600), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Antumbra shadows: visibility error vs GPU time (lavapipe)",
                ("sans-serif", 22),
            )
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(
                0f64..x_hi * 1.1 + 1.0,
                ((y_lo * 0.8).max(1e-5)..y_hi * 1.25).log_scale(),
            )
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("GPU ms: shadow passes + shading overhead (960x540, median, caching off)")
            .y_desc("mean |dV| vs reference (mean of scenes)")
            .draw()
            .map_err(|e| e.to_string())?;
        let techniques = [
            "hard",
            "pcf",
            "vsm",
            "esm",
            "evsm",
            "msm",
            "pcss",
            "volume",
            "planar",
            "planar-cheap",
            "raytraced",
        ];
        for (i, t) in techniques.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.technique == *t)
                .map(|p| (p.ms, p.err))
                .collect();
            if pts.is_empty() {
                continue;
            }
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(|e| e.to_string())?
                .label(*t)
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        let mut front: Vec<&Point> = points.iter().filter(|p| p.pareto).collect();
        front.sort_by(|a, b| a.ms.total_cmp(&b.ms));
        chart
            .draw_series(LineSeries::new(
                front.iter().map(|p| (p.ms, p.err)),
                BLACK.stroke_width(1),
            ))
            .map_err(|e| e.to_string())?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        for p in &front {
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{} {}", p.technique, p.setting),
                    (p.ms, p.err),
                    ("sans-serif", 12),
                )))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    })
}
