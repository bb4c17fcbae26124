//! The three count plots, each a `plots::grouped_bars` chart: the outcome breakdown, the
//! accepted candidate of the sweep, and the reasons candidates were rejected.

use std::fmt::Write as _;

use plotters::style::{Color, RGBColor};

use crate::analysis::format::{count, esc, pct};
use crate::analysis::report::data::{Analysed, RunData};
use crate::analysis::report::plots::{
    grouped_bars, outcome_color, run_color, tick, Bar, Figure, GroupedBars, Mark,
};
use crate::error::Result;
use crate::outcome::Outcome;

/// A legend entry per run: its short name and trial count.
fn run_legend(a: &Analysed) -> Vec<(Mark, String)> {
    a.metas
        .iter()
        .zip(&a.data)
        .enumerate()
        .map(|(r, (m, d))| {
            (
                Mark::Box(run_color(r).mix(0.8)),
                format!("{} ({} trials)", m.short(), count(d.rows)),
            )
        })
        .collect()
}

/// Trials of outcome `o` in a run.
fn outcome_n(d: &RunData, o: Outcome) -> u64 {
    d.tally.outcomes.get(o.as_str()).copied().unwrap_or(0)
}

/// Percent of a run's trials.
fn share(n: u64, rows: u64) -> f64 {
    100.0 * n as f64 / rows as f64
}

/// One group of bars per run, made by `bars(run index, run data)`.
fn groups(a: &Analysed, bars: impl Fn(usize, &RunData) -> Vec<Bar>) -> Vec<Vec<Bar>> {
    a.data.iter().enumerate().map(|(r, d)| bars(r, d)).collect()
}

/// Share of trials per outcome, the count over each bar.
pub(crate) fn outcome_figure(a: &Analysed) -> Result<Figure> {
    let single = a.metas.len() == 1;
    let max_share = a
        .data
        .iter()
        .flat_map(|d| d.tally.outcomes.values().map(move |&n| share(n, d.rows)))
        .fold(0.0f64, f64::max);
    let legend = if single {
        outcome_legend(&a.data[0])
    } else {
        run_legend(a)
    };
    let groups = groups(a, |r, d| {
        let bars = Outcome::ALL.iter().enumerate().map(|(i, &o)| {
            let n = outcome_n(d, o);
            let color = if single {
                outcome_color(o)
            } else {
                run_color(r)
            };
            bar(i as f64, share(n, d.rows), color, Some(n))
        });
        bars.collect()
    });
    let categories: Vec<String> = Outcome::ALL.iter().map(|o| o.as_str().into()).collect();
    let svg = grouped_bars(&GroupedBars {
        id: "outcomes",
        size: (760, 380),
        title: "Outcomes",
        y_label_area: 50,
        categories: &categories,
        first: 0.0,
        x_labels: 14,
        x_desc: "outcome",
        y_desc: "share of trials (%)",
        y_max: (max_share * 1.15).max(1.0),
        y_tick: &|v| tick(*v),
        groups,
        label_offset: (0.1, max_share * 0.06),
        legend: &legend,
        legend_cols: if single { 3 } else { 2 },
    })?;
    let id = "outcomes".to_string();
    let caption = outcome_caption(a);
    Ok(Figure { id, svg, caption })
}

/// A single run's legend: every outcome with its count and share.
fn outcome_legend(d: &RunData) -> Vec<(Mark, String)> {
    let entry = |o: Outcome| {
        let n = outcome_n(d, o);
        let rate = pct(n as f64 / d.rows as f64);
        let text = format!("{}: {} ({rate})", o.as_str(), count(n));
        (Mark::Box(outcome_color(o).mix(0.8)), text)
    };
    Outcome::ALL.into_iter().map(entry).collect()
}

fn outcome_caption(a: &Analysed) -> String {
    let mut caption =
        String::from("Share of trials per outcome; the number over each bar is the count.");
    for (m, d) in a.metas.iter().zip(&a.data) {
        let parts: Vec<String> = Outcome::ALL
            .iter()
            .map(|&o| format!("{} {}", o.as_str(), count(outcome_n(d, o))))
            .collect();
        let _ = write!(caption, "<br/>{}: {}", esc(&m.short()), parts.join(", "));
    }
    caption
}

/// A bar at category position `at`.
fn bar(at: f64, value: f64, color: RGBColor, label: Option<u64>) -> Bar {
    Bar {
        at,
        value,
        color,
        label,
    }
}

/// The colour of a candidate by kind: none, primary, angle alternative, radius alternative.
fn kind_color(c: i32, angle_count: usize) -> RGBColor {
    if c < 0 {
        RGBColor(127, 127, 127)
    } else if c == 0 {
        RGBColor(31, 119, 180)
    } else if (c as usize) <= angle_count {
        RGBColor(255, 127, 14)
    } else {
        RGBColor(148, 103, 189)
    }
}

/// The kinds of candidate of the first run's sweep, for a single run's legend.
fn candidate_kinds(angle_count: usize, radii: usize) -> Vec<(Mark, String)> {
    let mark = |c: i32| Mark::Box(kind_color(c, angle_count).mix(0.8));
    vec![
        (mark(-1), "none: no candidate accepted".into()),
        (mark(0), "0: primary (θ_min, standoff)".into()),
        (mark(1), format!("1–{angle_count}: angles θ_min + k·step")),
        (
            mark(angle_count as i32 + 1),
            format!(
                "{}–{}: radii at θ_min",
                angle_count + 1,
                angle_count + radii
            ),
        ),
    ]
}

