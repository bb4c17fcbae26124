//! 3-D clips (`replay --view`, `report --clips`) on real runs of the shipped scenes: a clip
//! of a successful trial opens in headless Chromium (WebGL through SwiftShader) without
//! console errors, and a screenshot at the end of the lift shows the cylinder higher than at
//! the start (a pixel test on its colour); a knocked trial's clip opens at the knock and
//! names the link; a no_candidate trial of a short cylinder names the link that hit the
//! table; a report's worst-trial links, and a sweep report's links to trials that changed
//! outcome, resolve to clips; bad `--view`/`--clips` exit 2. And the culprits of the other
//! outcomes: a missed trial names the pads and their distance, a dropped one the pad that
//! lost contact and when; the summary counts every failure and rejection by culprit.
//!
//! The trials were picked from `--trials 1000` of seed 1 (default scene) and `--trials 40`
//! (UR5e): trial 0 succeeds, 3 (height 0.090 m) has no candidate, 255 is knocked; each test
//! runs only its trial (`--shard K/1000`). A physics change may move them: then pick others.

mod common;
use common::browser::{self, Shot};
use common::*;

use std::path::{Path, PathBuf};

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("clips")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs only trial `k` of a 1000-trial run of `scene` (seed 1) into `out`.
fn run_trial(scene_path: &Path, mode: &str, k: u64, out: &Path) {
    run_trial_with(scene_path, mode, k, out, &[]);
}

