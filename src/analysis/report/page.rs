//! The HTML page: the runs' header table, the plot sections, the worst trials and the
//! embedded JSON of what the page shows; also the entry points that build and write it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::analysis::format::{count, esc, pct, sig};
use crate::analysis::report::bars::{candidate_figure, outcome_figure, rejection_figure};
use crate::analysis::report::data::{Analysed, ReportInfo, MEASURES, RATE_BINS};
use crate::analysis::report::map::map_figure;
use crate::analysis::report::measures::measure_figure;
use crate::analysis::report::plots::{outcome_color, Figure};
use crate::analysis::report::rates::rate_figure;
use crate::analysis::report::run_folder::RunMeta;
use crate::analysis::stats::{wilson, Z95};
use crate::error::{HarnessError, Result};
use crate::run::files::write_text_atomic;
use crate::run::summary::{by_frequency, VERSION};

/// The default output file: `report.html` in the first run's folder.
pub fn default_output(runs: &[PathBuf]) -> Option<PathBuf> {
    runs.first().map(|d| d.join("report.html"))
}

/// Builds the report of `runs` (one or more run folders) and writes it to `out`
/// (atomically: a temporary file beside it, then renamed). The returned info has `path` set.
pub fn write_report(runs: &[PathBuf], out: &Path) -> Result<ReportInfo> {
    let (html, info) = build_report(runs, 0)?;
    write_page(&html, info, out)
}

/// Writes a built report page to `out` atomically (a temporary file beside it, then
/// renamed); returns `info` with `path` set.
pub fn write_page(html: &str, mut info: ReportInfo, out: &Path) -> Result<ReportInfo> {
    write_text_atomic(out, html, "writing report")?;
    info.path = Some(out.to_path_buf());
    Ok(info)
}

/// Builds the report page of `runs` in memory: the HTML text and what it shows. The first
/// `clips` rows of each worst-trials table link a clip (each run's `clips` in the info says
/// which; `view::clips::write_report_clips` writes them).
///
/// Errors (one line each): no run given, a missing folder, a folder without a readable
/// `run.json` or `trials.csv`, a CSV of another kind (header differs), a corrupt row,
/// rows of another seed, and a run without trials.
pub fn build_report(runs: &[PathBuf], clips: usize) -> Result<(String, ReportInfo)> {
    let a = Analysed::load(runs, clips)?;
    Page {
        a: &a,
        html: String::new(),
        plots: Vec::new(),
    }
    .render()
}

/// One cell of the runs table: run `r`'s value of a row, HTML.
type Cell = fn(&Analysed, usize) -> String;

/// The page being written.
struct Page<'a> {
    a: &'a Analysed,
    html: String,
    /// Ids of the plots written so far.
    plots: Vec<String>,
}

