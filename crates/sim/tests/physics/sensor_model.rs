//! Behaviour of the six-axis F/T sensor model: identity when ideal, noise / bias / drift
//! statistics, filter and delay dynamics, determinism, config validation.

use pead_sim::sensor_model::{SensorModel, SensorModelConfig};

/// Default physics step, s.
const DT_S: f64 = 1e-3;

fn model(cfg: &SensorModelConfig, dt_s: f64) -> SensorModel {
    SensorModel::new(cfg, dt_s)
}

#[test]
fn ideal_model_is_the_identity_bit_for_bit() {
    assert!(SensorModelConfig::ideal().is_ideal());
    assert_eq!(SensorModelConfig::ideal(), SensorModelConfig::default());
    let mut m = model(&SensorModelConfig::ideal(), DT_S);
    let odd = [
        -0.0,
        f64::MIN_POSITIVE / 3.0, // subnormal
        -1e300,
        f64::NAN,
        f64::INFINITY,
        0.1 + 0.2,
    ];
    m.reset(7, &odd);
    // Straight after a reset (no update yet) the reading is the tare wrench itself.
    let r = m.read();
    assert_eq!(r.map(f64::to_bits), odd.map(f64::to_bits));
    for k in 0..50 {
        let w = odd.map(|v| if k % 2 == 0 { v } else { -v * 1.5 });
        m.update(&w);
        assert_eq!(
            m.read().map(f64::to_bits),
            w.map(f64::to_bits),
            "update {k}"
        );
    }
}

#[test]
fn any_active_stage_makes_the_config_not_ideal() {
    let mut c = SensorModelConfig::ideal();
    c.bias[4] = -0.01;
    assert!(!c.is_ideal());
    let mut c = SensorModelConfig::ideal();
    c.delay_steps = 1;
    assert!(!c.is_ideal());
    let mut c = SensorModelConfig::ideal();
    c.filter_cutoff_hz = 100.0;
    assert!(!c.is_ideal());
}

/// Mean and (sample) std of a series.
fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn white_noise_has_zero_mean_and_the_configured_std_per_axis() {
    let sigma = [0.5, 1.0, 2.0, 0.01, 0.02, 0.05];
    let cfg = SensorModelConfig {
        noise_std: sigma,
        ..SensorModelConfig::ideal()
    };
    let mut m = model(&cfg, DT_S);
    let truth = [1.0, -2.0, 3.0, 0.1, -0.2, 0.3];
    m.reset(11, &truth);
    let n = 100_000;
    let mut samples: Vec<Vec<f64>> = (0..6).map(|_| Vec::with_capacity(n)).collect();
    for _ in 0..n {
        m.update(&truth);
        for (s, (r, t)) in samples.iter_mut().zip(m.read().iter().zip(truth)) {
            s.push(r - t);
        }
    }
    for (i, s) in samples.iter().enumerate() {
        let (mean, std) = mean_std(s);
        let se = sigma[i] / (n as f64).sqrt();
        assert!(mean.abs() < 4.0 * se, "axis {i}: mean {mean} vs SE {se}");
        assert!(
            (std / sigma[i] - 1.0).abs() < 0.02,
            "axis {i}: std {std} vs {}",
            sigma[i]
        );
    }
}

#[test]
fn bias_shows_as_a_constant_offset() {
    let bias = [0.3, -0.7, 1.5, -0.02, 0.04, 0.0];
    let cfg = SensorModelConfig {
        bias,
        ..SensorModelConfig::ideal()
    };
    let mut m = model(&cfg, DT_S);
    m.reset(3, &[0.0; 6]);
    for k in 0..100 {
        let w = [k as f64, -(k as f64), 0.5, 0.25, -0.125, 2.0];
        m.update(&w);
        let r = m.read();
        for i in 0..6 {
            assert_eq!(r[i], w[i] + bias[i], "axis {i}, update {k}");
        }
    }
}

#[test]
fn drift_variance_grows_linearly_with_time_and_restarts_at_reset() {
    let sigma_d = [0.2, 0.4, 0.8, 0.01, 0.02, 0.04];
    let cfg = SensorModelConfig {
        drift_std_per_sqrt_s: sigma_d,
        ..SensorModelConfig::ideal()
    };
    let mut m = model(&cfg, DT_S);
    let (episodes, t1, t2) = (2000, 250, 1000);
    // Readings at t1 and at t2 steps, one row per episode.
    let mut at: [Vec<[f64; 6]>; 2] = [Vec::new(), Vec::new()];
    for e in 0..episodes {
        m.reset(e as u64, &[0.0; 6]);
        // A re-tare: no drift is left from the previous episode.
        assert_eq!(m.read(), [0.0; 6]);
        for k in 1..=t2 {
            m.update(&[0.0; 6]);
            if k == t1 || k == t2 {
                at[(k == t2) as usize].push(m.read());
            }
        }
    }
    for i in 0..6 {
        for (j, steps) in [t1, t2].into_iter().enumerate() {
            // The true wrench is 0, so each reading is the drift itself (mean 0).
            let var = at[j].iter().map(|r| r[i] * r[i]).sum::<f64>() / episodes as f64;
            let want = sigma_d[i].powi(2) * steps as f64 * DT_S;
            // Variance estimate over 2000 episodes: relative SE ≈ 3 %; the check is loose.
            assert!(
                (var / want - 1.0).abs() < 0.15,
                "axis {i} at {steps} steps: variance {var} vs {want}"
            );
        }
    }
}

