//! The outcome map of one run: a top view of the table with the robot base, the scene's
//! placement region (ρ, φ) and each sampled trial's centroid coloured by outcome.

use std::fmt::Write as _;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::analysis::format::count;
use crate::analysis::report::data::{MapPoint, RunData};
use crate::analysis::report::plots::{
    outcome_color, svg_plot, tick, Chart2d, Figure, Mark, PlotResult,
};
use crate::analysis::report::run_folder::{RunMeta, SceneInfo};
use crate::error::Result;
use crate::outcome::Outcome;

/// What the map shows: the view rectangle and the placement region's outline.
struct MapView {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    /// (ρ min, ρ max, φ min, φ max); None when the scene has no region.
    region_range: Option<[f64; 4]>,
    /// Closed outline of the region (empty without one).
    region: Vec<(f64, f64)>,
}

const TABLE_COLOR: RGBColor = RGBColor(245, 236, 220);

fn base_color() -> RGBAColor {
    RGBColor(90, 90, 90).mix(0.35)
}

/// The outcome map of run `m` with its streamed data `d`.
pub(crate) fn map_figure(m: &RunMeta, d: &RunData) -> Result<Figure> {
    let id = format!(
        "map-{}",
        if m.label.is_empty() {
            "run".into()
        } else {
            m.label.clone()
        }
    );
    let view = map_view(&m.scene, d);
    let plot_w = 640.0;
    let plot_h = (plot_w * (view.y1 - view.y0) / (view.x1 - view.x0)).clamp(250.0, 900.0);
    let size = (plot_w as u32 + 80, plot_h as u32 + 95);
    let axis_drawn = d.map.items().any(|p| p.ax.hypot(p.ay) > 1e-9);
    let legend = map_legend(&m.scene, d, &view);
    let svg = svg_plot(&id, size, &legend, 2, |root| {
        draw_map(root, m, d, &view, axis_drawn)
    })?;
    let caption = map_caption(d.rows, d.map.len() as u64, axis_drawn);
    Ok(Figure { id, svg, caption })
}

/// The view: the base, the region and the points, padded.
fn map_view(sc: &SceneInfo, d: &RunData) -> MapView {
    let (rmin, rmax) = sc.range("distance").unwrap_or((0.0, 0.0));
    let (bmin, bmax) = sc.range("bearing_deg").unwrap_or((0.0, 0.0));
    let has_region = rmax > 0.0 && bmax >= bmin;
    let (mut x0, mut x1, mut y0, mut y1) = (-0.15f64, 0.15f64, -0.15f64, 0.15f64);
    let mut grow = |x: f64, y: f64| {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    };
    let arc = |r: f64| -> Vec<(f64, f64)> {
        (0..=48)
            .map(|k| {
                let a = (bmin + (bmax - bmin) * k as f64 / 48.0).to_radians();
                (r * a.cos(), r * a.sin())
            })
            .collect()
    };
    let mut region: Vec<(f64, f64)> = Vec::new();
    if has_region {
        region = arc(rmax);
        let mut inner = arc(rmin);
        inner.reverse();
        region.extend(inner);
        region.push(region[0]);
        for &(x, y) in &region {
            grow(x, y);
        }
    }
    for p in d.map.items() {
        if p.x.is_finite() && p.y.is_finite() && p.x.abs() < 5.0 && p.y.abs() < 5.0 {
            grow(p.x + p.ax.abs(), p.y + p.ay.abs());
            grow(p.x - p.ax.abs(), p.y - p.ay.abs());
        }
    }
    let pad = 0.05;
    MapView {
        x0: x0 - pad,
        x1: x1 + pad,
        y0: y0 - pad,
        y1: y1 + pad,
        region_range: has_region.then_some([rmin, rmax, bmin, bmax]),
        region,
    }
}

