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

mod probe;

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
    let acts = probe::actions();
    probe::drive_greedy(&cfg, minutes, |s| {
        let mut cols: Vec<Vec<f64>> = s.iter().map(|&v| vec![v as f64; acts.len()]).collect();
        cols.push(acts.iter().map(|a| motor_input(a.0) as f64).collect());
        cols.push(acts.iter().map(|a| motor_input(a.1) as f64).collect());
        let mut pred = model.predict_f64(&cols)?;
        if pain_model {
            for (p, a) in pred.iter_mut().zip(&acts) {
                *p = khepera::fitness(cfg.fitness(), a.0, a.1, &[0; 8]) as f64 - *p;
            }
        }
        Ok(pred)
    })
}
