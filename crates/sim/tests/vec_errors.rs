//! `VecSim` refuses what cannot be stepped honestly: no envs, no threads, no reset yet.

use pead_sim::{SimConfig, SimError, VecSim, vec::max_threads};

#[test]
fn stepping_before_the_first_reset_is_an_error() {
    let mut sim = VecSim::new(SimConfig::paper(), 2, 1).expect("valid");
    for r in [sim.step(&[[0.0; 6]; 2]), sim.step_autoreset(&[[0.0; 6]; 2])] {
        assert!(matches!(r, Err(SimError::NotReset)), "{:?}", r.err());
    }
    sim.reset(&[0, 1]).expect("seeds match");
    assert!(sim.step_autoreset(&[[0.0; 6]; 2]).is_ok());
}

#[test]
fn zero_envs_or_threads_are_config_errors_naming_the_field() {
    for (envs, threads, field) in [(0, 1, "num_envs"), (1, 0, "threads")] {
        let err = VecSim::new(SimConfig::paper(), envs, threads)
            .err()
            .expect("refused");
        assert!(matches!(err, SimError::Config(_)), "{err:?}");
        assert!(err.to_string().contains(field), "{err}");
    }
}

#[test]
fn threads_are_capped_at_the_machine_cores() {
    let sim = VecSim::new(SimConfig::paper(), 1, 10_000).expect("valid");
    assert_eq!(sim.threads(), max_threads().min(10_000));
}
