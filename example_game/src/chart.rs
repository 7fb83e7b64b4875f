//! The `bench modes` chart: GPU ms per frame against light count, one line per mode, log–log.

use plotters::prelude::*;

use crate::bench_modes::Case;

pub fn time_vs_n(path: &str, cases: &[Case], size: glam::UVec2) -> Result<(), String> {
    let ms = |c: &Case| c.gpu_ms.unwrap_or(c.wall_ms);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for c in cases {
        lo = lo.min(ms(c));
        hi = hi.max(ms(c));
    }
    let n_max = cases.iter().map(|c| c.n).max().unwrap_or(16) as f64;
    crate::chart::save_png(path, (960, 600), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "Antumbra render modes: many-lights scene, {}x{}",
                    size.x, size.y
                ),
                ("sans-serif", 22),
            )
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(
                (12f64..n_max * 1.3).log_scale(),
                ((lo * 0.8).max(0.01)..hi * 1.3).log_scale(),
            )
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("point lights N")
            .y_desc("GPU ms per frame (median)")
            .draw()
            .map_err(|e| e.to_string())?;
        let mut modes: Vec<_> = cases.iter().map(|c| c.mode).collect();
        modes.dedup();
        modes.sort_by_key(|m| m.name());
        modes.dedup();
        for (i, mode) in modes.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            let points: Vec<(f64, f64)> = cases
                .iter()
                .filter(|c| c.mode == *mode)
                .map(|c| (c.n as f64, ms(c)))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(mode.name())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())
    })
}

/// Draws a `size` chart with `draw` into memory and writes it to `path` as PNG (through
/// `image`, so plotters needs no encoder of its own).
pub fn save_png(
    path: &str,
    size: (u32, u32),
    draw: impl FnOnce(
        &plotters::drawing::DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    ) -> Result<(), String>,
) -> Result<(), String> {
    let mut rgb = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
    }
    image::save_buffer(path, &rgb, size.0, size.1, image::ExtendedColorType::Rgb8)
        .map_err(|e| format!("{path}: {e}"))
}