#[test]
fn filter_step_response_reaches_one_minus_inverse_e_at_the_time_constant_monotonically() {
    let fc_hz = 10.0;
    let dt_s = 1e-4;
    let cfg = SensorModelConfig {
        filter_cutoff_hz: fc_hz,
        ..SensorModelConfig::ideal()
    };
    let mut m = model(&cfg, dt_s);
    m.reset(0, &[0.0; 6]);
    let tau_steps = (1.0 / (std::f64::consts::TAU * fc_hz) / dt_s).round() as usize;
    let step = [1.0, 2.0, -3.0, 0.1, 0.2, -0.3];
    let mut prev = [0.0; 6];
    for k in 1..=5 * tau_steps {
        m.update(&step);
        let r = m.read();
        for i in 0..6 {
            let frac = r[i] / step[i];
            assert!(
                frac >= prev[i] && frac <= 1.0,
                "axis {i} not monotone at {k}"
            );
            prev[i] = frac;
            if k == tau_steps {
                let want = 1.0 - (-1.0f64).exp();
                assert!(
                    (frac - want).abs() < 0.02 * want,
                    "axis {i}: {frac} at t = tau, want {want}"
                );
            }
        }
    }
}

#[test]
fn delay_shifts_a_step_by_exactly_delay_steps_updates() {
    for delay in [1usize, 3, 17] {
        let cfg = SensorModelConfig {
            delay_steps: delay,
            ..SensorModelConfig::ideal()
        };
        let mut m = model(&cfg, DT_S);
        let before = [0.5; 6];
        let after = [4.0, -1.0, 2.0, 0.3, -0.2, 0.1];
        m.reset(0, &before);
        for k in 0..(delay + 10) {
            m.update(&after);
            // Update k (0-based) outputs the input of update k − delay; earlier, the tare.
            let want = if k < delay { before } else { after };
            assert_eq!(m.read(), want, "delay {delay}, update {k}");
        }
    }
}

#[test]
fn reset_fills_delay_and_filter_so_there_is_no_transient() {
    let cfg = SensorModelConfig {
        filter_cutoff_hz: 50.0,
        delay_steps: 5,
        ..SensorModelConfig::ideal()
    };
    let mut m = model(&cfg, DT_S);
    m.reset(1, &[9.0; 6]);
    let w = [1.0, -2.0, 3.5, 0.25, -0.5, 0.75];
    // A previous episode's state must not leak into the next one.
    for _ in 0..20 {
        m.update(&w);
    }
    m.reset(2, &w);
    for _ in 0..20 {
        m.update(&w);
        assert_eq!(m.read(), w);
    }
}

fn noisy_config() -> SensorModelConfig {
    SensorModelConfig {
        noise_std: [0.1, 0.2, 0.3, 0.01, 0.02, 0.03],
        bias: [0.05, 0.0, -0.05, 0.0, 0.001, 0.0],
        drift_std_per_sqrt_s: [0.1; 6],
        filter_cutoff_hz: 200.0,
        delay_steps: 2,
    }
}

fn stream(m: &mut SensorModel, seed: u64) -> Vec<u64> {
    m.reset(seed, &[1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
    let mut out = Vec::new();
    for k in 0..200 {
        let w = [(k as f64 * 0.1).sin(), 1.0, -1.0, 0.0, 0.5, -0.5];
        m.update(&w);
        if k % 10 == 0 {
            out.extend(m.read().map(f64::to_bits));
        }
    }
    out
}

#[test]
fn same_seed_gives_the_same_stream_and_a_different_seed_a_different_one() {
    let cfg = noisy_config();
    let mut a = model(&cfg, DT_S);
    let mut b = model(&cfg, DT_S);
    let first = stream(&mut a, 42);
    // Same seed: same bits, on a fresh model and again on a reused one (reset re-seeds).
    assert_eq!(first, stream(&mut b, 42));
    assert_eq!(first, stream(&mut a, 42));
    // A clone continues identically.
    let mut c = a.clone();
    a.update(&[0.0; 6]);
    c.update(&[0.0; 6]);
    assert_eq!(a.read().map(f64::to_bits), c.read().map(f64::to_bits));
    let other = stream(&mut a, 43);
    let differing = first.iter().zip(&other).filter(|(x, y)| x != y).count();
    assert!(
        differing > first.len() * 9 / 10,
        "{differing} of {}",
        first.len()
    );
}
