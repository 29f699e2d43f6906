//! Drives the Khepera with the greedy planner over a regression model fitted offline (a
//! `model.json` from `evojit regress` on `khepera_events` CSV: inputs s0..s7, m1, m2, one
//! output), to see whether a model of a given error plans well. Prints per seed collisions
//! per minute and forward speed as a fraction of top speed.
//!
//! `cargo run --release -p evojit-robots --example khepera_model_probe -- FILE.toml MODEL.json [MINUTES] [fitness|pain]`
//!
//! With `pain` the model predicts the pain part only (`khepera_events ... pain` targets) and
//! the planner adds the pleasure of eq. (3), which it knows exactly from the action.

use evojit_engine::model::Model;
use evojit_robots::khepera::{self, buffer::motor_input, config::ExperimentConfig};
use evojit_sim::khepera as kh;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 3, "usage: khepera_model_probe FILE.toml MODEL.json [MINUTES=1]");
    let cfg = ExperimentConfig::load(std::path::Path::new(&args[1]))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let model = Model::load(std::path::Path::new(&args[2]))?;
    anyhow::ensure!(model.machine.inputs.len() == 10, "the model must read s0..s7, m1, m2");
    let minutes: f64 = args.get(3).map_or(Ok(1.0), |s| s.parse())?;
    let pain_model = match args.get(4).map(String::as_str) {
        None | Some("fitness") => false,
        Some("pain") => true,
        Some(other) => anyhow::bail!("argument 4 is {other:?}; allowed: fitness, pain"),
    };
    let periods = (minutes * 60.0 / kh::CONTROL_PERIOD).round() as usize;
    let acts: Vec<(i8, i8)> =
        (0..kh::NUM_ACTIONS).map(|a| kh::action_to_levels(a).expect("in range")).collect();
    let (mut tc, mut tf) = (0.0, 0.0);
    for seed in 1..=10u64 {
        let (mut world, id) = khepera::new_world(cfg.arena(), cfg.robot(), seed)?;
        let mut s = world.read_ir(id);
        let mut forward = 0.0;
        for _ in 0..periods {
            let mut cols: Vec<Vec<f64>> = s.iter().map(|&v| vec![v as f64; acts.len()]).collect();
            cols.push(acts.iter().map(|a| motor_input(a.0) as f64).collect());
            cols.push(acts.iter().map(|a| motor_input(a.1) as f64).collect());
            let mut pred = model.predict_f64(&cols)?;
            if pain_model {
                for (p, a) in pred.iter_mut().zip(&acts) {
                    *p = khepera::fitness(cfg.fitness(), a.0, a.1, &[0; 8]) as f64 - *p;
                }
            }
            let best = (0..acts.len())
                .max_by(|&a, &b| pred[a].total_cmp(&pred[b]).then(b.cmp(&a)))
                .unwrap_or(0);
            let (l, r) = acts[best];
            forward += (l as f64 + r as f64) / (2.0 * kh::MAX_LEVEL as f64);
            world.control_step(id, l, r, kh::CONTROL_PERIOD);
            s = world.read_ir(id);
        }
        let c = world.collisions(id) as f64 / minutes;
        let f = forward / periods as f64;
        (tc, tf) = (tc + c, tf + f);
        println!("seed {seed}: collisions/min {c:.1}  forward {f:.2}");
    }
    println!("mean collisions/min {:.2}, forward {:.2} of top speed", tc / 10.0, tf / 10.0);
    Ok(())
}
