//! What the model probes share: drive the Khepera for 10 seeds with a greedy planner that
//! scores all 256 actions with a learned model, and report collisions per minute and the
//! commanded forward speed as a fraction of top speed.

use evojit_robots::khepera::{self, config::ExperimentConfig};
use evojit_sim::khepera as kh;

/// The 256 (left, right) commands in action-index order.
pub fn actions() -> Vec<(i8, i8)> {
    (0..kh::NUM_ACTIONS).map(|a| kh::action_to_levels(a).expect("in range")).collect()
}

/// Runs seeds 1..=10 for `minutes` each; `scores` rates every action of [`actions`] given
/// the sensors read at the start of the period, and the best (the lowest index among equals)
/// is executed.
pub fn drive_greedy(
    cfg: &ExperimentConfig,
    minutes: f64,
    mut scores: impl FnMut(&[u16; 8]) -> anyhow::Result<Vec<f64>>,
) -> anyhow::Result<()> {
    let acts = actions();
    let periods = (minutes * 60.0 / kh::CONTROL_PERIOD).round() as usize;
    let (mut tc, mut tf) = (0.0, 0.0);
    for seed in 1..=10u64 {
        let (mut world, id) = khepera::new_world(cfg.arena(), cfg.robot(), seed)?;
        let mut forward = 0.0;
        for _ in 0..periods {
            let pred = scores(&world.read_ir(id))?;
            let best = (0..acts.len())
                .max_by(|&a, &b| pred[a].total_cmp(&pred[b]).then(b.cmp(&a)))
                .unwrap_or(0);
            let (l, r) = acts[best];
            forward += (l as f64 + r as f64) / (2.0 * kh::MAX_LEVEL as f64);
            world.control_step(id, l, r, kh::CONTROL_PERIOD);
        }
        let c = world.collisions(id) as f64 / minutes;
        let f = forward / periods as f64;
        (tc, tf) = (tc + c, tf + f);
        println!("seed {seed}: collisions/min {c:.1}  forward {f:.2}");
    }
    println!("mean collisions/min {:.2}, forward {:.2} of top speed", tc / 10.0, tf / 10.0);
    Ok(())
}
