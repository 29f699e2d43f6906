//! Would a *better learner* than GP rescue Experiment 2? This probe replaces the GP world
//! model with ordinary least squares over 46 hand-made features (sensors, motors, every
//! sensor × {m1 + m2, m1 − m2, |m1 − m2|}, a few sums and squares), fitted to thousands of
//! random-action events (far more than the 50-event buffer), and drives the greedy planner
//! over the 256 actions with it for 10 seeds. Three kinds of model:
//!
//! * `value H`: the mean eq. (3) fitness of holding an action for H periods (H = 1 is the
//!   paper's target; `[memory] horizon` and `childhood_hold` = H are the experiment's version);
//! * `fqi GAMMA`: fitted Q-iteration (30 sweeps, Ernst et al. 2005) on one-period events,
//!   target f + γ·max_a' Q(s', a'): a value of the greedy policy that re-plans;
//! * `forward H`: one regression per sensor predicting the next readings; the planner rolls
//!   each action out for H periods through it and scores eq. (3) on the predicted readings.
//!
//! `cargo run --release -p evojit-robots --example khepera_learned_probe -- FILE.toml MODE ARG [EVENTS] [MINUTES]`
//!
//! Prints the training R² and, per seed, collisions per minute and the commanded forward
//! speed as a fraction of top speed (as `khepera_model_probe` does).

use evojit_robots::khepera::{self, config::ExperimentConfig};
use evojit_sim::khepera as kh;
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

mod probe;

const FEATURES: usize = 46;

/// The regressors: signed motor levels, raw sensor readings.
fn features(s: &[f64; 8], l: i8, r: i8) -> [f64; FEATURES] {
    let (m1, m2) = (l as f64, r as f64);
    let (fw, tu) = (m1 + m2, m1 - m2);
    let front = s[1] + s[2] + s[3] + s[4];
    let all: f64 = s.iter().sum();
    let mut x = [0.0; FEATURES];
    x[0] = 1.0;
    x[1..9].copy_from_slice(s);
    x[9..12].copy_from_slice(&[m1, m2, m1.min(m2)]);
    for (i, v) in s.iter().enumerate() {
        x[12 + 3 * i..15 + 3 * i].copy_from_slice(&[v * fw, v * tu, v * tu.abs()]);
    }
    x[36..46].copy_from_slice(&[
        fw * front,
        fw * all,
        tu.abs() * front,
        fw * (s[6] + s[7]),
        tu * (s[0] + s[1] - s[4] - s[5]),
        fw * fw,
        tu * tu,
        front,
        all,
        tu.abs(),
    ]);
    x
}

/// Least squares through the SVD (the features are far apart in scale).
fn fit(rows: &[[f64; FEATURES]], y: &[f64]) -> (Vec<f64>, f64) {
    let x = DMatrix::from_fn(rows.len(), FEATURES, |i, j| rows[i][j]);
    let scale: Vec<f64> = (0..FEATURES).map(|j| x.column(j).amax().max(1e-12)).collect::<Vec<_>>();
    let xs = DMatrix::from_fn(rows.len(), FEATURES, |i, j| rows[i][j] / scale[j]);
    let yv = DVector::from_column_slice(y);
    let w = xs.clone().svd(true, true).solve(&yv, 1e-10).expect("SVD with U and V");
    let pred = &xs * &w;
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let ss_res: f64 = y.iter().zip(pred.iter()).map(|(a, b)| (a - b).powi(2)).sum();
    let ss_tot: f64 = y.iter().map(|a| (a - mean).powi(2)).sum();
    ((0..FEATURES).map(|j| w[j] / scale[j]).collect(), 1.0 - ss_res / ss_tot.max(1e-12))
}

fn dot(w: &[f64], x: &[f64; FEATURES]) -> f64 {
    w.iter().zip(x).map(|(a, b)| a * b).sum()
}

fn readings(s: &[u16; 8]) -> [f64; 8] {
    s.map(|v| v as f64)
}

enum Learned {
    Value(Vec<f64>),
    Forward(Vec<Vec<f64>>, usize),
}

struct Event {
    s: [f64; 8],
    a: (i8, i8),
    f: f64,
    next: [f64; 8],
}

