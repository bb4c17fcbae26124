//! The sweep's `report.html`: the success rate with its Wilson 95% interval against the
//! varied value (one line per value of the second field in a grid), the outcome shares
//! stacked per value, for a two-field grid a heat map of the rate, and the table of
//! `sweep.csv` with links to each value's run folder. Self-contained inline SVG (plotters),
//! drawn with the run report's plot helpers.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use crate::analysis::format::{esc, p_value, pct};
use crate::analysis::report::page::{svg_width, CSS};
use crate::analysis::report::plots::{
    outcome_color, run_color, svg_plot, tick, Figure, Mark, PlotResult,
};
use crate::error::{HarnessError, Result, SweepProblem};
use crate::outcome::Outcome;
use crate::sweep::definition::{read_def, SweepDef};
use crate::sweep::table::{build_table, changed_trials, ChangedTrial, SweepRow};
use crate::view::clips::write_trial_clip;

/// Writes the page of the finished sweep in `dir` to `out` (a temporary file, renamed);
/// with `clips` > 0, first the 3-D clips of the first `clips` trials of every value whose
/// outcome differs from the reference value's, at both values, into `clips/` beside it.
pub fn write_sweep_report(dir: &Path, out: &Path, clips: usize) -> Result<()> {
    let def: SweepDef = read_def(dir)?;
    let unfinished = |e: HarnessError| HarnessError::Sweep {
        dir: dir.to_path_buf(),
        problem: SweepProblem::Unfinished {
            cause: e.to_string(),
        },
    };
    let rows = build_table(&def, dir).map_err(unfinished)?;
    let changed = if clips > 0 {
        changed_trials(&def, dir, clips).map_err(unfinished)?
    } else {
        Vec::new()
    };
    write_changed_clips(&def, dir, out, &changed)?;
    let mut html = sweep_page(&def, &rows)?;
    if clips > 0 {
        let body = html.len() - "</body>\n</html>\n".len();
        html.insert_str(body, &changed_table(&def, &changed));
    }
    crate::run::files::write_text_atomic(out, &html, "writing report")
}

/// The HTML of the sweep page.
pub fn sweep_page(def: &SweepDef, rows: &[SweepRow]) -> Result<String> {
    let fields: Vec<&str> = def.vary.iter().map(|v| v.field.as_str()).collect();
    let title = format!("grasp-harness sweep of {}", fields.join(" × "));
    let mut h = format!(
        "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>{t}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{t}</h1>\n<p>Made by grasp-harness {} from <code>sweep.json</code> and the verified <code>trials.csv</code> of every value. Every value ran the same trials with the same seed, so trial k of every value started from the same cylinder (common random numbers).</p>\n",
        esc(&def.harness_version),
        t = esc(&title)
    );
    definition_table(&mut h, def);
    let mut figs = vec![rate_figure(def, rows)?, outcome_figure(def, rows)?];
    if def.vary.len() == 2 {
        figs.push(heat_figure(def, rows)?);
    }
    h.push_str(
        "<h2>Success rate and outcomes against the varied value</h2>\n<div class=\"plots\">\n",
    );
    for Figure { id, svg, caption } in figs {
        let _ = write!(
            h,
            "<figure class=\"plot\" id=\"plot-{id}\" style=\"width:{}px\">\n{svg}\n<figcaption>{caption}</figcaption>\n</figure>\n",
            svg_width(&svg)
        );
    }
    h.push_str("</div>\n");
    values_table(&mut h, def, rows);
    h.push_str("</body>\n</html>\n");
    Ok(h)
}

/// The clip of trial `trial` at value `value`, relative to the report's folder.
fn clip_file(value: usize, trial: u64) -> String {
    format!("clips/value{value:03}-trial-{trial}.html")
}

/// Writes the clips of the changed trials, at their value and at the reference value.
fn write_changed_clips(
    def: &SweepDef,
    dir: &Path,
    out: &Path,
    changed: &[ChangedTrial],
) -> Result<()> {
    let folder = out.parent().unwrap_or(Path::new("."));
    if !changed.is_empty() {
        let clips = folder.join("clips");
        std::fs::create_dir_all(&clips)
            .map_err(|e| HarnessError::io(&clips, "creating the clips folder", e))?;
    }
    let points = def.points();
    for c in changed {
        for v in [def.reference, c.value] {
            let run = def.folder_of(dir, &points[v]);
            write_trial_clip(&run, c.trial, &folder.join(clip_file(v, c.trial)))?;
        }
    }
    Ok(())
}

