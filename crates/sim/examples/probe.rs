use pead_sim::{AssemblyEnv, SimConfig, sensor};
fn main() {
    let mut cfg = SimConfig::paper(); if let Ok(z) = std::env::var("ZETA") { cfg.physics.coupling_damping_ratio = z.parse().unwrap(); } if let Ok(z) = std::env::var("FREQ") { cfg.physics.contact_frequency_hz = z.parse().unwrap(); }
    if let Ok(z) = std::env::var("ITERS") { cfg.physics.solver_iterations = z.parse().unwrap(); }
    if let Ok(z) = std::env::var("DT") { cfg.physics.dt_s = z.parse().unwrap(); }
    if let Ok(z) = std::env::var("APPROACH") { cfg.init.approach_s = z.parse().unwrap(); }
    let mut env = AssemblyEnv::new(cfg).unwrap();
    let info = env.scene().clone();
    println!("mass {} com {:?}", info.mass_kg, info.local_com_m);
    let raw = sensor::raw_wrench(env.world(), &info);
    let g = sensor::gravity_wrench(env.world(), &info);
    println!("raw {:?}\ngrav {:?}", raw, g);
    let args: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let mut err = [0.0; 6];
    for (i, v) in args.iter().enumerate() { err[i] = if i < 3 { *v } else { v.to_radians() }; }
    let o = env.reset_with_error(&err);
    println!("obs0 {:?}", o.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>());
    let t = std::time::Instant::now();
    for _ in 0..100 {
        let r = env.step(&[0.0; 6]).unwrap();
        println!("{:3} d={:6.2} r={:7.3} pen={:5.2}um obs={:?}", r.info.steps, r.info.depth_mm, r.reward, r.info.max_penetration_um,
            r.obs.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>());
        if r.terminated || r.truncated { println!("term {} trunc {} success {} overload {}", r.terminated, r.truncated, r.info.success, r.info.overload); break; }
    }
    println!("elapsed {:?}", t.elapsed());
}