/// Trials per accepted candidate (none = no candidate accepted).
pub(crate) fn candidate_figure(a: &Analysed) -> Result<Figure> {
    let ncand = a
        .metas
        .iter()
        .map(|m| m.scene.candidates())
        .max()
        .unwrap_or(17);
    let max_n = a
        .data
        .iter()
        .flat_map(|d| d.tally.candidate_histogram.values().copied())
        .max()
        .unwrap_or(1)
        .max(1);
    let sweep = a.metas[0].scene.sweep();
    let angles = sweep.angle_count;
    let single = a.metas.len() == 1;
    let legend = if single {
        candidate_kinds(angles, sweep.radii.len())
    } else {
        run_legend(a)
    };
    let groups = groups(a, |r, d| {
        let bars = d.tally.candidate_histogram.iter().map(|(&c, &n)| {
            let color = if single {
                kind_color(c, angles)
            } else {
                run_color(r)
            };
            bar(c as f64, n as f64, color, None)
        });
        bars.collect()
    });
    let mut categories = vec!["none".to_string()];
    categories.extend((0..ncand).map(|i| i.to_string()));
    let svg = grouped_bars(&GroupedBars {
        id: "candidates",
        size: (620, 360),
        title: "Accepted candidate",
        y_label_area: 60,
        categories: &categories,
        first: -1.0,
        x_labels: 2 * (ncand + 1),
        x_desc: "candidate index (none = no candidate accepted)",
        y_desc: "trials",
        y_max: max_n as f64 * 1.15,
        y_tick: &|v| format!("{v:.0}"),
        groups,
        label_offset: (0.0, 0.0),
        legend: &legend,
        legend_cols: 2,
    })?;
    Ok(Figure {
        id: "candidates".to_string(),
        svg,
        caption: candidate_caption(a),
    })
}

fn candidate_caption(a: &Analysed) -> String {
    let mut cap = String::from("Trials per accepted candidate.");
    for (m, d) in a.metas.iter().zip(&a.data) {
        let parts: Vec<String> = d
            .tally
            .candidate_histogram
            .iter()
            .filter(|(_, n)| **n > 0)
            .map(|(c, n)| {
                if *c < 0 {
                    format!("none {}", count(*n))
                } else {
                    format!("{c}: {}", count(*n))
                }
            })
            .collect();
        let _ = write!(cap, "<br/>{}: {}", esc(&m.short()), parts.join(", "));
    }
    cap
}

/// The rejection reasons of all runs in check order: ik, limits, table, cylinder, self,
/// then anything else.
fn rejection_reasons(a: &Analysed) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for d in &a.data {
        for k in d.tally.rejections.keys() {
            if !v.contains(k) {
                v.push(k.clone());
            }
        }
    }
    let order = ["ik", "limits", "table", "cylinder", "self"];
    v.sort_by_key(|k| order.iter().position(|o| o == k).unwrap_or(order.len()));
    v
}

/// Candidates rejected per reason (sum of the reject_* columns).
pub(crate) fn rejection_figure(a: &Analysed) -> Result<Figure> {
    let reasons = rejection_reasons(a);
    let max_n = a
        .data
        .iter()
        .flat_map(|d| d.tally.rejections.values().copied())
        .max()
        .unwrap_or(1)
        .max(1);
    let legend: Vec<(Mark, String)> = a
        .metas
        .iter()
        .zip(&a.data)
        .enumerate()
        .map(|(r, (m, d))| {
            let text = format!(
                "{}: candidates rejected ({} trials)",
                m.short(),
                count(d.rows)
            );
            (Mark::Box(run_color(r).mix(0.8)), text)
        })
        .collect();
    let groups = groups(a, |r, d| {
        let bars = reasons.iter().enumerate().map(|(i, k)| {
            let n = d.tally.rejections.get(k).copied().unwrap_or(0);
            bar(i as f64, n as f64, run_color(r), Some(n))
        });
        bars.collect()
    });
    let svg = grouped_bars(&GroupedBars {
        id: "rejections",
        size: (520, 350),
        title: "Why candidates were rejected",
        y_label_area: 70,
        categories: &reasons,
        first: 0.0,
        x_labels: 2 * reasons.len().max(1) + 2,
        x_desc: "rejection reason (check order)",
        y_desc: "candidates rejected",
        y_max: max_n as f64 * 1.2,
        y_tick: &|v| format!("{v:.0}"),
        groups,
        label_offset: (0.05, max_n as f64 * 0.07),
        legend: &legend,
        legend_cols: 1,
    })?;
    Ok(Figure {
        id: "rejections".to_string(),
        svg,
        caption: rejection_caption(a),
    })
}

fn rejection_caption(a: &Analysed) -> String {
    let mut cap = String::from(
        "Sum of the reject_* columns: ik = IK did not converge, limits = converged only outside the joint limits, table / cylinder / self = clearance below the margin.",
    );
    for (m, d) in a.metas.iter().zip(&a.data) {
        let tried: u64 = d.tally.rejections.values().sum();
        let _ = write!(
            cap,
            "<br/>{}: {} rejections in {} trials ({:.2} per trial).",
            esc(&m.short()),
            count(tried),
            count(d.rows),
            tried as f64 / d.rows as f64
        );
    }
    cap
}
