//! Events for offline study of Experiment 2's regression problem: the Khepera driven by
//! uniformly random actions, one per 300 ms period, printed as CSV with the world model's
//! columns (s0..s7, m1, m2 as model inputs 0..=15) and the eq. (3) fitness that followed.
//! The output is `evojit regress --data` input (`--target fitness --machine i32`).
//!
//! `cargo run --release -p evojit-robots --example khepera_events -- FILE.toml [EVENTS] [SEED]`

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
    let (mut world, id) = khepera::new_world(cfg.arena(), cfg.robot(), seed)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut s = world.read_ir(id);
    println!("s0,s1,s2,s3,s4,s5,s6,s7,m1,m2,fitness");
    for _ in 0..n {
        let (l, r) = kh::action_to_levels(rng.random_range(0..kh::NUM_ACTIONS)).expect("in range");
        world.control_step(id, l, r, kh::CONTROL_PERIOD);
        let after = world.read_ir(id);
        let f = khepera::fitness(cfg.fitness(), l, r, &after);
        let cols: Vec<String> = s.iter().map(u16::to_string).collect();
        println!("{},{},{},{f}", cols.join(","), motor_input(l), motor_input(r));
        s = after;
    }
    Ok(())
}