/// The table of the changed trials with their clips.
fn changed_table(def: &SweepDef, changed: &[ChangedTrial]) -> String {
    let points = def.points();
    let mut h = String::from("<h2>Trials that changed outcome</h2>\n<p>For every value, its first trials whose outcome differs from the reference value's (the same cylinder: trial k of every value samples the same one), with the 3-D clip of the trial at both values.</p>\n<table>\n<tr><th>value</th><th>trial</th><th>at the reference</th><th>at this value</th><th>clips</th></tr>\n");
    for c in changed {
        let _ = writeln!(
            h,
            "<tr><td>{} {}</td><td class=\"num\">{}</td><td>{}</td><td>{}</td><td><a class=\"clip\" href=\"{}\">reference</a> · <a class=\"clip\" href=\"{}\">this value</a></td></tr>",
            c.value,
            esc(&def.label(&points[c.value])),
            c.trial,
            c.reference_outcome.as_str(),
            c.outcome.as_str(),
            esc(&clip_file(def.reference, c.trial)),
            esc(&clip_file(c.value, c.trial)),
        );
    }
    if changed.is_empty() {
        h.push_str(
            "<tr><td colspan=\"5\">none: every trial has the reference value's outcome</td></tr>\n",
        );
    }
    h.push_str("</table>\n");
    h
}

/// The sweep's definition: scene, mode, seed, trials, shard, overrides, reference.
fn definition_table(h: &mut String, def: &SweepDef) {
    let points = def.points();
    let reference = &points[def.reference];
    let items = [
        ("scene file", esc(&def.scene_file)),
        ("mode", esc(def.mode.as_str())),
        ("seed", def.seed.to_string()),
        ("trials per value", def.trials.to_string()),
        ("shard", def.shard.map_or("none".into(), |s| s.label())),
        ("--set overrides", esc(&def.overrides.join(", "))),
        ("values", points.len().to_string()),
        (
            "paired against",
            format!("value {} ({})", reference.index, esc(&def.label(reference))),
        ),
    ];
    h.push_str("<h2>Sweep</h2>\n<table>\n");
    for (k, v) in items {
        let _ = writeln!(h, "<tr><th>{}</th><td>{v}</td></tr>", esc(k));
    }
    h.push_str("</table>\n");
}

/// The rows of `sweep.csv` as a table, each value's folder named.
fn values_table(h: &mut String, def: &SweepDef, rows: &[SweepRow]) {
    h.push_str("<h2>Values</h2>\n<p>b = trials that succeed at the reference value and fail at this one, c = the reverse; p = exact two-sided McNemar test of b against c (binomial, n = b + c, p = ½).</p>\n<table>\n<tr><th>value</th>");
    for v in &def.vary {
        let _ = write!(h, "<th>{}</th>", esc(&v.field));
    }
    h.push_str("<th>successes</th><th>rate (Wilson 95%)</th>");
    for o in Outcome::ALL {
        let _ = write!(h, "<th>{}</th>", o.as_str());
    }
    h.push_str("<th>b</th><th>c</th><th>McNemar p</th><th>run folder</th></tr>\n");
    for r in rows {
        let _ = write!(h, "<tr><td class=\"num\">{}</td>", r.value);
        for x in &r.values {
            let _ = write!(h, "<td>{}</td>", esc(x));
        }
        let _ = write!(
            h,
            "<td class=\"num\">{}/{}</td><td class=\"num\">{} ({}–{})</td>",
            r.successes,
            r.trials,
            pct(r.rate),
            pct(r.wilson95[0]),
            pct(r.wilson95[1])
        );
        for n in &r.outcomes {
            let _ = write!(h, "<td class=\"num\">{n}</td>");
        }
        let _ = writeln!(
            h,
            "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td><code>{}</code></td></tr>",
            r.success_to_failure,
            r.failure_to_success,
            p_value(r.mcnemar_p),
            esc(&r.folder)
        );
    }
    h.push_str("</table>\n");
}

/// The x axis of the rate plot: the first field's values as numbers when they all are,
/// else their positions (labelled by the values).
struct XAxis {
    /// x of each value of the first field.
    at: Vec<f64>,
    /// Labels when categorical.
    labels: Option<Vec<String>>,
}

