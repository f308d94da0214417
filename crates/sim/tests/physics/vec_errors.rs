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

#[test]
fn a_set_interrupt_flag_stops_construction_and_every_later_call() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let stop = Arc::new(AtomicBool::new(true));
    let r = VecSim::with_interrupt(SimConfig::paper(), 2, 1, Arc::clone(&stop));
    assert!(matches!(r, Err(SimError::Interrupted)), "{:?}", r.err());
    stop.store(false, Ordering::Relaxed);
    let mut sim = VecSim::with_interrupt(SimConfig::paper(), 2, 1, Arc::clone(&stop)).unwrap();
    sim.reset(&[0, 1]).unwrap();
    let snap = sim.snapshot().unwrap();
    stop.store(true, Ordering::Relaxed);
    assert!(matches!(sim.reset(&[0, 1]), Err(SimError::Interrupted)));
    assert!(matches!(
        sim.step(&[[0.0; 6]; 2]),
        Err(SimError::Interrupted)
    ));
    assert!(matches!(sim.restore(&snap), Err(SimError::Interrupted)));
}

#[test]
fn an_interrupt_from_another_thread_stops_a_long_construction_early() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::time::{Duration, Instant};
    let mut slow = SimConfig::paper();
    slow.physics.solver_iterations = 64;
    slow.physics.pgs_iterations = 64;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let setter = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(100));
        flag.store(true, Ordering::Relaxed);
    });
    let t = Instant::now();
    // 2000 such worlds take minutes to build: the flag must cut it short.
    let r = VecSim::with_interrupt(slow, 2000, 1, stop);
    setter.join().unwrap();
    assert!(matches!(r, Err(SimError::Interrupted)));
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
}
