//! Wall time per physics step by phase, over the first N simulated trials of a scene (one
//! thread): `cargo run --release --example phase_cost -- SCENE N`.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use grasp_harness::run::record::Mode;
use grasp_harness::run::trial::TrialContext;
use grasp_harness::scene;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene_path = args.get(1).map_or("scenes/default.toml", |s| s.as_str());
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(40);
    let s = scene::load(Path::new(scene_path), &[]).expect("scene");
    let ctx = TrialContext::new(&s, Mode::Dynamic, 1).expect("context");
    let mut per: BTreeMap<&'static str, (u64, f64)> = BTreeMap::new();
    let mut total_trial = 0.0;
    let mut simulated = 0;
    let mut trial = 0;
    while simulated < n {
        let t0 = Instant::now();
        let mut last = Instant::now();
        let mut cb = |st: &grasp_harness::sim::simulate::StepSample| {
            let now = Instant::now();
            let e = per.entry(st.phase).or_insert((0, 0.0));
            e.0 += 1;
            e.1 += (now - last).as_secs_f64();
            last = Instant::now();
        };
        let d = ctx.run_detailed(trial, Some(&mut cb));
        if d.record.dynamic.sim_steps.is_some() {
            simulated += 1;
            total_trial += t0.elapsed().as_secs_f64();
        }
        trial += 1;
    }
    println!(
        "{simulated} simulated trials, {:.2} ms per trial",
        1e3 * total_trial / simulated as f64
    );
    for (p, (k, t)) in per {
        println!(
            "{p:>9}: {k:>6} steps, {:>6.1} us/step, {:>6.2} ms/trial",
            1e6 * t / k as f64,
            1e3 * t / simulated as f64
        );
    }
}