fn x_axis(def: &SweepDef) -> XAxis {
    let values = &def.vary[0].values;
    let nums: Option<Vec<f64>> = values.iter().map(|v| v.parse::<f64>().ok()).collect();
    match nums {
        Some(at) if at.iter().all(|x| x.is_finite()) => XAxis { at, labels: None },
        _ => XAxis {
            at: (0..values.len()).map(|i| i as f64).collect(),
            labels: Some(values.clone()),
        },
    }
}

/// A point of the rate plot: x and the (Wilson low, rate, Wilson high), percent.
type RatePoint = (f64, [f64; 3]);

/// One line of the rate plot: its legend text and points.
struct Series {
    label: String,
    points: Vec<RatePoint>,
}

/// The lines of the rate plot: one per value of the fields after the first (one line for
/// a single field), x the first field's value.
fn rate_series(def: &SweepDef, rows: &[SweepRow], ax: &XAxis) -> Vec<Series> {
    let inner: usize = def.vary[1..].iter().map(|v| v.values.len()).product();
    let rest: Vec<&str> = def.vary[1..].iter().map(|v| v.field.as_str()).collect();
    (0..inner)
        .map(|j| {
            let points = (0..ax.at.len())
                .map(|i| {
                    let r = &rows[i * inner + j];
                    let y = [r.wilson95[0], r.rate, r.wilson95[1]].map(|x| 100.0 * x);
                    (ax.at[i], y)
                })
                .collect();
            let label = if rest.is_empty() {
                "success rate, Wilson 95%".to_string()
            } else {
                format!("{}={}", rest.join(","), rows[j].values[1..].join(","))
            };
            Series { label, points }
        })
        .collect()
}

/// Success rate with Wilson bars against the first field; a line per value of the second.
fn rate_figure(def: &SweepDef, rows: &[SweepRow]) -> Result<Figure> {
    let ax = x_axis(def);
    let series = rate_series(def, rows, &ax);
    let legend: Vec<(Mark, String)> = series
        .iter()
        .enumerate()
        .map(|(j, s)| (Mark::ErrBar(run_color(j).mix(1.0)), s.label.clone()))
        .collect();
    let (lo, hi) = span(&ax.at);
    let field = def.vary[0].field.clone();
    let svg = svg_plot("sweep-rate", (620, 380), &legend, 2, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Success rate vs {field}"), ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(lo..hi, 0.0f64..105.0)?;
        let fmt = |v: &f64| x_label(&ax, *v);
        chart
            .configure_mesh()
            .x_desc(field.as_str())
            .y_desc("success rate (%)")
            .x_labels(if ax.labels.is_some() {
                ax.at.len() * 2 + 1
            } else {
                10
            })
            .x_label_formatter(&fmt)
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        for (j, s) in series.iter().enumerate() {
            draw_rate_series(&mut chart, &s.points, run_color(j))?;
        }
        Ok(())
    })?;
    Ok(Figure {
        id: "sweep-rate".into(),
        svg,
        caption: format!(
            "Success rate per value with its Wilson 95% interval ({} trials per value).",
            rows[0].trials
        ),
    })
}

fn draw_rate_series(
    chart: &mut crate::analysis::report::plots::Chart2d<'_, '_>,
    pts: &[RatePoint],
    col: RGBColor,
) -> PlotResult {
    chart.draw_series(
        pts.iter()
            .map(|&(x, [l, m, u])| ErrorBar::new_vertical(x, l, m, u, col.stroke_width(2), 8)),
    )?;
    chart.draw_series(LineSeries::new(
        pts.iter().map(|&(x, [_, m, _])| (x, m)),
        col.mix(0.5).stroke_width(1),
    ))?;
    chart.draw_series(
        pts.iter()
            .map(|&(x, [_, m, _])| Circle::new((x, m), 4, col.filled())),
    )?;
    Ok(())
}