/// Table, base, region and the outcomes present (with counts of all trials).
fn map_legend(sc: &SceneInfo, d: &RunData, view: &MapView) -> Vec<(Mark, String)> {
    let mut legend: Vec<(Mark, String)> = Vec::new();
    if let Some((_, s)) = sc.table() {
        legend.push((
            Mark::Box(RGBColor(230, 215, 190).mix(1.0)),
            format!("table top {} × {} m", tick(s[0]), tick(s[1])),
        ));
    }
    legend.push((
        Mark::Dot(base_color()),
        "robot base (r = 0.1 m, at the origin)".into(),
    ));
    if let Some([rmin, rmax, bmin, bmax]) = view.region_range {
        legend.push((
            Mark::Line(BLUE.mix(1.0)),
            format!(
                "placement region ρ ∈ [{}, {}] m, φ ∈ [{}, {}]°",
                tick(rmin),
                tick(rmax),
                tick(bmin),
                tick(bmax)
            ),
        ));
    }
    for o in Outcome::ALL {
        let n = d.tally.outcomes.get(o.as_str()).copied().unwrap_or(0);
        if n > 0 {
            legend.push((
                Mark::Dot(outcome_color(o).mix(1.0)),
                format!("{} ({})", o.as_str(), count(n)),
            ));
        }
    }
    legend
}

/// The chart: axes, table top, base, +x arrow, region, then the points.
fn draw_map(
    root: &DrawingArea<SVGBackend<'_>, Shift>,
    m: &RunMeta,
    d: &RunData,
    v: &MapView,
    axis_drawn: bool,
) -> PlotResult {
    let mut chart = ChartBuilder::on(root)
        .caption(format!("Outcome map: {}", m.short()), ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(58)
        .build_cartesian_2d(v.x0..v.x1, v.y0..v.y1)?;
    chart
        .configure_mesh()
        .x_desc("x (m), forward from the robot base")
        .y_desc("y (m), to the robot's left")
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    if let Some((c, s)) = m.scene.table() {
        let tx0 = (c[0] - s[0] / 2.0).max(v.x0);
        let tx1 = (c[0] + s[0] / 2.0).min(v.x1);
        let ty0 = (c[1] - s[1] / 2.0).max(v.y0);
        let ty1 = (c[1] + s[1] / 2.0).min(v.y1);
        if tx1 > tx0 && ty1 > ty0 {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(tx0, ty0), (tx1, ty1)],
                TABLE_COLOR.filled(),
            )))?;
        }
    }
    let base: Vec<(f64, f64)> = (0..=40)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 40.0;
            (0.1 * a.cos(), 0.1 * a.sin())
        })
        .collect();
    chart.draw_series(std::iter::once(Polygon::new(base, base_color().filled())))?;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (0.15, 0.0)],
        BLACK.stroke_width(2),
    )))?;
    chart.draw_series(std::iter::once(Text::new(
        "+x",
        (0.155, 0.012),
        ("sans-serif", 12),
    )))?;
    if v.region_range.is_some() {
        chart.draw_series(std::iter::once(PathElement::new(
            v.region.clone(),
            BLUE.stroke_width(2),
        )))?;
    }
    draw_points(&mut chart, d, axis_drawn)
}

/// The sampled trials, outcome by outcome (failures over successes), with their projected
/// axes when any is drawn.
fn draw_points(chart: &mut Chart2d<'_, '_>, d: &RunData, axis_drawn: bool) -> PlotResult {
    let r = if d.map.len() > 5000 { 2 } else { 3 };
    for o in Outcome::ALL {
        let col = outcome_color(o);
        let pts: Vec<&MapPoint> = d
            .map
            .items()
            .filter(|p| p.outcome == o && p.x.is_finite() && p.y.is_finite())
            .collect();
        if pts.is_empty() {
            continue;
        }
        if axis_drawn {
            chart.draw_series(pts.iter().map(|p| {
                PathElement::new(
                    vec![(p.x - p.ax, p.y - p.ay), (p.x + p.ax, p.y + p.ay)],
                    col.mix(0.8).stroke_width(1),
                )
            }))?;
        }
        chart.draw_series(
            pts.iter()
                .map(|p| Circle::new((p.x, p.y), r, col.mix(0.75).filled())),
        )?;
    }
    Ok(())
}

/// Counts, whether the map is sampled, and what the segments are.
fn map_caption(total: u64, drawn: u64, axis_drawn: bool) -> String {
    let mut cap = format!("{} trials; legend counts are of all trials.", count(total));
    if drawn < total {
        let _ = write!(
            cap,
            " <span class=\"note\">Sampled: {} of {} trials drawn (a deterministic sample: the trials with the smallest hash of their index), to keep the page small.</span>",
            count(drawn),
            count(total)
        );
    }
    if axis_drawn {
        cap.push_str(" Segments: the cylinder axis projected on the table (length = height × horizontal part of the axis).");
    }
    cap
}