/// Random actions, each held for `hold` periods; `f` is the mean fitness over the hold.
fn events(cfg: &ExperimentConfig, n: usize, hold: usize) -> anyhow::Result<Vec<Event>> {
    let (mut world, id) = khepera::new_world(cfg.arena(), cfg.robot(), 1000)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1000);
    let mut s = world.read_ir(id);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let a = kh::action_to_levels(rng.random_range(0..kh::NUM_ACTIONS)).expect("in range");
        let (mut after, mut sum) = (s, 0.0);
        for _ in 0..hold {
            world.control_step(id, a.0, a.1, kh::CONTROL_PERIOD);
            after = world.read_ir(id);
            sum += khepera::fitness(cfg.fitness(), a.0, a.1, &after) as f64;
        }
        out.push(Event { s: readings(&s), a, f: sum / hold as f64, next: readings(&after) });
        s = after;
    }
    Ok(out)
}

fn learn(cfg: &ExperimentConfig, mode: &str, arg: f64, n: usize) -> anyhow::Result<Learned> {
    let acts = probe::actions();
    match mode {
        "value" => {
            anyhow::ensure!(arg >= 1.0, "value H: H must be at least 1");
            let ev = events(cfg, n, arg as usize)?;
            let rows: Vec<_> = ev.iter().map(|e| features(&e.s, e.a.0, e.a.1)).collect();
            let y: Vec<f64> = ev.iter().map(|e| e.f).collect();
            let (w, r2) = fit(&rows, &y);
            println!("value model, hold {arg}: training R² {r2:.3}");
            Ok(Learned::Value(w))
        }
        "fqi" => {
            anyhow::ensure!((0.0..1.0).contains(&arg), "fqi GAMMA: GAMMA must be in 0..1");
            let ev = events(cfg, n, 1)?;
            let rows: Vec<_> = ev.iter().map(|e| features(&e.s, e.a.0, e.a.1)).collect();
            let mut w = vec![0.0; FEATURES];
            let mut r2 = 0.0;
            for _ in 0..30 {
                // Features of (s', a') are recomputed each sweep: stored, they would take
                // 256 × 46 doubles per event (1.9 GB at 20 000 events).
                let y: Vec<f64> = ev
                    .iter()
                    .map(|e| {
                        let best = acts
                            .iter()
                            .map(|a| dot(&w, &features(&e.next, a.0, a.1)))
                            .fold(f64::MIN, f64::max);
                        e.f + arg * best
                    })
                    .collect();
                (w, r2) = fit(&rows, &y);
            }
            println!("fitted Q-iteration, γ {arg}: training R² of the last sweep {r2:.3}");
            Ok(Learned::Value(w))
        }
        "forward" => {
            anyhow::ensure!(arg >= 1.0, "forward H: H must be at least 1");
            let ev = events(cfg, n, 1)?;
            let rows: Vec<_> = ev.iter().map(|e| features(&e.s, e.a.0, e.a.1)).collect();
            let mut ws = Vec::new();
            for i in 0..8 {
                let y: Vec<f64> = ev.iter().map(|e| e.next[i]).collect();
                let (w, r2) = fit(&rows, &y);
                println!("forward model, sensor {i}: training R² {r2:.3}");
                ws.push(w);
            }
            Ok(Learned::Forward(ws, arg as usize))
        }
        other => anyhow::bail!("MODE is {other:?}; allowed: value, fqi, forward"),
    }
}

fn score(cfg: &ExperimentConfig, model: &Learned, s: &[u16; 8], a: (i8, i8)) -> f64 {
    match model {
        Learned::Value(w) => dot(w, &features(&readings(s), a.0, a.1)),
        Learned::Forward(ws, h) => {
            let mut sv = readings(s);
            let mut total = 0.0;
            for _ in 0..*h {
                let x = features(&sv, a.0, a.1);
                sv = std::array::from_fn(|i| dot(&ws[i], &x).clamp(0.0, 1023.0));
                let si = sv.map(|v| v.round() as u16);
                total += khepera::fitness(cfg.fitness(), a.0, a.1, &si) as f64;
            }
            total
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(
        args.len() >= 4,
        "usage: khepera_learned_probe FILE.toml value|fqi|forward ARG [EVENTS=5000] [MINUTES=1]"
    );
    let cfg = ExperimentConfig::load(std::path::Path::new(&args[1]))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let arg: f64 =
        args[3].parse().map_err(|_| anyhow::anyhow!("ARG {:?} is not a number", args[3]))?;
    let n: usize = args.get(4).map_or(Ok(5000), |s| s.parse())?;
    let minutes: f64 = args.get(5).map_or(Ok(1.0), |s| s.parse())?;
    anyhow::ensure!(n >= FEATURES && minutes > 0.0, "EVENTS >= {FEATURES}, MINUTES > 0");
    let model = learn(&cfg, &args[2], arg, n)?;
    let acts = probe::actions();
    probe::drive_greedy(&cfg, minutes, |s| {
        Ok(acts.iter().map(|&a| score(&cfg, &model, s, a)).collect())
    })
}
