//! The planner's ceiling: Experiment 2's greedy planner with a *perfect* world model, the
//! simulator itself. Each period every one of the 256 actions is tried on a clone of the
//! world, held for `HORIZON` periods, scored by the summed eq. (3) fitness, and the best is
//! executed for one period (receding horizon). HORIZON 1 is the paper's one-step planner.
//!
//! `cargo run --release -p evojit-robots --example khepera_oracle -- FILE.toml [HORIZON] [MINUTES] [SEEDS] [EPSILON]`
//!
//! EPSILON (default 0) is the probability of a uniformly random action instead of the best
//! one in each period, to see whether exploration noise alone unfreezes a perfect-model
//! planner (it does not: 0.16-0.29 of top speed at ε = 0.1-0.3, one-step horizon).
//!
//! Prints, per seed, collisions per minute, the mean forward speed as a fraction of top
//! speed, and the periods spent standing still. With the shipped experiment (8 mm/s per
//! level) the one-step oracle stands still in front of the first wall it meets: under
//! eq. (3) every turn that does not advance costs pleasure, and every advance costs more
//! pain than it earns, so freezing is the myopic optimum.

use evojit_robots::khepera::{self, config::ExperimentConfig};
use evojit_sim::khepera as kh;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn arg<T: std::str::FromStr>(args: &[String], i: usize, default: T) -> anyhow::Result<T> {
    match args.get(i) {
        None => Ok(default),
        Some(s) => {
            s.parse().map_err(|_| anyhow::anyhow!("argument {i} ({s}) is not a valid number"))
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let Some(file) = args.get(1) else {
        anyhow::bail!("usage: khepera_oracle FILE.toml [HORIZON=1] [MINUTES=1] [SEEDS=10]");
    };
    let cfg =
        ExperimentConfig::load(std::path::Path::new(file)).map_err(|e| anyhow::anyhow!("{e}"))?;
    let horizon: usize = arg(&args, 2, 1)?;
    let minutes: f64 = arg(&args, 3, 1.0)?;
    let seeds: u64 = arg(&args, 4, 10)?;
    let epsilon: f64 = arg(&args, 5, 0.0)?;
    anyhow::ensure!(
        horizon >= 1 && minutes > 0.0 && seeds >= 1,
        "HORIZON, MINUTES, SEEDS must be positive"
    );
    anyhow::ensure!((0.0..=1.0).contains(&epsilon), "EPSILON must be in 0..=1");
    let periods = (minutes * 60.0 / kh::CONTROL_PERIOD).round() as usize;
    let (mut total_c, mut total_f) = (0.0, 0.0);
    for seed in 1..=seeds {
        let (mut world, id) = khepera::new_world(cfg.arena(), cfg.robot(), seed)?;
        let (mut forward, mut still) = (0.0, 0);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for _ in 0..periods {
            if epsilon > 0.0 && rng.random_bool(epsilon) {
                let (l, r) =
                    kh::action_to_levels(rng.random_range(0..kh::NUM_ACTIONS)).expect("in range");
                forward += (l as f64 + r as f64) / (2.0 * kh::MAX_LEVEL as f64);
                world.control_step(id, l, r, kh::CONTROL_PERIOD);
                continue;
            }
            let mut best = (i64::MIN, 0i8, 0i8);
            for a in 0..kh::NUM_ACTIONS {
                let (l, r) = kh::action_to_levels(a).expect("in range");
                let mut w = world.clone();
                let mut f = 0i64;
                for _ in 0..horizon {
                    w.control_step(id, l, r, kh::CONTROL_PERIOD);
                    f += khepera::fitness(cfg.fitness(), l, r, &w.read_ir(id)) as i64;
                }
                if f > best.0 {
                    best = (f, l, r);
                }
            }
            still += usize::from(best.1 == 0 && best.2 == 0);
            forward += (best.1 as f64 + best.2 as f64) / (2.0 * kh::MAX_LEVEL as f64);
            world.control_step(id, best.1, best.2, kh::CONTROL_PERIOD);
        }
        let c = world.collisions(id) as f64 / minutes;
        let f = forward / periods as f64;
        (total_c, total_f) = (total_c + c, total_f + f);
        println!(
            "seed {seed}: collisions/min {c:.1}  forward {f:.2} of top speed  standing still {still}/{periods} periods"
        );
    }
    let n = seeds as f64;
    println!(
        "horizon {horizon}: mean collisions/min {:.2}, forward {:.2} of top speed",
        total_c / n,
        total_f / n
    );
    Ok(())
}
