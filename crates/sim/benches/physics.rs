//! Criterion benchmarks of the simulator's hot paths: one physics step in contact, a reset,
//! and one control step of the fixed-gain controller.
#![allow(missing_docs)] // criterion_group! generates an undocumented fn

use criterion::{Criterion, criterion_group, criterion_main};
use pead_sim::{AssemblyEnv, SimConfig};

fn corner() -> [f64; 6] {
    let r = 0.5f64.to_radians();
    [0.2, 0.2, 0.2, r, r, r]
}

fn benches(c: &mut Criterion) {
    let mut env = AssemblyEnv::new(SimConfig::paper()).expect("paper preset is valid");
    env.reset_with_error(&corner());
    c.bench_function("physics_step_in_contact", |b| b.iter(|| env.physics_step()));
    let mut seed = 0;
    c.bench_function("reset", |b| {
        b.iter(|| {
            seed += 1;
            env.reset(seed)
        })
    });
    c.bench_function("control_step", |b| {
        b.iter(|| {
            if env.is_done() {
                env.reset_with_error(&corner());
            }
            env.step(&[0.0; 6]).expect("finite action")
        })
    });
}

criterion_group!(physics, benches);
criterion_main!(physics);
