//! What the regression gate can see, computed and simulated: the README's tables.
//! `cargo run --release --example gate_power [RUNS]` (default 10 000 simulated checks per
//! cell; a baseline of 80% successes, α = 0.01, as the default scene).
//!
//! 1. The smallest drop caught with 80% power (exact), paired McNemar against unpaired
//!    Fisher, for a change that only loses trials and one where 1% of trials also flip each
//!    way; and the sequential design's (simulated).
//! 2. The power against drops of 2, 5 and 10 points: exact and simulated, McNemar and
//!    Fisher, and the sequential design with its mean trial count.
//! 3. The false-alarm rate (no drop, only noise) by simulation.

use grasp_harness::analysis::gate::power::{Model, Test};
use grasp_harness::analysis::gate::sequential::Design;
use grasp_harness::analysis::gate::simulate::{sequential_minimal_drop, simulate};
use grasp_harness::analysis::gate::verdict::points;

const TRIALS: [u64; 4] = [100, 200, 500, 1000];
const ALPHA: f64 = 0.01;

fn model(n: u64, noise: f64) -> Model {
    Model::new(n * 4 / 5, n, noise, ALPHA)
}

fn mdd(m: &Model, t: Test) -> String {
    m.minimal_drop(t).map_or("-".into(), points)
}

fn main() {
    let runs: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    println!("baseline 80% successes, alpha = {ALPHA}, {runs} simulated checks per cell\n");
    println!("1. smallest drop (points) caught with 80% power");
    println!("| trials | McNemar | McNemar, 1% noise | Fisher | Fisher, 1% noise | sequential (sim.) | sequential, 1% noise (sim.) | unchanged build passes after |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for n in TRIALS {
        let (m0, m1) = (model(n, 0.0), model(n, 0.01));
        let seq = |m: &Model| sequential_minimal_drop(m, runs / 5, 3).map_or("-".into(), points);
        let d = Design::new(m0.successes, n, ALPHA);
        println!(
            "| {n} | {} | {} | {} | {} | {} | {} | {} trials |",
            mdd(&m0, Test::McNemar),
            mdd(&m1, Test::McNemar),
            mdd(&m0, Test::Fisher),
            mdd(&m1, Test::Fisher),
            seq(&m0),
            seq(&m1),
            d.trials_if_unchanged()
        );
    }
    for noise in [0.0, 0.01] {
        println!(
            "\n2. power against a drop of d points, noise {}% of trials flipping each way",
            noise * 100.0
        );
        println!("| trials | d | McNemar exact | McNemar sim. | Fisher exact | Fisher sim. | sequential sim. | sequential mean trials |");
        println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
        for n in TRIALS {
            let m = model(n, noise);
            for d in [0.02, 0.05, 0.10] {
                let r = simulate(&m, d, runs, 5);
                println!(
                    "| {n} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0} |",
                    d * 100.0,
                    m.power(Test::McNemar, d),
                    r.mcnemar,
                    m.power(Test::Fisher, d),
                    r.fisher,
                    r.sequential,
                    r.sequential_trials
                );
            }
        }
    }
    println!("\n3. false-alarm rate (no drop; noise = share of trials flipping each way), alpha = {ALPHA}");
    println!(
        "| trials | noise | McNemar | sequential | Fisher | sequential mean trials | 3 s.e. |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for n in [200, 1000] {
        for noise in [0.0, 0.005, 0.02, 0.05, 0.1] {
            let r = simulate(&model(n, noise), 0.0, runs, 9);
            println!(
                "| {n} | {}% | {:.4} | {:.4} | {:.4} | {:.0} | {:.4} |",
                noise * 100.0,
                r.mcnemar,
                r.sequential,
                r.fisher,
                r.sequential_trials,
                3.0 * r.standard_error(ALPHA)
            );
        }
    }
}
