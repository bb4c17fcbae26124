//! The success rate against one sampled parameter: per bin, the rate with its Wilson 95%
//! interval (left axis) and the trials (bars, right axis), runs overlaid.

use std::fmt::Write as _;

use plotters::prelude::*;

use crate::analysis::format::{count, esc};
use crate::analysis::report::data::{Analysed, ParamSpec, RATE_BINS};
use crate::analysis::report::plots::{
    run_color, svg_plot, tick, Chart2d, Figure, Mark, PlotResult,
};
use crate::analysis::stats::{wilson, Z95};
use crate::error::Result;

/// One run's points: (x, Wilson low, rate, Wilson high), percent.
type RatePoints = Vec<(f64, f64, f64, f64)>;

/// The rate plot of parameter `pi`.
pub(crate) fn rate_figure(a: &Analysed, pi: usize) -> Result<Figure> {
    let p = &a.params[pi];
    let id = format!("rate-{}", p.key);
    let runs: Vec<usize> = (0..a.metas.len())
        .filter(|&r| {
            let (n, _, outside) = &a.data[r].bins[pi];
            n.iter().sum::<u64>() > 0 || *outside < a.data[r].rows
        })
        .collect();
    let mut legend: Vec<(Mark, String)> = Vec::new();
    for &r in &runs {
        let col = run_color(r);
        let name = a.metas[r].short();
        legend.push((
            Mark::ErrBar(col.mix(1.0)),
            format!("{name}: success rate, Wilson 95%"),
        ));
        legend.push((Mark::Box(col.mix(0.25)), format!("{name}: trials per bin")));
    }
    let svg = svg_plot(&id, (520, 350), &legend, 1, |root| {
        draw_rates(root, a, pi, &runs)
    })?;
    Ok(Figure {
        id,
        svg,
        caption: rate_caption(a, p, pi, &runs),
    })
}

fn draw_rates(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    a: &Analysed,
    pi: usize,
    runs: &[usize],
) -> PlotResult {
    let p = &a.params[pi];
    let (lo, hi) = (p.edges[0], p.edges[RATE_BINS]);
    let bw = (hi - lo) / RATE_BINS as f64;
    let max_n = runs
        .iter()
        .flat_map(|&r| a.data[r].bins[pi].0.iter().copied())
        .max()
        .unwrap_or(1)
        .max(1);
    let nr = runs.len().max(1) as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(format!("Success rate vs {}", p.key), ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .right_y_label_area_size(55)
        .build_cartesian_2d(lo..hi, 0.0f64..105.0)?
        .set_secondary_coord(lo..hi, 0.0f64..(max_n as f64 * 1.25));
    chart
        .configure_mesh()
        .x_desc(p.axis)
        .y_desc("success rate (%)")
        .x_labels(8)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("trials per bin")
        .y_label_formatter(&|v| format!("{:.0}", v))
        .draw()?;
    for (j, &r) in runs.iter().enumerate() {
        let (n, _, _) = &a.data[r].bins[pi];
        let col = run_color(r);
        let w = bw * 0.8 / nr;
        chart.draw_secondary_series(n.iter().enumerate().map(|(b, &c)| {
            let x = lo + bw * (b as f64 + 0.1) + w * j as f64;
            Rectangle::new([(x, 0.0), (x + w, c as f64)], col.mix(0.18).filled())
        }))?;
    }
    for (j, &r) in runs.iter().enumerate() {
        let off = (j as f64 - (nr - 1.0) / 2.0) * bw * 0.12;
        draw_points(&mut chart, &rate_points(a, pi, r, off), run_color(r))?;
    }
    Ok(())
}

/// One run's rates: error bars, a thin line through them, and dots.
fn draw_points(chart: &mut Chart2d<'_, '_>, pts: &RatePoints, col: RGBColor) -> PlotResult {
    chart.draw_series(
        pts.iter()
            .map(|&(x, l, m, u)| ErrorBar::new_vertical(x, l, m, u, col.stroke_width(2), 8)),
    )?;
    chart.draw_series(LineSeries::new(
        pts.iter().map(|&(x, _, m, _)| (x, m)),
        col.mix(0.5).stroke_width(1),
    ))?;
    chart.draw_series(
        pts.iter()
            .map(|&(x, _, m, _)| Circle::new((x, m), 4, col.filled())),
    )?;
    Ok(())
}

/// Run `r`'s non-empty bins as points at the bin centre shifted by `off`.
fn rate_points(a: &Analysed, pi: usize, r: usize, off: f64) -> RatePoints {
    let e = &a.params[pi].edges;
    let (lo, hi) = (e[0], e[RATE_BINS]);
    let bw = (hi - lo) / RATE_BINS as f64;
    let (n, k, _) = &a.data[r].bins[pi];
    (0..RATE_BINS)
        .filter(|&b| n[b] > 0)
        .map(|b| {
            let w = wilson(k[b], n[b], Z95);
            (
                lo + bw * (b as f64 + 0.5) + off,
                100.0 * w[0],
                100.0 * k[b] as f64 / n[b] as f64,
                100.0 * w[1],
            )
        })
        .collect()
}

fn rate_caption(a: &Analysed, p: &ParamSpec, pi: usize, runs: &[usize]) -> String {
    let (lo, hi) = (p.edges[0], p.edges[RATE_BINS]);
    let bw = (hi - lo) / RATE_BINS as f64;
    let mut cap = format!(
        "{}: <code>{}</code>; bins from the {} ({} to {} {}, width {} {}).",
        esc(p.axis),
        esc(p.definition),
        if p.edges_from == "scene" {
            "scene's range"
        } else {
            "data's min/max"
        },
        tick(lo),
        tick(hi),
        esc(p.unit),
        tick(bw),
        esc(p.unit)
    );
    for &r in runs {
        let outside = a.data[r].bins[pi].2;
        if outside > 0 {
            let _ = write!(
                cap,
                " <span class=\"note\">{}: {} trials outside the bins.</span>",
                esc(&a.metas[r].short()),
                count(outside)
            );
        }
    }
    cap
}
