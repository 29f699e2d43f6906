//! Events for offline study of Experiment 2's regression problem: the Khepera driven by
//! uniformly random actions, one per 300 ms period, printed as CSV with the world model's
//! columns (s0..s7, m1, m2 as model inputs 0..=15) and the eq. (3) fitness that followed.
//! The output is `evojit regress --data` input (`--target fitness --machine i32`).
//! With HORIZON h > 1 each random action is held for h periods and the target is the mean
//! fitness over them, as `[memory] horizon` defines it for a held action.
//!
//! With `pain` as the fifth argument the target column is the mean pain (the action's
//! pleasure minus the mean fitness), for models that leave the known pleasure to the planner.
//!
//! `cargo run --release -p evojit-robots --example khepera_events -- FILE.toml [EVENTS] [SEED] [HORIZON] [fitness|pain]`

use evojit_robots::khepera::{self, buffer::motor_input, config::ExperimentConfig};
use evojit_sim::khepera as kh;
use rand::{RngExt, SeedableRng};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let Some(file) = args.get(1) else {
        anyhow::bail!("usage: khepera_events FILE.toml [EVENTS=1000] [SEED=1]");
    };
    let cfg =
        ExperimentConfig::load(std::path::Path::new(file)).map_err(|e| anyhow::anyhow!("{e}"))?;
    let n: usize = args.get(2).map_or(Ok(1000), |s| s.parse())?;
    let seed: u64 = args.get(3).map_or(Ok(1), |s| s.parse())?;
    let horizon: i64 = args.get(4).map_or(Ok(1), |s| s.parse())?;
    let pain = match args.get(5).map(String::as_str) {
        None | Some("fitness") => false,
        Some("pain") => true,
        Some(other) => anyhow::bail!("argument 5 is {other:?}; allowed: fitness, pain"),
    };
    anyhow::ensure!(horizon >= 1, "HORIZON must be at least 1");
    let (mut world, id) = khepera::new_world(cfg.arena(), cfg.robot(), seed)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut s = world.read_ir(id);
    println!("s0,s1,s2,s3,s4,s5,s6,s7,m1,m2,{}", if pain { "pain" } else { "fitness" });
    for _ in 0..n {
        let (l, r) = kh::action_to_levels(rng.random_range(0..kh::NUM_ACTIONS)).expect("in range");
        let (mut after, mut sum) = (s, 0i64);
        for _ in 0..horizon {
            world.control_step(id, l, r, kh::CONTROL_PERIOD);
            after = world.read_ir(id);
            sum += khepera::fitness(cfg.fitness(), l, r, &after) as i64;
        }
        let mut f = sum.div_euclid(horizon);
        if pain {
            // The pleasure is the action's alone; what remains is the mean pain of the hold.
            f = khepera::fitness(cfg.fitness(), l, r, &[0; 8]) as i64 - f;
        }
        let cols: Vec<String> = s.iter().map(u16::to_string).collect();
        println!("{},{},{},{f}", cols.join(","), motor_input(l), motor_input(r));
        s = after;
    }
    Ok(())
}
