//! SVG drawing with plotters: one SVG per plot with its legend in a strip below the chart,
//! axis ticks, the colours of outcomes and runs, and the grouped-bar chart used for the
//! outcome, candidate and rejection plots.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::analysis::format::count;
use crate::error::{HarnessError, Result};
use crate::outcome::Outcome;

/// What a drawing closure returns.
pub(crate) type PlotResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Draws one SVG with plotters.
pub(crate) fn svg(
    id: &str,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> PlotResult,
) -> Result<String> {
    let mut buf = String::new();
    let res = (|| -> PlotResult {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })();
    res.map_err(|e| HarnessError::internal(format!("drawing the {id} plot"), e))?;
    Ok(buf)
}

/// A chart with f64 axes drawn into an SVG.
pub(crate) type Chart2d<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A legend entry's marker.
#[derive(Clone, Copy)]
pub(crate) enum Mark {
    /// A filled square.
    Box(RGBAColor),
    /// A line.
    Line(RGBAColor),
    /// A dot.
    Dot(RGBAColor),
    /// An error bar with its dot.
    ErrBar(RGBAColor),
}

/// Height of one legend row, pixels.
const LEGEND_ROW: u32 = 17;

/// Draws one SVG with plotters: the chart on top and its legend in a strip below it, in
/// `cols` columns, so the legend never hides data.
pub(crate) fn svg_plot(
    id: &str,
    size: (u32, u32),
    legend: &[(Mark, String)],
    cols: usize,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> PlotResult,
) -> Result<String> {
    let cols = cols.max(1);
    let rows = legend.len().div_ceil(cols) as u32;
    let lh = if rows == 0 { 0 } else { rows * LEGEND_ROW + 10 };
    svg(id, (size.0, size.1 + lh), |root| {
        let (top, bottom) = root.split_vertically(size.1);
        draw(&top)?;
        let w = size.0 as i32;
        for (i, (mark, label)) in legend.iter().enumerate() {
            let c = (i % cols) as i32;
            let r = (i / cols) as i32;
            let x = 50 + c * (w - 60) / cols as i32;
            let y = 4 + r * LEGEND_ROW as i32 + 7;
            match *mark {
                Mark::Box(col) => bottom.draw(&Rectangle::new(
                    [(x - 6, y - 5), (x + 6, y + 5)],
                    col.filled(),
                ))?,
                Mark::Line(col) => bottom.draw(&PathElement::new(
                    vec![(x - 9, y), (x + 9, y)],
                    col.stroke_width(2),
                ))?,
                Mark::Dot(col) => bottom.draw(&Circle::new((x, y), 4, col.filled()))?,
                Mark::ErrBar(col) => {
                    bottom.draw(&PathElement::new(
                        vec![(x, y - 6), (x, y + 6)],
                        col.stroke_width(2),
                    ))?;
                    bottom.draw(&Circle::new((x, y), 3, col.filled()))?;
                }
            }
            bottom.draw(&Text::new(
                label.clone(),
                (x + 14, y - 6),
                ("sans-serif", 12),
            ))?;
        }
        Ok(())
    })
}

