//! Criterion benchmarks: IK solves, kinematic trials and (when built) dynamic trials, one
//! thread. Run: `cargo bench --bench harness` (add `-- ik` etc. to filter).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use grasp_harness::robot::ik::{self, IkParams};
use grasp_harness::run::record::Mode;
use grasp_harness::run::trial::TrialContext;
use grasp_harness::scene;
use grasp_harness::stop::Stop;

fn context(scene_file: &str, mode: Mode) -> TrialContext {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene_file);
    let s = scene::load(&path, &[]).expect("scene");
    TrialContext::new(&s, mode, 1).expect("trial context")
}

fn bench_ik(c: &mut Criterion) {
    let ctx = context("default.toml", Mode::Kinematic);
    let r = &ctx.robot;
    let q = vec![0.3, -0.2, 0.1, -2.0, 0.2, 1.8, 0.5];
    let target = r.tcp_pose(&q);
    let p = IkParams::default();
    c.bench_function("ik_solve_from_home", |b| {
        b.iter(|| {
            let mut rng = grasp_harness::grasp::sampling::trial_rng(1, 0);
            black_box(ik::solve(r, black_box(&target), &r.home, &p, &mut rng, Stop::NEVER).is_ok())
        })
    });
    let near: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
    c.bench_function("ik_solve_warm_start", |b| {
        b.iter(|| black_box(ik::solve_warm(r, black_box(&target), &near, &p, Stop::NEVER).is_ok()))
    });
    c.bench_function("jacobian", |b| {
        b.iter(|| black_box(r.tcp_jacobian(black_box(&q))))
    });
}

fn bench_trials(c: &mut Criterion) {
    let ctx = context("default.toml", Mode::Kinematic);
    let mut k = 0u64;
    c.bench_function("kinematic_trial_default", |b| {
        b.iter(|| {
            k += 1;
            black_box(ctx.run(k % 1000))
        })
    });
}

fn bench_dynamic(c: &mut Criterion) {
    let ctx = context("default.toml", Mode::Dynamic);
    // Trials 0..N of seed 1 that simulate (an accepted candidate), cycled.
    let simulated: Vec<u64> = (0..40)
        .filter(|&k| ctx.run(k).dynamic.sim_steps.is_some())
        .collect();
    let mut i = 0usize;
    let mut g = c.benchmark_group("dynamic");
    g.sample_size(20);
    g.bench_function("dynamic_trial_default", |b| {
        b.iter(|| {
            i += 1;
            black_box(ctx.run(simulated[i % simulated.len()]))
        })
    });
    g.finish();
}

criterion_group!(benches, bench_ik, bench_trials, bench_dynamic);
criterion_main!(benches);
