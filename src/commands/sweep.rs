//! `sweep`: every value checked, then run, then `sweep.csv` and the terminal table.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::{clips_count, default_scene, run_options, SweepArgs};
use crate::console::{say, say_line};
use crate::error::{HarnessError, Result};
use crate::run::request::{run_name, RunRequest};
use crate::scene;
use crate::sweep::definition::SweepDef;
use crate::sweep::page::write_sweep_report;
use crate::sweep::runner::{run_sweep, SweepRun};
use crate::sweep::table::SweepRow;
use crate::sweep::values::parse_vary;

/// `sweep` as a command: the table on stdout and the files written.
pub fn sweep_command(s: &SweepArgs) -> Result<ExitCode> {
    let done = sweep(s)?;
    say(&sweep_text(&done.def, &done.rows));
    say_line(&format!("wrote {}", done.dir.join("sweep.csv").display()));
    if s.run.report {
        say_line(&format!("wrote {}", done.dir.join("report.html").display()));
    }
    Ok(ExitCode::SUCCESS)
}

/// A finished sweep: its definition, folder and table.
pub struct SweepDone {
    /// The definition.
    pub def: SweepDef,
    /// The sweep folder.
    pub dir: PathBuf,
    /// The rows of `sweep.csv`.
    pub rows: Vec<SweepRow>,
}

/// `sweep`: checks every value, runs them, writes `sweep.csv` (and with `--report` the page).
pub fn sweep(a: &SweepArgs) -> Result<SweepDone> {
    let vary = a
        .vary
        .iter()
        .map(|v| parse_vary(v))
        .collect::<Result<Vec<_>>>()?;
    let opts = run_options(&a.run)?;
    let scene_path = a.run.scene.clone().unwrap_or_else(default_scene);
    let base = RunRequest::new(scene::load(&scene_path, &a.run.set)?, opts.clone())?;
    let scene_file = scene_path.display().to_string();
    let mut def = SweepDef::new(scene_file, a.run.set.clone(), vary, &opts)?;
    def.reference = reference_index(&def, a.reference.as_deref())?;
    let dir = a.run.out.clone().unwrap_or_else(|| {
        let name = run_name(
            &base.scene().name,
            def.seed,
            def.trials,
            def.mode,
            def.shard,
        );
        PathBuf::from("results").join(format!("sweep-{name}"))
    });
    let sweep = SweepRun {
        def,
        scene: scene_path,
        dir: dir.clone(),
        run: opts,
    };
    check_points(a, &sweep)?;
    let rows = run_sweep(&sweep)?;
    if a.run.report {
        let clips = clips_count(a.run.clips)?;
        write_sweep_report(&dir, &dir.join("report.html"), clips)?;
    }
    Ok(SweepDone {
        def: sweep.def,
        dir,
        rows,
    })
}

/// Loads every value of every field alone, then every point, before any run starts; an
/// error names the `--vary` argument, the field and the value.
fn check_points(a: &SweepArgs, sweep: &SweepRun) -> Result<()> {
    let def = &sweep.def;
    for (arg, v) in a.vary.iter().zip(&def.vary) {
        for x in &v.values {
            let mut set = a.run.set.clone();
            set.push(v.set(x));
            scene::load(&sweep.scene, &set).map_err(|e| HarnessError::VaryValue {
                arg: arg.clone(),
                value: x.clone(),
                field: v.field.clone(),
                cause: Box::new(e),
            })?;
        }
    }
    for p in def.points() {
        sweep
            .point_request(&p)
            .map_err(|e| HarnessError::VaryPoint {
                args: a.vary.join(" "),
                point: def.label(&p),
                cause: Box::new(e),
            })?;
    }
    Ok(())
}

/// The index of the point `--reference` names (default 0): one value per field,
/// comma-separated, each equal as text or as a number to the point's value.
fn reference_index(def: &SweepDef, reference: Option<&str>) -> Result<usize> {
    let Some(r) = reference else { return Ok(0) };
    let parts: Vec<&str> = if def.vary.len() == 1 {
        vec![r.trim()]
    } else {
        r.split(',').map(str::trim).collect()
    };
    let same = |x: &str, y: &str| {
        x == y || matches!((x.parse::<f64>(), y.parse::<f64>()), (Ok(a), Ok(b)) if a == b)
    };
    let found = def.points().into_iter().find(|p| {
        p.values.len() == parts.len() && p.values.iter().zip(&parts).all(|(v, q)| same(v, q))
    });
    found.map(|p| p.index).ok_or_else(|| {
        let fields: Vec<&str> = def.vary.iter().map(|v| v.field.as_str()).collect();
        HarnessError::arg(
            "--reference",
            format!(
                "`{r}`: not a point of the sweep; give one value of each of {} (comma-separated), e.g. {}",
                fields.join(", "),
                def.points()[0].values.join(",")
            ),
        )
    })
}

/// The terminal table of a sweep: per value its field values, successes, rate with Wilson
/// interval, and the paired counts and McNemar p against the reference.
pub fn sweep_text(def: &SweepDef, rows: &[SweepRow]) -> String {
    use crate::analysis::format::{p_value, pct};
    let fields: Vec<&str> = def.vary.iter().map(|v| v.field.as_str()).collect();
    let mut s = format!(
        "sweep of {} | {} values x {} trials | seed {} | paired against value {}\n",
        fields.join(" x "),
        rows.len(),
        rows.first().map_or(0, |r| r.trials),
        def.seed,
        def.reference
    );
    for r in rows {
        s.push_str(&format!(
            "{:>4}  {:<24} {:>6}/{:<6} {:>6} ({}-{})  s->f {:>5}  f->s {:>5}  p {}\n",
            r.value,
            r.values.join(","),
            r.successes,
            r.trials,
            pct(r.rate),
            pct(r.wilson95[0]),
            pct(r.wilson95[1]),
            r.success_to_failure,
            r.failure_to_success,
            p_value(r.mcnemar_p)
        ));
    }
    s
}