/// An axis tick: at most 4 decimals, trailing zeros dropped, no "-0".
pub(crate) fn tick(v: f64) -> String {
    if v.abs() < 1e-12 {
        return "0".into();
    }
    if v.abs() < 1e-4 {
        return format!("{v:.0e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The colour of an outcome on every plot.
pub(crate) fn outcome_color(o: Outcome) -> RGBColor {
    match o {
        Outcome::Success => RGBColor(44, 160, 44),
        Outcome::NoCandidate => RGBColor(127, 127, 127),
        Outcome::Unreached => RGBColor(255, 127, 14),
        Outcome::Knocked => RGBColor(148, 103, 189),
        Outcome::Missed => RGBColor(23, 190, 207),
        Outcome::Dropped => RGBColor(214, 39, 40),
        Outcome::Unstable => RGBColor(0, 0, 0),
    }
}

/// The colour of run `i` when runs are overlaid.
pub(crate) fn run_color(i: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ];
    C[i % C.len()]
}

/// One bar of a [`GroupedBars`] chart.
pub(crate) struct Bar {
    /// The category's position on the x axis (its index, offset by `first`).
    pub(crate) at: f64,
    /// Bar height.
    pub(crate) value: f64,
    /// Colour (drawn at 80% opacity).
    pub(crate) color: RGBColor,
    /// The count written over the bar, if any.
    pub(crate) label: Option<u64>,
}

/// A bar chart with one group of bars per run side by side in each category.
pub(crate) struct GroupedBars<'a> {
    /// Plot id (for error messages).
    pub(crate) id: &'a str,
    /// Chart size without the legend, pixels.
    pub(crate) size: (u32, u32),
    /// Chart title.
    pub(crate) title: &'a str,
    /// Width of the y label area, pixels.
    pub(crate) y_label_area: u32,
    /// Category names; category i sits at x = `first` + i.
    pub(crate) categories: &'a [String],
    /// Position of the first category.
    pub(crate) first: f64,
    /// Number of x ticks asked of plotters.
    pub(crate) x_labels: usize,
    /// X axis title.
    pub(crate) x_desc: &'a str,
    /// Y axis title.
    pub(crate) y_desc: &'a str,
    /// Top of the y axis.
    pub(crate) y_max: f64,
    /// Y tick text.
    pub(crate) y_tick: &'a dyn Fn(&f64) -> String,
    /// Bars of each run (group r is drawn r-th in each category).
    pub(crate) groups: Vec<Vec<Bar>>,
    /// Where a label goes: (fraction of the bar width right of its left edge, height above
    /// the bar).
    pub(crate) label_offset: (f64, f64),
    /// Legend entries and columns.
    pub(crate) legend: &'a [(Mark, String)],
    /// Legend columns.
    pub(crate) legend_cols: usize,
}

/// Draws a [`GroupedBars`] chart: in each category the runs' bars side by side, 0.8 wide
/// in all, each with its count over it when labelled.
pub(crate) fn grouped_bars(c: &GroupedBars<'_>) -> Result<String> {
    let n = c.categories.len().max(1) as f64;
    let x_range = (c.first - 0.5)..(c.first + n - 0.5);
    let label = |v: &f64| {
        let i = v.round();
        let k = i - c.first;
        if (v - i).abs() < 1e-6 && k >= 0.0 && (k as usize) < c.categories.len() {
            c.categories[k as usize].clone()
        } else {
            String::new()
        }
    };
    svg_plot(c.id, c.size, c.legend, c.legend_cols, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(c.title, ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(c.y_label_area)
            .build_cartesian_2d(x_range, 0.0f64..c.y_max)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(c.x_labels)
            .x_label_formatter(&label)
            .x_desc(c.x_desc)
            .y_desc(c.y_desc)
            .y_label_formatter(c.y_tick)
            .draw()?;
        let w = 0.8 / c.groups.len() as f64;
        for (r, bars) in c.groups.iter().enumerate() {
            let x = |b: &Bar| b.at - 0.4 + w * r as f64;
            chart.draw_series(bars.iter().map(|b| {
                Rectangle::new(
                    [(x(b), 0.0), (x(b) + w * 0.92, b.value)],
                    b.color.mix(0.8).filled(),
                )
            }))?;
            if bars.iter().any(|b| b.label.is_some()) {
                let (dx, dy) = c.label_offset;
                chart.draw_series(bars.iter().filter_map(|b| {
                    let n = b.label?;
                    let at = (x(b) + w * dx, b.value + dy);
                    Some(Text::new(count(n), at, ("sans-serif", 11)))
                }))?;
            }
        }
        Ok(())
    })
}

/// One plot of the page: its id, its SVG and its caption (HTML).
pub(crate) struct Figure {
    /// Plot id; the figure's element id is `plot-<id>`.
    pub(crate) id: String,
    /// The SVG document.
    pub(crate) svg: String,
    /// Caption, HTML.
    pub(crate) caption: String,
}
