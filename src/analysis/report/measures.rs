//! Distributions of the measured columns that decide dynamic outcomes (reach error, shift
//! and tilt before closing, lift), one histogram per run with the scene's thresholds.

use std::fmt::Write as _;

use plotters::prelude::*;

use crate::analysis::format::{count, esc};
use crate::analysis::report::data::{bin_index, Analysed, MEASURES, MEASURE_BINS};
use crate::analysis::report::plots::{
    run_color, svg_plot, tick, Chart2d, Figure, Mark, PlotResult,
};
use crate::analysis::report::run_folder::RunMeta;
use crate::error::Result;

/// The x axis of one measure: linear, or log10 for wide positive spreads.
struct Axis {
    log: bool,
    /// Smallest positive value (log scale: values below are drawn at it).
    pos_min: f64,
    lo: f64,
    hi: f64,
}

impl Axis {
    /// A value's position on the axis.
    fn at(&self, v: f64) -> f64 {
        if self.log {
            v.max(self.pos_min).log10()
        } else {
            v
        }
    }

    fn bin_width(&self) -> f64 {
        (self.hi - self.lo) / MEASURE_BINS as f64
    }
}

/// One run's histogram: trials per bin (scaled to all trials when sampled).
struct Hist {
    run: usize,
    counts: Vec<f64>,
    /// Rows with a value (all of them).
    total: u64,
    sampled: bool,
}

/// The SPEC threshold of measure `mi` in run `m`'s scene: its name and value.
fn threshold(mi: usize, m: &RunMeta) -> (&'static str, f64) {
    let t = m.scene.thresholds();
    match mi {
        0 => ("reach_pos", t.reach_pos),
        1 => ("knock_shift", t.knock_shift),
        2 => ("knock_tilt_deg", t.knock_tilt_deg),
        _ => ("lift_min", t.lift_min),
    }
}

/// The histogram of measure `mi` over the dynamic runs.
pub(crate) fn measure_figure(a: &Analysed, mi: usize) -> Result<Figure> {
    let (name, unit) = MEASURES[mi];
    let id = format!("measure-{name}");
    let dyn_runs: Vec<usize> = (0..a.metas.len())
        .filter(|&r| a.metas[r].dynamic())
        .collect();
    let mut thresholds: Vec<(String, f64)> = Vec::new();
    for &r in &dyn_runs {
        let t = threshold(mi, &a.metas[r]);
        if !thresholds.iter().any(|(_, v)| *v == t.1) {
            thresholds.push((t.0.to_string(), t.1));
        }
    }
    let axis = measure_axis(a, mi, &dyn_runs, &thresholds);
    let hists = histograms(a, mi, &dyn_runs, &axis);
    let mut legend: Vec<(Mark, String)> = hists
        .iter()
        .map(|h| {
            let text = format!(
                "{}: trials per bin ({} values)",
                a.metas[h.run].short(),
                count(h.total)
            );
            (Mark::Box(fill_of(h.run, hists.len())), text)
        })
        .collect();
    for (tname, t) in &thresholds {
        legend.push((
            Mark::Line(RED.mix(1.0)),
            format!("SPEC threshold {tname} = {} {unit}", tick(*t)),
        ));
    }
    let svg = svg_plot(&id, (520, 350), &legend, 1, |root| {
        draw_histograms(root, mi, &axis, &hists, &thresholds)
    })?;
    let caption = measure_caption(a, mi, &hists, axis.log);
    Ok(Figure { id, svg, caption })
}

/// Fill of a run's bars: darker when it is the only histogram.
fn fill_of(r: usize, histograms: usize) -> RGBAColor {
    if histograms.max(1) == 1 {
        run_color(r).mix(0.6)
    } else {
        run_color(r).mix(0.3)
    }
}

/// The range over all runs' values and the thresholds; log scale for wide positive spreads.
fn measure_axis(a: &Analysed, mi: usize, runs: &[usize], thresholds: &[(String, f64)]) -> Axis {
    let mut vmin = f64::INFINITY;
    let mut vmax = f64::NEG_INFINITY;
    let mut pos_min = f64::INFINITY;
    let values = runs
        .iter()
        .flat_map(|&r| a.data[r].measures[mi].items().copied());
    for v in values.chain(thresholds.iter().map(|(_, t)| *t)) {
        vmin = vmin.min(v);
        vmax = vmax.max(v);
        if v > 0.0 {
            pos_min = pos_min.min(v);
        }
    }
    let any = vmin.is_finite();
    let log = any && vmin > 0.0 && vmax / pos_min > 200.0;
    let mut axis = Axis {
        log,
        pos_min,
        lo: 0.0,
        hi: 1.0,
    };
    if any {
        (axis.lo, axis.hi) = (axis.at(vmin), axis.at(vmax));
    }
    if log {
        axis.lo = axis.lo.floor();
        axis.hi = (axis.hi + 0.1).ceil();
    } else {
        let pad = (axis.hi - axis.lo).abs().max(1e-9) * 0.05;
        axis.lo -= pad;
        axis.hi += pad;
    }
    if axis.hi <= axis.lo {
        axis.hi = axis.lo + 1.0;
    }
    axis
}

