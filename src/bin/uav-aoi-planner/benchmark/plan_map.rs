//! A map of a plan as SVG, or PNG when the file name ends in `.png` (`plan --svg`): the hover disks, the heads sized by their node count,
//! the chosen hover points numbered in visiting order, the route of every UAV in its own colour,
//! the base (square) and, for a mission in progress, where the UAV is now (triangle); the caption
//! gives the total AoI and the mission time.

use std::path::Path;

use plotters::prelude::*;

use super::plots::register_font;
use uav_aoi_planner::instance::Instance;
use uav_aoi_planner::plan::Plan;

const SIZE: (u32, u32) = (820, 820);

/// One UAV's plan on the map.
pub struct MapRoute<'a> {
    pub label: &'a str,
    pub plan: &'a Plan,
}

/// Writes the map of `routes` over `instance` (disks of radius `hover_radius_m`) to `file`.
pub fn write_plan_map(
    file: &Path,
    instance: &Instance,
    routes: &[MapRoute],
    hover_radius_m: Option<f64>,
    caption: &str,
) -> anyhow::Result<()> {
    register_font();
    let drawn = match file.extension().is_some_and(|e| e == "png") {
        true => draw(
            BitMapBackend::new(file, SIZE).into_drawing_area(),
            instance,
            routes,
            hover_radius_m,
            caption,
        ),
        false => draw(
            SVGBackend::new(file, SIZE).into_drawing_area(),
            instance,
            routes,
            hover_radius_m,
            caption,
        ),
    };
    drawn.map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))
}

/// Draws `routes` over `instance` on `root`.
// Long because a map is drawn in layers, back to front: the view, the disks, the heads, the
// routes, their hover points, the base and the legend.
fn draw<B: DrawingBackend>(
    root: DrawingArea<B, plotters::coord::Shift>,
    instance: &Instance,
    routes: &[MapRoute],
    hover_radius_m: Option<f64>,
    caption: &str,
) -> Result<(), String>
where
    B::ErrorType: 'static,
{
    let error = |e: DrawingAreaErrorKind<B::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(error)?;
    let radius_m = hover_radius_m.unwrap_or(0.0);
    // A square view around everything drawn, so distances look as they are.
    let points: Vec<(f64, f64)> = instance
        .clusters
        .iter()
        .flat_map(|c| {
            [
                (c.x - radius_m, c.y - radius_m),
                (c.x + radius_m, c.y + radius_m),
            ]
        })
        .chain([(instance.start.x, instance.start.y)])
        .chain(routes.iter().flat_map(|r| {
            let p = r.plan;
            p.departure
                .iter()
                .map(|d| (d.x, d.y))
                .chain([(p.start.x, p.start.y)])
                .collect::<Vec<_>>()
        }))
        .collect();
    let (x_min, x_max) = span(points.iter().map(|p| p.0));
    let (y_min, y_max) = span(points.iter().map(|p| p.1));
    let side = (x_max - x_min).max(y_max - y_min).max(1.0) * 1.08;
    let (cx, cy) = ((x_min + x_max) / 2.0, (y_min + y_max) / 2.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 18))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(
            (cx - side / 2.0)..(cx + side / 2.0),
            (cy - side / 2.0)..(cy + side / 2.0),
        )
        .map_err(error)?;
    // With a datum, the axes say where the map lies: each tick's longitude (latitude) on the
    // view's horizontal (vertical) centre line.
    let on_earth = |x: f64, y: f64| {
        let datum = instance.datum?;
        datum.to_geographic("map axis", x, y, 0.0).ok()
    };
    let (x_desc, y_desc) = match instance.datum {
        Some(_) => ("longitude (deg)", "latitude (deg)"),
        None => ("x (m)", "y (m)"),
    };
    let x_label =
        |v: &f64| on_earth(*v, cy).map_or(format!("{v:.0}"), |p| format!("{:.4}", p.longitude_deg));
    let y_label =
        |v: &f64| on_earth(cx, *v).map_or(format!("{v:.0}"), |p| format!("{:.4}", p.latitude_deg));
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 13))
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .light_line_style(WHITE)
        .draw()
        .map_err(error)?;

    if radius_m > 0.0 {
        chart
            .draw_series(instance.clusters.iter().map(|c| {
                let outline: Vec<(f64, f64)> = (0..48)
                    .map(|i| {
                        let angle = i as f64 / 48.0 * std::f64::consts::TAU;
                        (c.x + radius_m * angle.cos(), c.y + radius_m * angle.sin())
                    })
                    .collect();
                Polygon::new(outline, RGBColor(120, 160, 220).mix(0.15).filled())
            }))
            .map_err(error)?;
    }
    chart
        .draw_series(instance.clusters.iter().map(|c| {
            let size = 3 + (f64::from(c.node_count).sqrt() * 1.2) as i32;
            Circle::new((c.x, c.y), size, RGBColor(60, 60, 60).filled())
        }))
        .map_err(error)?;

    for (index, route) in routes.iter().enumerate() {
        let color = Palette99::pick(index).to_rgba();
        let plan = route.plan;
        let from = plan.departure.as_ref().unwrap_or(&plan.start);
        let flies = !plan.waypoints.is_empty() || plan.departure.is_some();
        let path: Vec<(f64, f64)> = std::iter::once((from.x, from.y))
            .chain(plan.waypoints.iter().map(|w| (w.x, w.y)))
            .chain(flies.then_some((plan.start.x, plan.start.y)))
            .collect();
        chart
            .draw_series(LineSeries::new(path, color.stroke_width(2)))
            .map_err(error)?
            .label(format!(
                "{}: {} stops, total AoI {:.0} s, mission {:.0} s",
                route.label,
                plan.waypoints.len(),
                plan.total_aoi,
                plan.mission_time
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(plan.waypoints.iter().enumerate().map(|(g, w)| {
                EmptyElement::at((w.x, w.y))
                    + Circle::new((0, 0), 4, color.filled())
                    + Text::new(format!("{}", g + 1), (6, -14), ("sans-serif", 13))
            }))
            .map_err(error)?;
        if let Some(uav) = &plan.departure {
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    (uav.x, uav.y),
                    9,
                    color.filled(),
                )))
                .map_err(error)?;
        }
    }
    // The bases: the instance's, and each UAV's own where it has one.
    let bases = std::iter::once((instance.start.x, instance.start.y))
        .chain(routes.iter().map(|r| (r.plan.start.x, r.plan.start.y)));
    chart
        .draw_series(bases.map(|base| {
            EmptyElement::at(base) + Rectangle::new([(-7, -7), (7, 7)], BLACK.filled())
        }))
        .map_err(error)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(error)?;
    root.present().map_err(error)
}

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}
