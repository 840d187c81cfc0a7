//! Line charts of benchmark results, written as SVG and PNG side by side. The PNG's text uses the
//! embedded DejaVu Sans, so no system font is needed.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a chart: per x, the mean and the spread drawn as an error bar.
pub struct Series {
    pub name: String,
    pub points: Vec<SeriesPoint>,
}

#[derive(Debug, Clone, Copy)]
pub struct SeriesPoint {
    pub x: f64,
    pub mean: f64,
    pub low: f64,
    pub high: f64,
}

pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
}

const SIZE: (u32, u32) = (900, 560);

/// Writes `<stem>.svg` and `<stem>.png`; a chart without data (an experiment not run yet) is
/// skipped, and any older files of it are left as they are.
pub(crate) fn write_chart(stem: &Path, chart: &Chart) -> anyhow::Result<()> {
    if chart.series.iter().all(|s| s.points.is_empty()) {
        return Ok(());
    }
    register_font();
    let svg = stem.with_extension("svg");
    draw(SVGBackend::new(&svg, SIZE).into_drawing_area(), chart)
        .map_err(|e| anyhow::anyhow!("{}: {e}", svg.display()))?;
    let png = stem.with_extension("png");
    draw(BitMapBackend::new(&png, SIZE).into_drawing_area(), chart)
        .map_err(|e| anyhow::anyhow!("{}: {e}", png.display()))
}

/// Makes the embedded DejaVu Sans the "sans-serif" of every chart (once per process).
pub(crate) fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        // Only fails for a font file that is not TrueType; the embedded one is.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn draw<B: DrawingBackend>(root: DrawingArea<B, Shift>, chart: &Chart) -> Result<(), String>
where
    B::ErrorType: 'static,
{
    let error = |e: DrawingAreaErrorKind<B::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(error)?;
    let points = || chart.series.iter().flat_map(|s| &s.points);
    let (x_min, x_max) = bounds(points().map(|p| p.x));
    let (y_min, y_max) = bounds(points().flat_map(|p| [p.low, p.high, p.mean]));
    let x_pad = ((x_max - x_min) * 0.04).max(0.5);
    let y_pad = ((y_max - y_min) * 0.06).max(y_max.abs() * 0.01).max(1e-9);
    let mut context = ChartBuilder::on(&root)
        .caption(chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(
            (x_min - x_pad)..(x_max + x_pad),
            (y_min - y_pad)..(y_max + y_pad),
        )
        .map_err(error)?;
    context
        .configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(error)?;
    // Error bars of different series at one x are shifted apart a little, so they stay legible.
    let dodge = (x_max - x_min).max(1.0) * 0.006;
    let middle = chart.series.len().saturating_sub(1) as f64 / 2.0;
    for (index, series) in chart.series.iter().enumerate() {
        let color = Palette99::pick(index).to_rgba();
        let shift = (index as f64 - middle) * dodge;
        let line = series.points.iter().map(|p| (p.x, p.mean));
        context
            .draw_series(LineSeries::new(line, color.stroke_width(2)))
            .map_err(error)?
            .label(series.name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        context
            .draw_series(series.points.iter().map(|p| {
                ErrorBar::new_vertical(p.x + shift, p.low, p.mean, p.high, color.filled(), 6)
            }))
            .map_err(error)?;
    }
    context
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(error)?;
    root.present().map_err(error)
}

/// An axis number as people write it: 900 k, 1.5 M, 40, 1.05 (not "900000.0").
fn tick_label(value: f64) -> String {
    let trimmed = |text: String| match text.contains('.') {
        true => text.trim_end_matches('0').trim_end_matches('.').to_owned(),
        false => text,
    };
    let magnitude = value.abs();
    if magnitude >= 1e6 {
        format!("{} M", trimmed(format!("{:.2}", value / 1e6)))
    } else if magnitude >= 1e4 {
        format!("{} k", trimmed(format!("{:.1}", value / 1e3)))
    } else if (value - value.round()).abs() < 1e-9 {
        format!("{value:.0}")
    } else {
        trimmed(format!("{value:.3}"))
    }
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

#[cfg(test)]
mod tests {
    use super::tick_label;

    #[test]
    fn tick_labels_read_like_numbers() {
        for (value, label) in [
            (900_000.0, "900 k"),
            (1_500_000.0, "1.5 M"),
            (12_500.0, "12.5 k"),
            (40.0, "40"),
            (-2.0, "-2"),
            (1.05, "1.05"),
            (0.1234, "0.123"),
            (0.0, "0"),
        ] {
            assert_eq!(tick_label(value), label);
        }
    }
}
