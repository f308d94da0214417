//! Argument and override helpers shared by the examples.

use pead_sim::{ConfigValue, SimConfig};

/// The value after `--name`, or `default`.
pub fn arg(name: &str, default: &str) -> String {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
        .unwrap_or_else(|| default.to_string())
}

/// Every `--set key=value` pair (numbers only, e.g. `--set physics.solver_iterations=8`),
/// applied with `SimConfig::set`: the config's own names, types and checks.
fn apply_sets(c: &mut SimConfig) {
    let args: Vec<String> = std::env::args().collect();
    for pair in args.windows(2).filter(|w| w[0] == "--set").map(|w| &w[1]) {
        let (key, value) = pair
            .split_once('=')
            .unwrap_or_else(|| panic!("--set {pair}: expected key=value"));
        let value: f64 = value
            .parse()
            .unwrap_or_else(|_| panic!("--set {pair}: {value} is not a number"));
        if let Err(e) = c.set(key, &ConfigValue::Number(value)) {
            panic!("--set {pair}: {e}");
        }
    }
}

/// The preset named by `--preset` (default `paper`) with `--set key=value` overrides (any
/// numeric config field) and, for older scripts, `PEAD_*` environment overrides: `PEAD_DT_S`, `PEAD_ITERS`, `PEAD_PGS`, `PEAD_PRED_MM`, `PEAD_FREQ_HZ`,
/// `PEAD_FRICTION`, `PEAD_POS_ERR_MM`, `PEAD_ROT_ERR_DEG`, `PEAD_K_LIN`, `PEAD_K_ROT`,
/// `PEAD_F_LIMIT`, `PEAD_M_LIMIT`. Panics with the field's name on an invalid result.
pub fn config_from_args() -> (String, SimConfig) {
    let preset = arg("--preset", "paper");
    let mut c = SimConfig::preset(&preset).expect("--preset is paper or hard");
    let get = |k: &str| {
        std::env::var(k)
            .ok()
            .map(|v| v.parse::<f64>().expect("PEAD_* is a number"))
    };
    if let Some(v) = get("PEAD_DT_S") {
        c.physics.dt_s = v;
    }
    if let Some(v) = get("PEAD_ITERS") {
        c.physics.solver_iterations = v as usize;
    }
    if let Some(v) = get("PEAD_PGS") {
        c.physics.pgs_iterations = v as usize;
    }
    if let Some(v) = get("PEAD_PRED_MM") {
        c.physics.prediction_distance_mm = v;
    }
    if let Some(v) = get("PEAD_FREQ_HZ") {
        c.physics.contact_frequency_hz = v;
    }
    if let Some(v) = get("PEAD_FRICTION") {
        c.physics.friction = v;
    }
    if let Some(v) = get("PEAD_POS_ERR_MM") {
        c.init.position_error_mm = v;
    }
    if let Some(v) = get("PEAD_ROT_ERR_DEG") {
        c.init.rotation_error_rad = v.to_radians();
    }
    if let Some(v) = get("PEAD_K_LIN") {
        c.physics.coupling_linear_stiffness_n_per_m = v;
    }
    if let Some(v) = get("PEAD_K_ROT") {
        c.physics.coupling_angular_stiffness_nm_per_rad = v;
    }
    if let Some(v) = get("PEAD_F_LIMIT") {
        c.episode.force_limit_n = v;
    }
    if let Some(v) = get("PEAD_M_LIMIT") {
        c.episode.moment_limit_nm = v;
    }
    apply_sets(&mut c);
    if let Err(e) = c.validate() {
        panic!("{e}");
    }
    (preset, c)
}