/// The page's style sheet (inline, so the page is self-contained; the sweep page too).
pub(crate) const CSS: &str = "
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,Helvetica,Arial,sans-serif;margin:1.5em auto;max-width:1700px;padding:0 1em;color:#222}
h1{font-size:1.6em;margin-bottom:.2em}h2{margin-top:1.6em;border-bottom:1px solid #ccc;padding-bottom:.2em}
table{border-collapse:collapse;font-size:.9em;margin:.5em 0}
td,th{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f3f3f3}
td.num{text-align:right;font-variant-numeric:tabular-nums}
code{font-size:.9em;background:#f6f6f6;padding:0 .2em}
code.cmd{white-space:nowrap}
.plots{display:flex;flex-wrap:wrap;gap:1em}
figure.plot{margin:0;border:1px solid #ddd;padding:.4em;background:#fff}
figure.plot svg{display:block;max-width:100%;height:auto}
figure.plot{max-width:100%;box-sizing:content-box}
figcaption{font-size:.85em;color:#444;max-width:780px;margin-top:.3em}
.note{color:#8a5a00}.bad{color:#b00020;font-weight:bold}.good{color:#1a7f37;font-weight:bold}
";

impl Page<'_> {
    fn render(mut self) -> Result<(String, ReportInfo)> {
        self.preamble();
        self.header();
        self.plot_sections()?;
        let mut h = std::mem::take(&mut self.html);
        self.culprit_tables(&mut h);
        self.worst_tables(&mut h);
        let info = ReportInfo {
            path: None,
            runs: self.a.run_infos(),
            plots: self.plots,
        };
        let json = serde_json::to_string(&info)
            .map_err(|e| HarnessError::internal("report data", e))?
            .replace('<', "\\u003c")
            .replace('>', "\\u003e")
            .replace('&', "\\u0026");
        let _ = write!(
            h,
            "<script type=\"application/json\" id=\"bins\">{json}</script>\n</body>\n</html>\n"
        );
        Ok((h, info))
    }

    /// Doctype, head with the CSS, title and the line saying what made the page.
    fn preamble(&mut self) {
        let metas = &self.a.metas;
        let title = if metas.len() == 1 {
            format!(
                "grasp-harness report: {} ({})",
                metas[0].settings.scene,
                metas[0].mode()
            )
        } else {
            format!("grasp-harness report: {} runs side by side", metas.len())
        };
        let _ = write!(
            self.html,
            "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>\n<p>Made by grasp-harness {} from <code>trials.csv</code>, <code>run.json</code> and <code>summary.json</code>. Self-contained: no network access, no JavaScript; the plots are inline SVG.</p>\n",
            esc(&title),
            esc(&title),
            esc(VERSION)
        );
    }

    /// One section: its title, an optional intro paragraph and its figures.
    fn section(&mut self, title: &str, intro: &str, figs: Vec<Figure>) {
        let h = &mut self.html;
        let _ = writeln!(h, "<h2>{}</h2>", esc(title));
        if !intro.is_empty() {
            let _ = writeln!(h, "<p>{intro}</p>");
        }
        h.push_str("<div class=\"plots\">\n");
        for Figure { id, svg, caption } in figs {
            let width = svg_width(&svg);
            let _ = write!(
                h,
                "<figure class=\"plot\" id=\"plot-{id}\" style=\"width:{width}px\">\n{svg}\n<figcaption>{caption}</figcaption>\n</figure>\n"
            );
            self.plots.push(id);
        }
        h.push_str("</div>\n");
    }

    /// Maps, rates, outcomes, the candidate sweep and (dynamic runs) the measured columns.
    fn plot_sections(&mut self) -> Result<()> {
        let a = self.a;
        let figs = (0..a.metas.len())
            .map(|r| map_figure(&a.metas[r], &a.data[r]))
            .collect::<Result<Vec<_>>>()?;
        self.section(
            "Outcome map",
            "Top view of the table: the robot base at the origin, the placement region (ρ, φ) of the scene, and each trial's cylinder centroid coloured by outcome (failures drawn over successes). Lying and free-axis cylinders show their axis as projected on the table.",
            figs,
        );
        let figs = (0..a.params.len())
            .map(|pi| rate_figure(a, pi))
            .collect::<Result<Vec<_>>>()?;
        let shared = if a.metas.len() > 1 {
            ", shared by all runs"
        } else {
            ""
        };
        self.section(
            "Success rate against each sampled parameter",
            &format!(
                "{RATE_BINS} equal bins over the scene's range of each parameter{shared}; points are the success rate per bin with its Wilson 95% interval (left axis), bars the trials per bin (right axis)."
            ),
            figs,
        );
        self.section("Outcome breakdown", "", vec![outcome_figure(a)?]);
        self.section(
            "Candidate sweep",
            "Which of the sweep's candidates was accepted (<i>none</i>: every candidate failed, outcome no_candidate), and why the candidates tried before it were rejected (sum of the reject_* columns over all trials).",
            vec![candidate_figure(a)?, rejection_figure(a)?],
        );
        if a.metas.iter().any(RunMeta::dynamic) {
            let figs = (0..MEASURES.len())
                .map(|mi| measure_figure(a, mi))
                .collect::<Result<Vec<_>>>()?;
            self.section(
                "Measured columns that decide dynamic outcomes",
                "Distributions over the trials that reached each phase, with the SPEC thresholds of the scene's <code>[outcome]</code> section drawn as red lines.",
                figs,
            );
        }
        Ok(())
    }

    /// The runs table: one column per run.
    fn header(&mut self) {
        let a = self.a;
        let h = &mut self.html;
        h.push_str("<h2>Runs</h2>\n<table>\n<tr><th></th>");
        for m in &a.metas {
            let _ = write!(h, "<th>{}</th>", esc(&m.title()));
        }
        h.push_str("</tr>\n");
        let rows: [(&str, Cell); 8] = [
            ("scene", scene_cell),
            ("mode", |a, r| esc(a.metas[r].mode())),
            ("seed", |a, r| a.metas[r].settings.seed.to_string()),
            ("trials", trials_cell),
            ("harness version", |a, r| {
                esc(&a.metas[r].settings.harness_version)
            }),
            ("--set overrides", overrides_cell),
            ("success rate", rate_cell),
            ("status", status_cell),
        ];
        for (name, cell) in rows {
            let _ = write!(h, "<tr><th>{}</th>", esc(name));
            for r in 0..a.metas.len() {
                let _ = write!(h, "<td>{}</td>", cell(a, r));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }

    /// What the failed trials and the rejected candidates ran into, by culprit (the first two
    /// words of the `culprit` column, and the `rejected_by` column summed), per run.
    fn culprit_tables(&self, h: &mut String) {
        h.push_str("<h2>Culprits</h2>\n<p>What the failures ran into: the failed trials by the first two words of their <code>culprit</code> column (the link that hit the table, the link that knocked the cylinder, the pad that missed, ...), and every rejected candidate of the sweep by its culprit (<code>rejected_by</code>), most frequent first (at most 15 of each).</p>\n<div class=\"plots\">\n");
        for (m, d) in self.a.metas.iter().zip(&self.a.data) {
            let runs = self.a.metas.len() > 1;
            for (title, counts) in [
                ("failed trials", &d.tally.culprits),
                ("rejected candidates", &d.tally.rejection_culprits),
            ] {
                let label = if runs {
                    format!("{}: ", m.title())
                } else {
                    String::new()
                };
                let _ = writeln!(
                    h,
                    "<table><tr><th colspan=\"3\">{}{title}</th></tr>",
                    esc(&label)
                );
                let total: u64 = counts.values().sum();
                let v = by_frequency(counts);
                for (k, n) in v.iter().take(15) {
                    let share = **n as f64 / total.max(1) as f64;
                    let _ = writeln!(
                        h,
                        "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
                        esc(k),
                        count(**n),
                        pct(share)
                    );
                }
                if v.is_empty() {
                    h.push_str("<tr><td colspan=\"3\">none</td></tr>\n");
                }
                h.push_str("</table>\n");
            }
        }
        h.push_str("</div>\n");
    }

    /// The worst trials of each run, each with its `replay` command.
    fn worst_tables(&self, h: &mut String) {
        h.push_str("<h2>Worst trials</h2>\n<p>Up to 20 trials per run, failures first (unstable, dropped, missed, knocked, unreached, no_candidate, then successes), the worst of each outcome first (least lifted, fewest contacts, largest shift, largest reach error). Each can be re-run with its <code>replay</code> command.</p>\n");
        for (m, d) in self.a.metas.iter().zip(&self.a.data) {
            if self.a.metas.len() > 1 {
                let _ = writeln!(h, "<h3>{}</h3>", esc(&m.title()));
            }
            h.push_str("<table>\n<tr><th>trial</th><th>outcome</th><th>culprit</th><th>x, y (m)</th><th>ρ (m)</th><th>φ (°)</th><th>radius (m)</th><th>height (m)</th><th>mass (kg)</th><th>candidate</th><th>tried</th><th>measured</th><th>replay</th></tr>\n");
            let dir = shell_quote(&m.dir.display().to_string());
            for (i, w) in d.worst.iter().enumerate() {
                let col = outcome_color(w.outcome);
                let clip = if i < self.a.clips {
                    format!(
                        " <a class=\"clip\" href=\"{}\">3-D clip</a>",
                        esc(&crate::analysis::report::data::clip_file(&m.label, w.trial))
                    )
                } else {
                    String::new()
                };
                let _ = writeln!(
                    h,
                    "<tr><td class=\"num\">{}</td><td><span style=\"color:rgb({},{},{})\">●</span> {}</td><td>{}</td><td class=\"num\" style=\"white-space:nowrap\">{}, {}</td><td class=\"num\">{}</td><td class=\"num\">{:.1}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td><td><code class=\"cmd\">grasp-harness replay --run {} --trial {}</code>{clip}</td></tr>",
                    w.trial,
                    col.0,
                    col.1,
                    col.2,
                    w.outcome.as_str(),
                    esc(&w.culprit),
                    sig(w.x),
                    sig(w.y),
                    sig(w.x.hypot(w.y)),
                    w.y.atan2(w.x).to_degrees(),
                    sig(w.radius),
                    sig(w.height),
                    sig(w.mass),
                    if w.candidate < 0 {
                        "none".to_string()
                    } else {
                        w.candidate.to_string()
                    },
                    w.tried,
                    esc(&w.detail),
                    esc(&dir),
                    w.trial
                );
            }
            h.push_str("</table>\n");
        }
    }
}

fn scene_cell(a: &Analysed, r: usize) -> String {
    let m = &a.metas[r];
    format!(
        "{} <small>(<code>{}</code>, placement {})</small>",
        esc(&m.settings.scene),
        esc(&m.settings.scene_file),
        esc(m.scene.placement_name())
    )
}

fn trials_cell(a: &Analysed, r: usize) -> String {
    let (m, d) = (&a.metas[r], &a.data[r]);
    let shard = m.settings.shard.map_or(String::new(), |s| {
        format!(" (shard {}/{})", s.index, s.count)
    });
    format!(
        "{} of {} requested{shard}",
        count(d.rows),
        count(m.expected)
    )
}

fn overrides_cell(a: &Analysed, r: usize) -> String {
    let o = &a.metas[r].settings.overrides;
    if o.is_empty() {
        "none".to_string()
    } else {
        o.iter()
            .map(|o| format!("<code>{}</code>", esc(o)))
            .collect::<Vec<_>>()
            .join("<br/>")
    }
}

fn rate_cell(a: &Analysed, r: usize) -> String {
    let d = &a.data[r];
    let k = d.tally.successes();
    let rate = |k: u64| {
        let w = wilson(k, d.rows, Z95);
        format!(
            "<b>{}</b> ({} / {}), Wilson 95% interval {} – {}",
            pct(k as f64 / d.rows as f64),
            count(k),
            count(d.rows),
            pct(w[0]),
            pct(w[1])
        )
    };
    let mut s = rate(k);
    if d.tally.robust_tested > 0 {
        s.push_str(&format!(
            "<br/>robust (held through every tug): {}; {} of {} tugged successes",
            rate(d.tally.robust_held),
            count(d.tally.robust_held),
            count(d.tally.robust_tested)
        ));
    }
    s
}

fn status_cell(a: &Analysed, r: usize) -> String {
    let (m, d) = (&a.metas[r], &a.data[r]);
    let mut s = if a.complete(r) {
        "<span class=\"good\">complete</span>".to_string()
    } else {
        format!(
            "<span class=\"bad\">INTERRUPTED / incomplete: {} of {} trials</span>",
            count(d.rows),
            count(m.expected)
        )
    };
    match &m.summary {
        None => s.push_str(" <span class=\"note\">(no summary.json)</span>"),
        Some(sm) if sm.trials != d.rows => {
            let _ = write!(
                s,
                " <span class=\"note\">(summary.json counts {} trials, trials.csv holds {})</span>",
                count(sm.trials),
                count(d.rows)
            );
        }
        _ => {}
    }
    if let Some(p) = &m.scene.problem {
        let _ = write!(s, " <span class=\"note\">{}</span>", esc(p));
    }
    s
}

/// The `width` attribute of an SVG's root element (pixels).
pub(crate) fn svg_width(svg: &str) -> u32 {
    svg.find("width=\"")
        .and_then(|i| {
            let rest = &svg[i + 7..];
            rest[..rest.find('"')?].parse().ok()
        })
        .unwrap_or(600)
}

/// Quotes a path for a POSIX shell when it needs it.
fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