/// Each run's histogram of its sample, scaled to all its values when sampled.
fn histograms(a: &Analysed, mi: usize, runs: &[usize], axis: &Axis) -> Vec<Hist> {
    runs.iter()
        .map(|&r| {
            let s = &a.data[r].measures[mi];
            let mut counts = vec![0.0f64; MEASURE_BINS];
            let mut kept = 0u64;
            for &v in s.items() {
                if let Some(b) = bin_index(axis.at(v), axis.lo, axis.hi, MEASURE_BINS) {
                    counts[b] += 1.0;
                    kept += 1;
                }
            }
            let total = a.data[r].measure_counts[mi];
            let sampled = s.sampled();
            if sampled && kept > 0 {
                let scale = total as f64 / s.len() as f64;
                counts.iter_mut().for_each(|x| *x *= scale);
            }
            Hist {
                run: r,
                counts,
                total,
                sampled,
            }
        })
        .collect()
}

/// The chart: the histograms (outlined when overlaid) and the thresholds as red lines.
fn draw_histograms(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    mi: usize,
    axis: &Axis,
    hists: &[Hist],
    thresholds: &[(String, f64)],
) -> PlotResult {
    let (name, unit) = MEASURES[mi];
    let (lo, hi) = (axis.lo, axis.hi);
    let ymax = hists
        .iter()
        .flat_map(|h| h.counts.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1.0);
    let xdesc = if axis.log {
        format!("{name} ({unit}), log scale")
    } else {
        format!("{name} ({unit})")
    };
    let mut chart = ChartBuilder::on(root)
        .caption(format!("Distribution of {name}"), ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(lo..hi, 0.0f64..ymax * 1.15)?;
    chart
        .configure_mesh()
        .x_desc(xdesc.as_str())
        .y_desc("trials")
        .x_labels(8)
        .x_label_formatter(&|v| x_tick(*v, axis.log))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    for h in hists {
        draw_histogram(&mut chart, h, axis, hists.len())?;
    }
    for (_, t) in thresholds {
        let x = axis.at(*t);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x, 0.0), (x, ymax * 1.15)],
            RED.stroke_width(2),
        )))?;
    }
    Ok(())
}

/// One run's bars, outlined by a step line when `histograms` > 1 are overlaid.
fn draw_histogram(
    chart: &mut Chart2d<'_, '_>,
    h: &Hist,
    axis: &Axis,
    histograms: usize,
) -> PlotResult {
    let (lo, hi, bw) = (axis.lo, axis.hi, axis.bin_width());
    let fill = fill_of(h.run, histograms);
    chart.draw_series(
        h.counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0.0)
            .map(|(b, &c)| {
                let x0 = lo + bw * b as f64;
                Rectangle::new([(x0, 0.0), (x0 + bw, c)], fill.filled())
            }),
    )?;
    if histograms > 1 {
        let mut step = vec![(lo, 0.0)];
        for (b, &c) in h.counts.iter().enumerate() {
            let x0 = lo + bw * b as f64;
            step.push((x0, c));
            step.push((x0 + bw, c));
        }
        step.push((hi, 0.0));
        let col = run_color(h.run);
        chart.draw_series(std::iter::once(PathElement::new(step, col.stroke_width(2))))?;
    }
    Ok(())
}

/// An x tick: plain, or `1e-3` style on a log axis.
fn x_tick(v: f64, log: bool) -> String {
    if !log {
        return tick(v);
    }
    let p = 10f64.powf(v);
    if (v - v.round()).abs() < 1e-6 {
        format!("1e{:.0}", v)
    } else {
        format!("{p:.0e}")
    }
}

/// What the column is, and per run how many trials are beyond its threshold.
fn measure_caption(a: &Analysed, mi: usize, hists: &[Hist], log: bool) -> String {
    let unit = MEASURES[mi].1;
    let what = match mi {
        0 => "TCP distance from the pre-grasp pose at the end of the pre-grasp move; above reach_pos the trial is <i>unreached</i>.",
        1 => "Cylinder centroid shift before the fingers close; above knock_shift the trial is <i>knocked</i>.",
        2 => "Cylinder axis tilt before the fingers close; above knock_tilt_deg the trial is <i>knocked</i>.",
        _ => "Cylinder centroid rise at the end of the hold; below lift_min the trial is <i>dropped</i> (held free-axis cylinders are not lifted).",
    };
    let mut cap = what.to_string();
    for h in hists {
        let m = &a.metas[h.run];
        let (_, t) = threshold(mi, m);
        let sample = &a.data[h.run].measures[mi];
        let beyond = sample
            .items()
            .filter(|&&v| if mi == 3 { v < t } else { v > t })
            .count();
        let kept = sample.len();
        let share = if h.sampled {
            format!("about {:.1}%", 100.0 * beyond as f64 / kept.max(1) as f64)
        } else {
            count(beyond as u64)
        };
        let note = if h.sampled {
            format!(
                " <span class=\"note\">(histogram of a sample of {} values, scaled to all)</span>",
                count(kept as u64)
            )
        } else {
            String::new()
        };
        let side = if mi == 3 { "below" } else { "above" };
        let _ = write!(
            cap,
            "<br/>{}: {} trials with a value, {share} {side} {} {unit}{note}.",
            esc(&m.short()),
            count(h.total),
            tick(t),
        );
    }
    if log {
        cap.push_str(" Values ≤ 0 are counted in the first bin.");
    }
    cap
}