/// [`run_trial`] with more arguments (`--set ...`).
fn run_trial_with(scene_path: &Path, mode: &str, k: u64, out: &Path, more: &[&str]) {
    let shard = format!("{k}/1000");
    let mut args = vec![
        "--scene",
        scene_path.to_str().unwrap(),
        "--mode",
        mode,
        "--trials",
        "1000",
        "--shard",
        &shard,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(more);
    let o = harness(&args);
    assert_eq!(o.status.code(), Some(0), "run: {}", stderr(&o));
}

/// The names of the links a clip draws red as the culprit.
fn blamed_links(data: &serde_json::Value) -> Vec<String> {
    data["culprit_links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            data["links"][i.as_u64().unwrap() as usize]["name"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect()
}

/// The one data row of a run of one trial, by column name.
fn only_row(run: &Path) -> std::collections::HashMap<String, String> {
    let text = std::fs::read_to_string(run.join("trials.csv")).unwrap();
    let mut rdr = ::csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let row = rdr.records().next().unwrap().unwrap();
    header
        .into_iter()
        .zip(row.iter().map(str::to_string))
        .collect()
}

/// `replay --view` of trial `k`; returns the clip's path and the replay's stdout.
fn view(run: &Path, k: u64) -> (PathBuf, String) {
    let clip = run.join(format!("clip-{k}.html"));
    let o = harness(&[
        "replay",
        "--run",
        run.to_str().unwrap(),
        "--trial",
        &k.to_string(),
        "--view",
        clip.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "replay --view: {}", stderr(&o));
    assert!(stdout(&o).contains("clip: "), "{}", stdout(&o));
    (clip, stdout(&o))
}

/// The clip's embedded data.
fn clip_data(clip: &Path) -> serde_json::Value {
    let html = std::fs::read_to_string(clip).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>\n<!-- grasp-harness clip -->"));
    let start = html.find("id=\"clip-data\">").unwrap() + "id=\"clip-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

/// The value of `data-NAME="..."` on the page's body in a dumped DOM.
fn body_attr<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let body = &dom[dom.find("<body")?..];
    let body = &body[..body.find('>')?];
    let key = format!("data-{name}=\"");
    let at = body.find(&key)? + key.len();
    Some(&body[at..at + body[at..].find('"')?])
}

/// Opens `clip#fragment` and returns its dumped DOM, checking it ran without a console
/// message or error.
fn dom_of(chromium: &Path, clip: &Path, fragment: &str) -> String {
    let run = browser::open(
        chromium,
        &format!("file://{}#{fragment}", clip.display()),
        &["--dump-dom".into(), "--window-size=1000,700".into()],
    );
    assert!(run.console().is_empty(), "console: {:?}", run.console());
    assert_eq!(
        body_attr(&run.stdout, "status"),
        Some("ready"),
        "{}",
        &run.stderr
    );
    assert_eq!(body_attr(&run.stdout, "errors"), Some("0"));
    run.stdout
}

/// A screenshot of `clip#fragment`.
fn shot_of(chromium: &Path, clip: &Path, fragment: &str) -> Shot {
    let name = if fragment.is_empty() {
        "open"
    } else {
        fragment
    };
    let png = clip.with_extension(format!("{}.png", name.replace(['=', '-'], "_")));
    let run = browser::open(
        chromium,
        &format!("file://{}#{fragment}", clip.display()),
        &[
            format!("--screenshot={}", png.display()),
            "--window-size=1000,700".into(),
        ],
    );
    assert!(run.console().is_empty(), "console: {:?}", run.console());
    browser::read_png(&png)
}

/// The cylinder's orange (0xff8c00, shaded): red high, green about half of it, blue low.
fn orange(r: u8, g: u8, b: u8) -> bool {
    let (r, g, b) = (r as f64, g as f64, b as f64);
    r > 120.0 && g > 0.35 * r && g < 0.75 * r && b < 0.3 * r
}

/// The image rows of the cylinder's top and bottom (the 2nd and 98th percentiles of its
/// pixels' rows: the fingers hide its middle once it is grasped), and how many pixels it has.
fn cylinder_rows(s: &Shot) -> (u32, u32, usize) {
    // The 3-D view only: the player bar (64 px) is below it.
    let view = s.height - 64;
    let px = s.matching(orange);
    let mut rows: Vec<u32> = px.iter().map(|p| p.1).filter(|&y| y < view).collect();
    rows.sort_unstable();
    let at = |q: f64| {
        rows.get(((rows.len() as f64 - 1.0) * q) as usize)
            .copied()
            .unwrap_or(0)
    };
    (at(0.02), at(0.98), rows.len())
}

/// A successful trial's clip: no console message, and the cylinder drawn higher at the end
/// of the lift than at the start. Returns the clip (None when Chromium is absent).
fn success_clip_lifts(scene_path: &Path, name: &str) -> Option<(PathBuf, PathBuf)> {
    let chromium = browser::chromium()?;
    let run = scratch(name).join("run");
    run_trial(scene_path, "dynamic", 0, &run);
    let (clip, _) = view(&run, 0);
    let data = clip_data(&clip);
    assert_eq!(data["outcome"], "success", "trial 0 of {name} succeeds");
    let size = std::fs::metadata(&clip).unwrap().len();
    assert!(size < 5_000_000, "clip of {size} bytes");
    let dom = dom_of(&chromium, &clip, "at=lift-end");
    let lift = data["phases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "lift");
    assert_eq!(
        body_attr(&dom, "frame").map(str::to_string),
        Some(lift.unwrap()["last"].to_string())
    );
    let start = cylinder_rows(&shot_of(&chromium, &clip, "at=pregrasp-start"));
    let end = cylinder_rows(&shot_of(&chromium, &clip, "at=lift-end"));
    assert!(
        start.2 > 300 && end.2 > 300,
        "cylinder pixels {start:?}, {end:?}"
    );
    eprintln!("{name}: cylinder rows (top, bottom, pixels) {start:?} at the start, {end:?} at the end of the lift");
    // 0.1 m of lift is about 50 px in this view.
    assert!(
        end.0 + 25 < start.0 && end.1 + 25 < start.1,
        "the lifted cylinder is drawn higher: rows (top, bottom, pixels) {end:?} at the end of the lift, {start:?} at the start"
    );
    Some((chromium, clip))
}

#[test]
fn default_success_clip_opens_and_shows_the_lift() {
    if let Some((_, clip)) = success_clip_lifts(&scene("default.toml"), "default-success") {
        let data = clip_data(&clip);
        assert_eq!(
            data["visual_note"], "no visual meshes that load",
            "the Panda has none"
        );
    }
}

#[test]
fn ur5e_success_clip_opens_and_shows_the_lift() {
    if shared().is_none() {
        return;
    }
    let Some((chromium, clip)) = success_clip_lifts(&scene("ur5e-2f85.toml"), "ur5e-success")
    else {
        return;
    };
    // The vendor's visual meshes load, thinned, and can be shown instead.
    let data = clip_data(&clip);
    let visual = data["links"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| !l["visual"].as_array().unwrap().is_empty());
    assert!(visual.count() >= 6, "{}", data["visual_note"]);
    dom_of(&chromium, &clip, "at=lift-end&visual=1");
}

#[test]
fn knocked_clip_opens_at_the_knock_and_names_the_link() {
    let run = scratch("knocked").join("run");
    run_trial(&scene("default.toml"), "dynamic", 255, &run);
    let rows = std::fs::read_to_string(run.join("trials.csv")).unwrap();
    let (_, text) = view(&run, 255);
    let data = clip_data(&run.join("clip-255.html"));
    assert_eq!(data["outcome"], "knocked");
    let culprit = data["culprit"].as_str().unwrap();
    assert!(
        culprit.starts_with("touch: panda_") && culprit.contains(" s (approach)"),
        "{culprit}"
    );
    assert!(rows.contains(culprit), "the CSV row names it too");
    assert!(text.contains(&format!("culprit: {culprit}")), "{text}");
    let link = culprit.split_whitespace().nth(1).unwrap();
    let blamed: Vec<&str> = data["culprit_links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            data["links"][i.as_u64().unwrap() as usize]["name"]
                .as_str()
                .unwrap()
        })
        .collect();
    assert_eq!(blamed, vec![link]);
    // The last frame is the knock, and the clip opens there.
    let frames = data["frames"]["step"].as_array().unwrap().len();
    assert_eq!(data["decided_frame"], frames - 1);
    let Some(chromium) = browser::chromium() else {
        return;
    };
    let dom = dom_of(&chromium, &run.join("clip-255.html"), "");
    assert_eq!(
        body_attr(&dom, "frame"),
        Some((frames - 1).to_string().as_str())
    );
    assert!(dom.contains(culprit), "the page names the culprit");
    // A click on the rejected primary candidate's row shows the arm where it failed.
    assert_eq!(data["candidates"][0]["status"], "rejected");
    let dom = dom_of(&chromium, &run.join("clip-255.html"), "click=0");
    assert_eq!(body_attr(&dom, "candidate"), Some("0"));
    assert!(
        dom.contains("class=\"cand rejected sel\" data-index=\"0\""),
        "row 0 selected"
    );
}

#[test]
fn no_candidate_clip_of_a_short_cylinder_names_the_link_on_the_table() {
    let run = scratch("no-candidate").join("run");
    run_trial(&scene("default.toml"), "kinematic", 3, &run);
    let (clip, text) = view(&run, 3);
    let data = clip_data(&clip);
    assert_eq!(data["outcome"], "no_candidate");
    let culprit = data["culprit"].as_str().unwrap();
    assert!(culprit.starts_with("table: panda_link"), "{culprit}");
    assert!(
        text.contains("rejected at the pre-grasp pose: table: panda_link"),
        "{text}"
    );
    let cands = data["candidates"].as_array().unwrap();
    assert_eq!(cands.len(), 17);
    assert!(cands
        .iter()
        .all(|c| c["status"] == "rejected" && !c["links"].as_array().unwrap().is_empty()));
    let Some(chromium) = browser::chromium() else {
        return;
    };
    // It opens at the first candidate the culprit names, with that link drawn red.
    let first = cands.iter().find(|c| c["text"] == culprit).unwrap();
    let dom = dom_of(&chromium, &clip, "");
    assert_eq!(
        body_attr(&dom, "candidate"),
        Some(first["index"].to_string().as_str())
    );
    assert!(dom.contains(culprit));
    // The culprit's red (0xd0302a, shaded); rejected candidates are marked magenta.
    let red = shot_of(&chromium, &clip, "").matching(|r, g, b| r > 150 && g < 90 && b < 90);
    assert!(
        red.len() > 200,
        "the culprit link is drawn red: {} px",
        red.len()
    );
}

#[test]
fn report_links_resolve_to_clips() {
    let d = scratch("report");
    let run = d.join("run");
    let o = harness(&[
        "--scene",
        scene("default.toml").to_str().unwrap(),
        "--mode",
        "kinematic",
        "--trials",
        "40",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
        "--report",
        "--clips",
        "3",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let html = std::fs::read_to_string(run.join("report.html")).unwrap();
    let links: Vec<&str> = html
        .split("<a class=\"clip\" href=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    assert_eq!(links.len(), 3, "three clips linked");
    assert!(html.contains("<h2>Culprits</h2>") && html.contains("<td>table: panda_link"));
    for l in &links {
        let data = clip_data(&run.join(l));
        let trial = data["trial"].as_u64().unwrap();
        assert_eq!(*l, format!("clips/trial-{trial}.html"));
        assert_eq!(data["outcome"], "no_candidate", "failures come first");
    }
    // The same with `report --clips`, into another folder.
    let out = d.join("elsewhere").join("page.html");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let o = harness(&[
        "report",
        run.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--clips",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for l in links.iter().take(2) {
        assert!(d.join("elsewhere").join(l).is_file(), "{l}");
    }
}

#[test]
fn bad_view_and_clips_arguments_exit_2_and_keep_the_files() {
    let run = scratch("bad").join("run");
    run_trial(&scene("default.toml"), "kinematic", 3, &run);
    let csv = std::fs::read(run.join("trials.csv")).unwrap();
    let arg = |p: &Path| p.to_str().unwrap().to_string();
    let replay = |view: &Path| {
        harness(&[
            "replay",
            "--run",
            &arg(&run),
            "--trial",
            "3",
            "--view",
            &arg(view),
        ])
    };
    assert_bad_input(
        &replay(&run.join("trials.csv")),
        &["--view", "trials.csv", "refusing"],
    );
    assert_eq!(std::fs::read(run.join("trials.csv")).unwrap(), csv);
    let other = run.join("notes.html");
    std::fs::write(&other, "my notes").unwrap();
    assert_bad_input(&replay(&other), &["--view", "notes.html", "not a clip"]);
    assert_eq!(std::fs::read_to_string(&other).unwrap(), "my notes");
    // A clip may be replaced by a clip.
    let (clip, _) = view(&run, 3);
    assert_eq!(replay(&clip).status.code(), Some(0));
    let o = harness(&["report", &arg(&run), "--clips", "21"]);
    assert_bad_input(&o, &["--clips", "at most 20"]);
    let o = harness(&[
        "--trials",
        "3",
        "--mode",
        "kinematic",
        "--out",
        &arg(&run.join("x")),
        "--report",
        "--clips",
        "99",
    ]);
    assert_bad_input(&o, &["--clips"]);
    assert!(!run.join("x").exists(), "checked before the run starts");
}

#[test]
fn sweep_report_links_clips_of_trials_that_changed_outcome() {
    let d = scratch("sweep");
    let out = d.join("sweep");
    let o = harness(&[
        "sweep",
        "--vary",
        "acceptance.margin=0.005,0.03",
        "--mode",
        "kinematic",
        "--trials",
        "30",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--report",
        "--clips",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<h2>Trials that changed outcome</h2>"));
    let links: Vec<&str> = html
        .split("<a class=\"clip\" href=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    assert_eq!(
        links.len(),
        4,
        "two changed trials, each at both values: {links:?}"
    );
    for l in &links {
        let data = clip_data(&out.join(l));
        let trial = data["trial"].as_u64().unwrap();
        let want = if l.starts_with("clips/value000") {
            "success"
        } else {
            "no_candidate"
        };
        assert!(l.ends_with(&format!("-trial-{trial}.html")), "{l}");
        assert_eq!(
            data["outcome"], want,
            "{l}: a 30 mm margin rejects what 5 mm accepts"
        );
    }
}

#[test]
fn a_missed_trial_names_the_pads_that_did_not_touch_and_their_distance() {
    // Fingers closing at 5 mm/s do not reach trial 0's cylinder within the close phase.
    let run = scratch("missed").join("run");
    let slow = ["--set", "physics.finger_speed=0.005"];
    run_trial_with(&scene("default.toml"), "dynamic", 0, &run, &slow);
    let row = only_row(&run);
    assert_eq!(row["outcome"], "missed");
    let culprit = &row["culprit"];
    // `miss: both 6.2 mm, 6.2 mm`: both pads, each with its distance after the close.
    assert!(culprit.starts_with("miss: both "), "{culprit}");
    let mm: Vec<f64> = culprit["miss: both ".len()..]
        .split(", ")
        .map(|d| d.strip_suffix(" mm").unwrap().parse().unwrap())
        .collect();
    assert!(
        mm.len() == 2 && mm.iter().all(|&d| d > 1.0),
        "{culprit}: farther than contact"
    );
    let (clip, text) = view(&run, 0);
    assert!(text.contains(&format!("culprit: {culprit}")), "{text}");
    let data = clip_data(&clip);
    assert_eq!(
        blamed_links(&data),
        ["panda_leftfinger", "panda_rightfinger"]
    );
    // Decided at the end of the close, where culprit_step points.
    let decided = data["frames"]["step"][data["decided_frame"].as_u64().unwrap() as usize].clone();
    assert_eq!(decided.to_string(), row["culprit_step"]);
}

#[test]
fn a_dropped_trial_says_which_pad_lost_contact_and_when() {
    // The scene's [fault] makes trial 0 frictionless: the grasp slips out during the lift.
    let d = scratch("dropped");
    let text = std::fs::read_to_string(scene("default.toml")).unwrap();
    let urdf = scene("panda.urdf");
    let faulty = text.replace(
        "urdf = \"panda.urdf\"",
        &format!("urdf = {:?}", urdf.to_str().unwrap()),
    ) + "\n[fault]\nfrictionless_trials = [0, 1]\n";
    let scene_path = d.join("fault.toml");
    std::fs::write(&scene_path, faulty).unwrap();
    let run = d.join("run");
    run_trial(&scene_path, "dynamic", 0, &run);
    let row = only_row(&run);
    assert_eq!(row["outcome"], "dropped");
    let culprit = &row["culprit"];
    // `lost: panda_leftfinger after 3.675 s (lift)`: the pad, when, in which phase.
    let rest = culprit
        .strip_prefix("lost: panda_")
        .unwrap_or_else(|| panic!("{culprit}"));
    let (pad, when) = rest.split_once(" after ").unwrap();
    assert!(pad == "leftfinger" || pad == "rightfinger", "{culprit}");
    let (secs, phase) = when.split_once(" s (").unwrap();
    assert!(phase == "lift)" || phase == "hold)", "{culprit}");
    let (clip, _) = view(&run, 0);
    let data = clip_data(&clip);
    assert_eq!(blamed_links(&data), [format!("panda_{pad}")]);
    // The time is the culprit step's.
    let step: f64 = row["culprit_step"].parse().unwrap();
    let dt = data["dt"].as_f64().unwrap();
    assert!(
        (secs.parse::<f64>().unwrap() - step * dt).abs() < 1e-3,
        "{culprit} at step {step}"
    );
}

#[test]
fn the_summary_counts_every_failure_and_every_rejection_by_culprit() {
    let run = scratch("summary").join("run");
    let o = harness(&[
        "--scene",
        scene("default.toml").to_str().unwrap(),
        "--mode",
        "kinematic",
        "--trials",
        "200",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("failed trials by culprit: table: panda_link6 "),
        "{}",
        stdout(&o)
    );
    assert!(stdout(&o).contains("rejections by culprit: "));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let sum = |v: &serde_json::Value| {
        v.as_object()
            .unwrap()
            .values()
            .map(|n| n.as_u64().unwrap())
            .sum::<u64>()
    };
    let failed = s["trials"].as_u64().unwrap() - s["successes"].as_u64().unwrap();
    assert_eq!(sum(&s["culprits"]), failed, "every failure has a culprit");
    assert_eq!(
        sum(&s["rejection_culprits"]),
        sum(&s["rejections"]),
        "every rejection has one"
    );
    // Each key names a link, a pair of links or IK's residual.
    for k in s["rejection_culprits"].as_object().unwrap().keys() {
        let ok = [
            "table: panda_",
            "cylinder: panda_",
            "self: panda_",
            "ik: residual",
            "limits: panda_joint",
        ]
        .iter()
        .any(|p| k.starts_with(p));
        assert!(ok, "{k}");
    }
    // Every table culprit of this scene is a cylinder shorter than 0.10 m.
    let text = std::fs::read_to_string(run.join("trials.csv")).unwrap();
    let mut rdr = ::csv::Reader::from_reader(text.as_bytes());
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (height, culprit) = (col("height"), col("culprit"));
    let mut on_table = 0;
    for r in rdr.records().map(Result::unwrap) {
        if r[culprit].starts_with("table: ") {
            on_table += 1;
            assert!(r[height].parse::<f64>().unwrap() < 0.10, "{:?}", r);
        }
    }
    assert!(on_table > 10, "{on_table} trials on the table");
}
