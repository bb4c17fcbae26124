//! `grasp-harness report`: the real binary on small real runs (kinematic 300 trials,
//! dynamic 20 trials); the page is checked for well-formedness, one `<svg>` per plot, and
//! bins that carry the same counts as an independent count of trials.csv. Bad inputs exit 2
//! with one line. With /usr/bin/chromium the page is rendered headless and must not be blank.

mod common;
use common::*;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The two runs every test reads, made once per test binary.
struct Runs {
    kinematic: PathBuf,
    dynamic: PathBuf,
    root: PathBuf,
}

fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("html_report");
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        let sc = scene("default.toml");
        let make = |name: &str, mode: &str, trials: &str| {
            let out = root.join(name);
            let o = harness(&[
                "--scene",
                sc.to_str().unwrap(),
                "--mode",
                mode,
                "--trials",
                trials,
                "--seed",
                "3",
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ]);
            assert_eq!(o.status.code(), Some(0), "{mode} run: {}", stderr(&o));
            out
        };
        Runs {
            kinematic: make("kin", "kinematic", "300"),
            dynamic: make("dyn", "dynamic", "20"),
            root,
        }
    })
}

/// A fresh folder for one test's own files.
fn scratch(name: &str) -> PathBuf {
    let d = runs().root.join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Copies a run folder's run.json, summary.json, trials.csv and progress.json (the digest
/// `report` verifies the rows against).
fn copy_run(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for f in ["run.json", "summary.json", "trials.csv", "progress.json"] {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
}

/// Runs `report` and returns the written page and its embedded data.
fn report(args: &[&str], expect_file: &Path) -> (String, serde_json::Value) {
    let mut all = vec!["report"];
    all.extend_from_slice(args);
    let o = harness(&all);
    assert_eq!(o.status.code(), Some(0), "report failed: {}", stderr(&o));
    assert!(
        stdout(&o).contains(expect_file.to_str().unwrap()),
        "report should print the path it wrote: {}",
        stdout(&o)
    );
    let html = std::fs::read_to_string(expect_file).expect("report file written");
    let data = bins_json(&html);
    (html, data)
}

/// The `<script type="application/json" id="bins">` block.
fn bins_json(html: &str) -> serde_json::Value {
    let open = "<script type=\"application/json\" id=\"bins\">";
    let start = html.find(open).expect("bins JSON block") + open.len();
    let end = start + html[start..].find("</script>").expect("end of JSON block");
    serde_json::from_str(&html[start..end]).expect("bins JSON parses")
}

/// A small XML well-formedness scan: every tag closed in order, `<script>`/`<style>` taken
/// as raw text, comments, the doctype and self-closing tags allowed, quotes respected,
/// and no stray `<` or `&` outside tags and entities.
fn assert_well_formed(html: &str) {
    let b = html.as_bytes();
    let mut stack: Vec<String> = Vec::new();
    let mut i = 0;
    let line = |pos: usize| html[..pos].matches('\n').count() + 1;
    while i < b.len() {
        match b[i] {
            b'<' => {
                if html[i..].starts_with("<!--") {
                    i += html[i..].find("-->").expect("closed comment") + 3;
                    continue;
                }
                if html[i..].starts_with("<!") || html[i..].starts_with("<?") {
                    i += html[i..].find('>').expect("closed declaration") + 1;
                    continue;
                }
                // Find the tag's end, respecting quoted attribute values.
                let mut j = i + 1;
                let mut quote: Option<u8> = None;
                while j < b.len() {
                    match (quote, b[j]) {
                        (None, b'"') | (None, b'\'') => quote = Some(b[j]),
                        (Some(q), c) if c == q => quote = None,
                        (None, b'>') => break,
                        (None, b'<') => panic!("`<` inside a tag at line {}", line(j)),
                        _ => {}
                    }
                    j += 1;
                }
                assert!(j < b.len(), "unclosed tag at line {}", line(i));
                let inner = &html[i + 1..j];
                if let Some(name) = inner.strip_prefix('/') {
                    let name = name.trim().to_ascii_lowercase();
                    let top = stack.pop().unwrap_or_else(|| {
                        panic!("closing </{name}> with nothing open at line {}", line(i))
                    });
                    assert_eq!(top, name, "mismatched closing tag at line {}", line(i));
                    i = j + 1;
                } else {
                    let name: String = inner
                        .chars()
                        .take_while(|c| !c.is_whitespace() && *c != '/')
                        .collect::<String>()
                        .to_ascii_lowercase();
                    assert!(!name.is_empty(), "empty tag at line {}", line(i));
                    i = j + 1;
                    if inner.ends_with('/') {
                        continue;
                    }
                    if name == "script" || name == "style" {
                        let close = format!("</{name}>");
                        i += html[i..].find(&close).expect("closed script/style") + close.len();
                        continue;
                    }
                    stack.push(name);
                }
            }
            b'&' => {
                let semi = html[i..].find(';').expect("entity ends with ;");
                let ent = &html[i + 1..i + semi];
                assert!(
                    !ent.is_empty()
                        && ent.len() <= 10
                        && ent.chars().all(|c| c.is_ascii_alphanumeric() || c == '#'),
                    "bare `&` at line {}",
                    line(i)
                );
                i += semi + 1;
            }
            _ => i += 1,
        }
    }
    assert!(stack.is_empty(), "unclosed elements: {stack:?}");
}

fn count(hay: &str, needle: &str) -> usize {
    hay.matches(needle).count()
}

/// Independent count of trials.csv: per outcome, and per bin of `param` over `edges`
/// (equal bins, the last one closed), totals and successes.
struct CsvCounts {
    rows: u64,
    outcomes: BTreeMap<String, u64>,
}

fn param_value(param: &str, col: &dyn Fn(&str) -> f64) -> f64 {
    match param {
        "radius" => col("radius"),
        "height" => col("height"),
        "mass" => col("mass"),
        "distance" => col("cyl_x").hypot(col("cyl_y")),
        "bearing" => col("cyl_y").atan2(col("cyl_x")).to_degrees(),
        "z" => col("cyl_z"),
        "yaw" => {
            let y = col("axis_y").atan2(col("axis_x")).to_degrees();
            if y < -90.0 {
                y + 360.0
            } else {
                y
            }
        }
        other => panic!("unknown parameter {other}"),
    }
}

fn bin_of(v: f64, lo: f64, hi: f64, n: usize) -> Option<usize> {
    let tol = 1e-9 * (hi - lo);
    if !v.is_finite() || v < lo - tol || v > hi + tol {
        return None;
    }
    Some((((v - lo) / (hi - lo) * n as f64).floor().max(0.0) as usize).min(n - 1))
}

/// Checks every run's bins and outcome counts in the page against trials.csv.
fn assert_bins_match_csv(data: &serde_json::Value) -> Vec<CsvCounts> {
    let mut all = Vec::new();
    for run in data["runs"].as_array().expect("runs") {
        let dir = PathBuf::from(run["dir"].as_str().unwrap());
        let mut rdr = csv::Reader::from_path(dir.join("trials.csv")).unwrap();
        let headers = rdr.headers().unwrap().clone();
        let idx = |name: &str| headers.iter().position(|h| h == name).unwrap();
        let bins = run["bins"].as_array().expect("bins");
        assert!(bins.len() >= 5, "radius, height, mass, distance, bearing");
        let mut n: Vec<Vec<u64>> = Vec::new();
        let mut k: Vec<Vec<u64>> = Vec::new();
        for b in bins {
            let nb = b["n"].as_array().unwrap().len();
            assert_eq!(b["edges"].as_array().unwrap().len(), nb + 1);
            n.push(vec![0; nb]);
            k.push(vec![0; nb]);
        }
        let mut counts = CsvCounts {
            rows: 0,
            outcomes: BTreeMap::new(),
        };
        for rec in rdr.records() {
            let rec = rec.unwrap();
            counts.rows += 1;
            let outcome = rec[idx("outcome")].to_string();
            let ok = outcome == "success";
            *counts.outcomes.entry(outcome).or_default() += 1;
            let col = |name: &str| -> f64 { rec[idx(name)].parse().unwrap() };
            for (p, b) in bins.iter().enumerate() {
                let e = b["edges"].as_array().unwrap();
                let lo = e[0].as_f64().unwrap();
                let hi = e[e.len() - 1].as_f64().unwrap();
                let v = param_value(b["param"].as_str().unwrap(), &col);
                if let Some(i) = bin_of(v, lo, hi, n[p].len()) {
                    n[p][i] += 1;
                    k[p][i] += ok as u64;
                }
            }
        }
        assert_eq!(run["trials"].as_u64(), Some(counts.rows));
        for (p, b) in bins.iter().enumerate() {
            let got_n: Vec<u64> = serde_json::from_value(b["n"].clone()).unwrap();
            let got_k: Vec<u64> = serde_json::from_value(b["k"].clone()).unwrap();
            assert_eq!(got_n, n[p], "trials per bin of {}", b["param"]);
            assert_eq!(got_k, k[p], "successes per bin of {}", b["param"]);
            assert_eq!(
                got_n.iter().sum::<u64>(),
                counts.rows,
                "every trial in a bin"
            );
        }
        for (o, c) in &counts.outcomes {
            assert_eq!(run["outcomes"][o].as_u64(), Some(*c), "outcome {o}");
        }
        all.push(counts);
    }
    all
}

/// The default scene's `[cylinder]` range of `key`.
fn scene_range(key: &str) -> (f64, f64) {
    let t: toml::Table = std::fs::read_to_string(scene("default.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let r = &t["cylinder"][key];
    (r["min"].as_float().unwrap(), r["max"].as_float().unwrap())
}

fn edges_of(run: &serde_json::Value, param: &str) -> Vec<f64> {
    let b = run["bins"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["param"] == param)
        .unwrap_or_else(|| panic!("no bins of {param}"));
    serde_json::from_value(b["edges"].clone()).unwrap()
}

#[test]
fn kinematic_report_is_well_formed_and_its_bins_match_the_csv() {
    let r = runs();
    let out = r.kinematic.join("report.html");
    let _ = std::fs::remove_file(&out);
    let (html, data) = report(&["--run", r.kinematic.to_str().unwrap()], &out);
    assert_well_formed(&html);
    let plots = data["plots"].as_array().unwrap().len();
    // map + 5 rate plots + outcomes + candidates + rejections.
    assert_eq!(plots, 9, "{:?}", data["plots"]);
    assert_eq!(count(&html, "<svg"), plots, "one <svg> per plot");
    assert_eq!(count(&html, "<figure class=\"plot\""), plots);
    for remote in ["src=\"http", "href=\"http", "url(http", "<script src"] {
        assert!(!html.contains(remote), "no network resources: {remote}");
    }
    let counts = assert_bins_match_csv(&data);
    assert_eq!(counts[0].rows, 300);
    // Edges from the scene's ranges.
    let run = &data["runs"][0];
    for (param, key) in [
        ("radius", "radius"),
        ("height", "height"),
        ("mass", "mass"),
        ("distance", "distance"),
        ("bearing", "bearing_deg"),
    ] {
        let e = edges_of(run, param);
        let (lo, hi) = scene_range(key);
        assert!(
            (e[0] - lo).abs() < 1e-12 && (e[e.len() - 1] - hi).abs() < 1e-12,
            "{param}: {e:?}"
        );
    }
    // Header: mode, seed, count, complete; every outcome in the legend/caption.
    assert!(html.contains("kinematic"));
    assert!(
        html.contains("<th>seed</th><td>3</td>"),
        "seed in the header"
    );
    assert!(html.contains("complete"));
    assert!(html.contains("Wilson 95% interval"));
    assert!(html.contains("grasp-harness replay --run"));
}

#[test]
fn dynamic_report_draws_the_measured_columns_with_thresholds() {
    let r = runs();
    let out = scratch("dyn-out").join("page.html");
    let (html, data) = report(
        &[
            "--run",
            r.dynamic.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &out,
    );
    assert_well_formed(&html);
    let plots: Vec<String> = serde_json::from_value(data["plots"].clone()).unwrap();
    assert_eq!(plots.len(), 13, "{plots:?}");
    assert_eq!(count(&html, "<svg"), plots.len());
    for m in [
        "reach_err",
        "cyl_shift_before_close",
        "cyl_tilt_before_close",
        "lift_dz",
    ] {
        assert!(plots.contains(&format!("measure-{m}")), "{m} histogram");
    }
    for t in [
        "reach_pos = 0.01 m",
        "knock_shift = 0.02 m",
        "knock_tilt_deg = 10 °",
        "lift_min = 0.08 m",
    ] {
        assert!(html.contains(t), "threshold {t} drawn");
    }
    assert_bins_match_csv(&data);
    // The worst-trials table lists failures before successes, each with its replay command.
    let rows: Vec<&str> = html
        .split("<code class=\"cmd\">grasp-harness replay --run ")
        .skip(1)
        .collect();
    assert_eq!(rows.len(), 20, "20 worst trials");
}

#[test]
fn two_runs_share_bins_side_by_side() {
    let r = runs();
    let out = scratch("two").join("ab.html");
    let (html, data) = report(
        &[
            "--run",
            r.kinematic.to_str().unwrap(),
            "--run",
            r.dynamic.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &out,
    );
    assert_well_formed(&html);
    let runs_json = data["runs"].as_array().unwrap();
    assert_eq!(runs_json.len(), 2);
    assert_eq!(runs_json[0]["trials"], 300);
    assert_eq!(runs_json[1]["trials"], 20);
    for p in ["radius", "height", "mass", "distance", "bearing"] {
        assert_eq!(
            edges_of(&runs_json[0], p),
            edges_of(&runs_json[1], p),
            "{p}"
        );
    }
    let plots = data["plots"].as_array().unwrap().len();
    // two maps + 5 overlaid rate plots + outcomes + candidates + rejections + 4 measured.
    assert_eq!(plots, 14);
    assert_eq!(count(&html, "<svg"), plots);
    assert_bins_match_csv(&data);
}

#[test]
fn bad_runs_exit_2_with_one_line() {
    let r = runs();
    let d = scratch("bad");
    let arg = |p: &Path| p.to_str().unwrap().to_string();

    // Missing folder.
    let missing = d.join("nowhere");
    let o = harness(&["report", "--run", &arg(&missing)]);
    assert_bad_input(&o, &["nowhere", "no such run folder"]);

    // Corrupt CSV: a number replaced by text in one row.
    let corrupt = d.join("corrupt");
    copy_run(&r.kinematic, &corrupt);
    let text = std::fs::read_to_string(corrupt.join("trials.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut fields: Vec<String> = lines[5].split(',').map(str::to_string).collect();
    fields[8] = "not-a-number".into();
    lines[5] = fields.join(",");
    std::fs::write(corrupt.join("trials.csv"), lines.join("\n") + "\n").unwrap();
    // The rows are verified against progress.json's digest first, as `--resume` does.
    let o = harness(&["report", "--run", &arg(&corrupt)]);
    assert_bad_input(&o, &["trials.csv", "progress.json"]);

    // Foreign CSV: another header.
    let foreign = d.join("foreign");
    copy_run(&r.kinematic, &foreign);
    std::fs::write(foreign.join("trials.csv"), "name,score\nalice,3\nbob,4\n").unwrap();
    let o = harness(&["report", "--run", &arg(&foreign)]);
    assert_bad_input(&o, &["trials.csv", "not a trials.csv of this harness"]);

    // Empty run: the header only.
    let empty = d.join("empty");
    copy_run(&r.kinematic, &empty);
    let header = text.lines().next().unwrap().to_string() + "\n";
    std::fs::write(empty.join("trials.csv"), header).unwrap();
    let o = harness(&["report", "--run", &arg(&empty)]);
    assert_bad_input(&o, &["trials.csv", "fewer bytes than"]);

    // A folder that is not a run.
    let o = harness(&["report", "--run", &arg(&d)]);
    assert_bad_input(&o, &["run.json"]);

    // A bad second run fails the whole report.
    let o = harness(&[
        "report",
        "--run",
        &arg(&r.kinematic),
        "--run",
        &arg(&missing),
    ]);
    assert_bad_input(&o, &["no such run folder"]);
}

#[test]
fn page_renders_in_headless_chromium() {
    let Some(chromium) = browser::chromium() else {
        return;
    };
    let r = runs();
    let d = scratch("render");
    let page = d.join("page.html");
    report(
        &[
            "--run",
            r.dynamic.to_str().unwrap(),
            "--out",
            page.to_str().unwrap(),
        ],
        &page,
    );
    let png_path = d.join("page.png");
    browser::open(
        &chromium,
        &format!("file://{}", page.display()),
        &[
            "--disable-gpu".to_string(),
            format!("--screenshot={}", png_path.display()),
            "--window-size=1200,3000".to_string(),
        ],
    );
    let shot = browser::read_png(&png_path);
    assert_eq!((shot.width, shot.height), (1200, 3000));
    let colours = shot.colours(11);
    assert!(colours > 10, "blank page: {colours} colours");
}

#[test]
fn run_with_report_writes_report_html_into_the_output_folder() {
    let d = scratch("run-report");
    let out = d.join("kin");
    let o = harness(&[
        "--scene",
        scene("default.toml").to_str().unwrap(),
        "--mode",
        "kinematic",
        "--trials",
        "50",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--report",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).expect("run --report writes report.html");
    assert!(html.contains("<svg"), "the page has plots");
    assert!(
        stdout(&o).contains(page.to_str().unwrap()),
        "{}",
        stdout(&o)
    );
    assert_eq!(bins_json(&html)["runs"][0]["trials"], 50);
}

#[test]
fn interrupted_run_with_report_reports_the_trials_written() {
    use std::time::{Duration, Instant};
    let d = scratch("run-report-int");
    let out = d.join("dyn");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_grasp-harness"))
        .args(["--scene", scene("default.toml").to_str().unwrap()])
        .args(["--mode", "dynamic", "--trials", "400", "--threads", "1"])
        .args(["--out", out.to_str().unwrap(), "--quiet", "--report"])
        .current_dir(repo())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::read_to_string(out.join("trials.csv")).map_or(0, |t| t.lines().count()) < 4 {
        assert!(child.try_wait().unwrap().is_none(), "finished too early");
        assert!(start.elapsed() < Duration::from_secs(120), "no rows");
        std::thread::sleep(Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    let html = std::fs::read_to_string(out.join("report.html")).expect("report.html written");
    assert!(html.contains("<svg") && html.contains("INTERRUPTED / incomplete"));
    let rows = std::fs::read_to_string(out.join("trials.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(bins_json(&html)["runs"][0]["trials"], rows as u64);
}