/// The axis range around `xs`, with a margin of 5% (or ±0.5 for a single value).
fn span(xs: &[f64]) -> (f64, f64) {
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

fn x_label(ax: &XAxis, v: f64) -> String {
    match &ax.labels {
        None => tick(v),
        Some(l) => {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < l.len() {
                l[i as usize].clone()
            } else {
                String::new()
            }
        }
    }
}

/// The outcome shares of every value, stacked, values along x in sweep order.
fn outcome_figure(def: &SweepDef, rows: &[SweepRow]) -> Result<Figure> {
    let legend: Vec<(Mark, String)> = Outcome::ALL
        .iter()
        .map(|&o| {
            (
                Mark::Box(outcome_color(o).mix(0.85)),
                o.as_str().to_string(),
            )
        })
        .collect();
    let labels: Vec<String> = rows.iter().map(|r| r.values.join(",")).collect();
    let n = rows.len() as f64;
    let width = (360 + 28 * rows.len()).min(1600) as u32;
    let names: Vec<&str> = def.vary.iter().map(|v| v.field.as_str()).collect();
    let x_desc = names.join(", ");
    let svg = svg_plot("sweep-outcomes", (width, 380), &legend, 4, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("Outcomes per value", ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.5..n - 0.5, 0.0f64..100.0)?;
        let ax = XAxis {
            at: vec![],
            labels: Some(labels.clone()),
        };
        let fmt = |v: &f64| x_label(&ax, *v);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc(x_desc.as_str())
            .y_desc("share of trials (%)")
            .x_labels(rows.len() * 2 + 1)
            .x_label_formatter(&fmt)
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        for (i, r) in rows.iter().enumerate() {
            let mut base = 0.0;
            for (k, &o) in Outcome::ALL.iter().enumerate() {
                let share = 100.0 * r.outcomes[k] as f64 / r.trials.max(1) as f64;
                let x = i as f64;
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.4, base), (x + 0.4, base + share)],
                    outcome_color(o).mix(0.85).filled(),
                )))?;
                base += share;
            }
        }
        Ok(())
    })?;
    Ok(Figure {
        id: "sweep-outcomes".into(),
        svg,
        caption: "Share of each value's trials per outcome, stacked (success at the bottom)."
            .into(),
    })
}

/// The colour of a success rate in the heat map: red (0) through yellow (½) to green (1).
fn heat_color(rate: f64) -> RGBColor {
    let lerp = |a: (u8, u8, u8), b: (u8, u8, u8), t: f64| {
        let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
        RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
    };
    let (red, yellow, green) = ((215, 48, 39), (255, 255, 191), (26, 152, 80));
    let t = rate.clamp(0.0, 1.0);
    if t < 0.5 {
        lerp(red, yellow, 2.0 * t)
    } else {
        lerp(yellow, green, 2.0 * t - 1.0)
    }
}

/// A two-field grid's success rates as coloured cells, each labelled with its rate.
fn heat_figure(def: &SweepDef, rows: &[SweepRow]) -> Result<Figure> {
    let (fx, fy) = (&def.vary[0], &def.vary[1]);
    let (nx, ny) = (fx.values.len(), fy.values.len());
    let size = (
        (200 + 70 * nx).min(1400) as u32,
        (140 + 40 * ny).min(1000) as u32,
    );
    let svg = svg_plot("sweep-heat", size, &[], 1, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("Success rate over the grid", ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..nx as f64 - 0.5, -0.5..ny as f64 - 0.5)?;
        let (ax, ay) = (
            XAxis {
                at: vec![],
                labels: Some(fx.values.clone()),
            },
            XAxis {
                at: vec![],
                labels: Some(fy.values.clone()),
            },
        );
        let (fmx, fmy) = (|v: &f64| x_label(&ax, *v), |v: &f64| x_label(&ay, *v));
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(fx.field.as_str())
            .y_desc(fy.field.as_str())
            .x_labels(nx * 2 + 1)
            .y_labels(ny * 2 + 1)
            .x_label_formatter(&fmx)
            .y_label_formatter(&fmy)
            .draw()?;
        for (k, r) in rows.iter().enumerate() {
            let (i, j) = ((k / ny) as f64, (k % ny) as f64);
            chart.draw_series(std::iter::once(Rectangle::new(
                [(i - 0.5, j - 0.5), (i + 0.5, j + 0.5)],
                heat_color(r.rate).filled(),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                pct(r.rate),
                (i - 0.3, j + 0.1),
                ("sans-serif", 12),
            )))?;
        }
        Ok(())
    })?;
    Ok(Figure {
        id: "sweep-heat".into(),
        svg,
        caption: format!(
            "Success rate of every point of the grid ({} across, {} up): red 0%, yellow 50%, green 100%.",
            esc(&fx.field),
            esc(&fy.field)
        ),
    })
}
