//! Upper bounds of the eye-hand task (docs/subsumption.md): the oracle hand (true
//! positions) and the hand-written level-2 programs of `subsumption::bounds` with the
//! hand-written level 1, on fresh maps, for several step limits.
//!
//! `cargo run --release -p evojit-robots --example subsumption_bounds -- [MAPS] [EYE] [LIMITS...]`
//! (default 400 maps, the eye 3 times the hand's limit, limits 2 3 4). With `LEVEL1=DIR`
//! the programs use the evolved level 1 of the run in DIR (its `model.json`). Prints, per limit, the share of maps in which each
//! controller grips the cylinder and delivers it to the goal.

use evojit_robots::subsumption::bounds::{self, PROGRAMS};
use evojit_robots::subsumption::experiment::test_maps;
use evojit_robots::subsumption::level1::{Assessor, handwritten_model};
use evojit_robots::subsumption::level2;
use evojit_robots::subsumption::trial::{Levels, Rules};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = match args.first() {
        Some(s) => s.parse().map_err(|_| anyhow::anyhow!("MAPS = {s}: a whole number"))?,
        None => 400,
    };
    let eye_factor: usize = match args.get(1) {
        Some(s) => s.parse().map_err(|_| anyhow::anyhow!("EYE = {s}: a whole number"))?,
        None => 3,
    };
    let mut limits: Vec<f64> = Vec::new();
    for s in args.iter().skip(2) {
        limits.push(s.parse().map_err(|_| anyhow::anyhow!("limit {s}: a number"))?);
    }
    if limits.is_empty() {
        limits = vec![2.0, 3.0, 4.0];
    }
    // Maps from a stream no run uses for its test maps (seeds 1..).
    let maps = test_maps(0xb0_0d, n);
    let model = match std::env::var("LEVEL1") {
        Ok(dir) => {
            let path = std::path::Path::new(&dir).join("model.json");
            let text = std::fs::read_to_string(&path)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            let j: serde_json::Value = serde_json::from_str(&text)?;
            serde_json::from_value(j["level1"].clone())?
        }
        Err(_) => handwritten_model(),
    };
    let assessor = Assessor::new(&model)?;
    let levels = Levels::Subsumption(&assessor);
    diagnose(&maps, levels, Rules { heading: true, eye_factor, ..Rules::default() })?;
    println!("{n} fresh maps, eye {eye_factor}x the hand's limit; gripped % / delivered %");
    for &limit in &limits {
        let rules = Rules { limit, heading: true, eye_factor };
        let o = bounds::oracle_bound(&maps, rules);
        println!(
            "limit {limit}: oracle (true positions) {:.1} / {:.1}",
            100.0 * o.gripped,
            100.0 * o.delivered
        );
        for (name, heading, text) in PROGRAMS {
            let set = level2::subsumption_set(heading);
            let tree = level2::parse(&set, text)?;
            let r = Rules { heading, ..rules };
            let b = bounds::program_bound(&tree, &set, levels, &maps, r);
            println!(
                "limit {limit}: {name} {:.1} / {:.1}   {text}",
                100.0 * b.gripped,
                100.0 * b.delivered
            );
        }
    }
    Ok(())
}

/// Why the best hand-written program fails (the phase a failed trial ended in and which
/// budget ran out), and how well the eye assesses the bearing (first picture of each map).
fn diagnose(maps: &[evojit_sim::eyehand::Map], levels: Levels, rules: Rules) -> anyhow::Result<()> {
    use evojit_engine::tree::valued;
    use evojit_robots::subsumption::trial::Trial;
    let set = level2::subsumption_set(true);
    let tree = level2::parse(&set, PROGRAMS[2].2)?;
    let mut ends = std::collections::BTreeMap::new();
    let (mut err, mut seen) = (0.0f64, 0usize);
    for &m in maps {
        let mut t = Trial::new(m, levels, rules, false);
        if let Some(a) = t.a_ho() {
            let w = &t.world;
            let to = w.cylinder - w.hand.position();
            let truth = evojit_sim::wrap_angle(to.y.atan2(to.x) - w.hand.theta);
            err += evojit_sim::wrap_angle(f64::from(a) - truth).abs().to_degrees();
            seen += 1;
        }
        let _ = valued::run_trial(&tree, &set, &mut t, 100_000);
        if !t.delivered() {
            let s = &t.schedule;
            let why = if s.hand_steps >= s.hand_budget {
                "hand steps"
            } else if s.eye_steps >= s.eye_budget {
                "eye steps"
            } else {
                "stopped"
            };
            *ends.entry(format!("{:?}, {why}", s.phase)).or_insert(0usize) += 1;
        }
    }
    println!(
        "bearing A_ho known on {seen} of {} first pictures, mean error {:.1} deg",
        maps.len(),
        err / seen.max(1) as f64
    );
    println!("steer+back failures (phase, what ran out): {ends:?}");
    Ok(())
}
