//! Hand-written reactive controllers in the simulator, scored as Experiment 1 scores its
//! programs: mean eq. (3) fitness per 300 ms period, collisions per minute, forward speed.
//! What the direct experiment's evolution can at best find, and which it is pushed towards.
//!
//! `cargo run --release -p evojit-robots --example khepera_reactive -- FILE.toml [MINUTES]`

use evojit_robots::khepera::{self, config::ExperimentConfig};
use evojit_sim::khepera as kh;

mod reactive;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 2, "usage: khepera_reactive FILE.toml [MINUTES=2]");
    let cfg = ExperimentConfig::load(std::path::Path::new(&args[1]))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let minutes: f64 = args.get(2).map_or(Ok(2.0), |s| s.parse())?;
    let periods = (minutes * 60.0 / kh::CONTROL_PERIOD).round() as usize;
    for (name, policy) in reactive::POLICIES {
        let (mut fit, mut coll, mut fwd) = (0.0, 0.0, 0.0);
        for seed in 1..=10u64 {
            let (mut world, id) = khepera::new_world(cfg.arena(), cfg.robot(), seed)?;
            let mut s = world.read_ir(id);
            for _ in 0..periods {
                let (l, r) = policy(&s);
                world.control_step(id, l, r, kh::CONTROL_PERIOD);
                s = world.read_ir(id);
                fit += khepera::fitness(cfg.fitness(), l, r, &s) as f64;
                fwd += (l as f64 + r as f64) / (2.0 * kh::MAX_LEVEL as f64);
            }
            coll += world.collisions(id) as f64 / minutes;
        }
        let n = 10.0 * periods as f64;
        println!(
            "{name:<24} mean fitness {:>7.1}  collisions/min {:>5.1}  forward {:.2}",
            fit / n,
            coll / 10.0,
            fwd / n
        );
    }
    Ok(())
}
