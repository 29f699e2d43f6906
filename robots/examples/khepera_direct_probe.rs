//! Why Experiment 1 (direct control, seed §7) shows no decline in collisions: probes of what
//! eq. (3) rewards per 300 ms period and of how much of it selection can see.
//!
//! `cargo run --release -p evojit-robots --example khepera_direct_probe -- FILE.toml MODE [ARGS]`
//! with FILE the shipped `robots/experiments/khepera-direct.toml` (or a copy with `[gp]` or
//! `[robot]` changed). Modes:
//!
//! * `shipped MINUTES SEEDS`: the experiment itself (`DirectExperiment`), seeds 1..=SEEDS.
//! * `loop MINUTES SEEDS [VARIANT...]`: the same loop rebuilt here, so that it can be varied;
//!   with no variant it is the shipped loop exactly (same collisions, same track, seed for
//!   seed). Variants: `fair` (the four competitors of a tournament each score their period
//!   from the state the tournament started in, on a copy of the world, while the robot still
//!   moves under each in turn: stochastic sampling without its noise, possible only in a
//!   simulator), `hold=K` (an evaluation drives K periods, scored by their mean fitness),
//!   `clamp` (outputs map to levels by clamping instead of `v mod 16`), `zero` (output 0
//!   means stop instead of full reverse: `level_of(v + 7)`, so that a program that never
//!   writes a motor register leaves it still), `shift=N` (the
//!   programs read s_i >> N).
//!   Both print, per seed and on average, collisions per minute, the commanded forward speed
//!   (fraction of top speed), the share of periods standing still and the mean eq. (3)
//!   fitness per period, in the first and the last 10 simulated minutes.
//! * `sample MINUTES`: the states the shipped loop visits in its first MINUTES on seeds 1..=3,
//!   and from each of them one period of fixed controllers (hand-written ones, the
//!   one-period greedy oracle over all 256 actions, random programs of the initial
//!   population): their mean and spread of fitness, collision onsets, and how often each
//!   beats "always forward" when both drive from the same state and from independent ones.

use std::sync::{Arc, Mutex};

use evojit_engine::objective::FnObjective;
use evojit_engine::{Cases, Evaluator, Evolution, MachineSpec, Program};
use evojit_robots::backend;
use evojit_robots::khepera::config::{ControlConfig as DirectConfig, ExperimentConfig};
use evojit_robots::khepera::control::{self as direct, ControlExperiment as DirectExperiment};
use evojit_robots::khepera::run::KheperaRun as _;
use evojit_robots::khepera::track::Sample;
use evojit_robots::khepera::{self, level_of};
use evojit_sim::{RobotId, World, khepera as kh};

mod reactive;

/// How the rebuilt loop departs from the shipped one.
#[derive(Clone, Copy, Debug, Default)]
struct Variant {
    fair: bool,
    hold: usize,
    clamp: bool,
    zero: bool,
    shift: u32,
}

impl Variant {
    fn parse(args: &[String]) -> anyhow::Result<Variant> {
        let mut v = Variant { hold: 1, ..Variant::default() };
        for a in args {
            match a.split_once('=') {
                None if a == "fair" => v.fair = true,
                None if a == "clamp" => v.clamp = true,
                None if a == "zero" => v.zero = true,
                Some(("hold", k)) => v.hold = k.parse()?,
                Some(("shift", n)) => v.shift = n.parse()?,
                _ => anyhow::bail!("unknown variant {a}: fair, clamp, zero, hold=K, shift=N"),
            }
        }
        anyhow::ensure!(v.hold >= 1 && v.shift < 10, "hold must be >= 1, shift < 10");
        Ok(v)
    }
}

/// A program as a controller, with the variant's input scale and output map.
struct Brain {
    machine: MachineSpec,
    eval: Arc<dyn Evaluator<i32>>,
    variant: Variant,
}

impl Brain {
    fn new(cfg: &DirectConfig, variant: Variant) -> Brain {
        Brain {
            machine: direct::machine(),
            eval: backend::evaluator::<i32>(cfg.run.backend),
            variant,
        }
    }

    fn act(&self, program: &Program, s: &[u16; 8]) -> (i8, i8) {
        let shift = self.variant.shift;
        let cases = Cases::new(s.iter().map(|&v| vec![(v >> shift) as i32]).collect(), Vec::new())
            .expect("one case");
        let out = self.eval.predict(&self.machine, program, &cases);
        let get = |o: usize| out.get(o).and_then(|c| c.first()).copied().unwrap_or(0);
        let map = |v: i32| {
            if self.variant.clamp {
                v.clamp(kh::MIN_LEVEL as i32, kh::MAX_LEVEL as i32) as i8
            } else if self.variant.zero {
                level_of(v.wrapping_add(7))
            } else {
                level_of(v)
            }
        };
        (map(get(0)), map(get(1)))
    }
}

/// The robot in its world, as `direct::DirectSim` keeps it.
#[derive(Clone)]
struct Bot {
    world: World,
    id: RobotId,
    ir: [u16; 8],
}

impl Bot {
    /// One period under `m`; returns eq. (3) of it (sensors read after the period).
    fn step(&mut self, cfg: &DirectConfig, m: (i8, i8)) -> i32 {
        self.world.control_step(self.id, m.0, m.1, kh::CONTROL_PERIOD);
        self.ir = self.world.read_ir(self.id);
        khepera::fitness(&cfg.fitness, m.0, m.1, &self.ir)
    }

    fn sample(&self, m: (i8, i8)) -> Sample {
        Sample::of(&self.world, self.id, m, self.ir)
    }
}

fn new_bot(cfg: &DirectConfig, seed: u64) -> anyhow::Result<Bot> {
    let (mut world, id) = khepera::new_world(&cfg.arena, &cfg.robot, seed)?;
    let ir = world.read_ir(id);
    Ok(Bot { world, id, ir })
}

/// The shipped loop rebuilt: `visit` sees the robot before every driven period.
fn run_loop(
    cfg: &DirectConfig,
    seed: u64,
    minutes: f64,
    variant: Variant,
    mut visit: impl FnMut(&Bot) + Send,
) -> anyhow::Result<Vec<Sample>> {
    let brain = Brain::new(cfg, variant);
    let mut evo = Evolution::new(cfg.gp.clone(), direct::machine(), seed ^ 0x6469_7265_6374)?;
    let competitors = cfg.gp.tournament_size * cfg.gp.effective_batch();
    let bot = new_bot(cfg, seed)?;
    let state = Mutex::new((bot, Vec::<Sample>::new(), &mut visit));
    while state.lock().expect("one thread").0.world.time() < minutes * 60.0 {
        let objective = FnObjective {
            f: |progs: &[&Program]| {
                if progs.len() != competitors {
                    return vec![f64::NAN; progs.len()];
                }
                let mut guard = state.lock().expect("one thread");
                let (bot, track, visit) = &mut *guard;
                let start = variant.fair.then(|| bot.clone());
                progs
                    .iter()
                    .map(|p| {
                        let mut real = 0i64;
                        for _ in 0..variant.hold {
                            visit(bot);
                            let m = brain.act(p, &bot.ir);
                            real += bot.step(cfg, m) as i64;
                            track.push(bot.sample(m));
                        }
                        let score = match &start {
                            None => real,
                            Some(s) => {
                                let mut b = s.clone();
                                (0..variant.hold)
                                    .map(|_| b.step(cfg, brain.act(p, &b.ir)) as i64)
                                    .sum()
                            }
                        };
                        -(score as f64) / variant.hold as f64
                    })
                    .collect()
            },
            stationary: false,
        };
        evo.step(&objective);
    }
    Ok(state.into_inner().expect("one thread").1)
}

/// Behaviour over `[from, to)` simulated minutes of a track.
#[derive(Clone, Copy, Default)]
struct Stats {
    collisions_per_min: f64,
    forward: f64,
    still: f64,
    fitness: f64,
}

fn stats(cfg: &DirectConfig, track: &[Sample], from: f64, to: f64) -> Stats {
    let (a, b) = (
        track.partition_point(|s| s.t <= from * 60.0),
        track.partition_point(|s| s.t <= to * 60.0),
    );
    let w = &track[a..b];
    if w.is_empty() {
        return Stats::default();
    }
    let before = if a == 0 { 0 } else { track[a - 1].collisions };
    let n = w.len() as f64;
    let minutes = (w[w.len() - 1].t - if a == 0 { 0.0 } else { track[a - 1].t }) / 60.0;
    Stats {
        collisions_per_min: (w[w.len() - 1].collisions - before) as f64 / minutes,
        forward: w.iter().map(|s| (s.m[0] + s.m[1]) as f64).sum::<f64>()
            / (2.0 * kh::MAX_LEVEL as f64 * n),
        still: w.iter().filter(|s| s.m == [0, 0]).count() as f64 / n,
        fitness: w
            .iter()
            .map(|s| khepera::fitness(&cfg.fitness, s.m[0], s.m[1], &s.ir) as f64)
            .sum::<f64>()
            / n,
    }
}

fn report(cfg: &DirectConfig, runs: &[Vec<Sample>], minutes: f64) {
    let window = 10.0f64.min(minutes / 2.0);
    let mut sums = [Stats::default(); 2];
    for (i, track) in runs.iter().enumerate() {
        let halves = [stats(cfg, track, 0.0, window), stats(cfg, track, minutes - window, minutes)];
        for (sum, h) in sums.iter_mut().zip(&halves) {
            sum.collisions_per_min += h.collisions_per_min;
            sum.forward += h.forward;
            sum.still += h.still;
            sum.fitness += h.fitness;
        }
        let [f, l] = halves;
        println!(
            "seed {}: collisions/min {:.2} -> {:.2}  forward {:.2} -> {:.2}  still {:.2} -> {:.2}  fitness {:.0} -> {:.0}",
            i + 1,
            f.collisions_per_min,
            l.collisions_per_min,
            f.forward,
            l.forward,
            f.still,
            l.still,
            f.fitness,
            l.fitness
        );
    }
    let n = runs.len() as f64;
    let [f, l] = sums;
    println!(
        "mean, first {window} min -> last {window} min: collisions/min {:.2} -> {:.2}  forward {:.2} -> {:.2}  still {:.2} -> {:.2}  fitness {:.0} -> {:.0}",
        f.collisions_per_min / n,
        l.collisions_per_min / n,
        f.forward / n,
        l.forward / n,
        f.still / n,
        l.still / n,
        f.fitness / n,
        l.fitness / n
    );
}

/// (fitness, collision onset) of one period per state.
type Periods = Vec<(f64, bool)>;

/// A controller's name, its periods and the actions it chose.
type Row = (String, Periods, Vec<(i8, i8)>);

/// One period of a controller from each state.
fn from_states(
    cfg: &DirectConfig,
    states: &[Bot],
    mut act: impl FnMut(&Bot) -> (i8, i8),
) -> Periods {
    states
        .iter()
        .map(|s| {
            let m = act(s);
            let mut b = s.clone();
            let before = b.world.collisions(b.id);
            let f = b.step(cfg, m) as f64;
            (f, b.world.collisions(b.id) > before)
        })
        .collect()
}

/// P(x > y) + P(x = y)/2 over `pairs` of indices.
fn beats(x: &[(f64, bool)], y: &[(f64, bool)], pairs: impl Iterator<Item = (usize, usize)>) -> f64 {
    let (mut win, mut n) = (0.0, 0.0);
    for (i, j) in pairs {
        win += if x[i].0 > y[j].0 {
            1.0
        } else if x[i].0 == y[j].0 {
            0.5
        } else {
            0.0
        };
        n += 1.0;
    }
    win / n
}

fn sample(cfg: &DirectConfig, minutes: f64) -> anyhow::Result<()> {
    let mut states = Vec::new();
    for seed in 1..=3 {
        let mut k = 0u64;
        run_loop(cfg, seed, minutes, Variant { hold: 1, ..Variant::default() }, |b| {
            // Every 3rd period: 600 states per simulated 10 minutes and seed.
            if k.is_multiple_of(3) {
                states.push(b.clone());
            }
            k += 1;
        })?;
    }
    let n = states.len();
    let near = states.iter().filter(|b| b.ir.iter().any(|&v| v >= 100)).count();
    println!(
        "{n} visited states; {near} ({:.0} %) with a sensor >= 100",
        100.0 * near as f64 / n as f64
    );
    let mut rows: Vec<Row> = Vec::new();
    for (name, p) in reactive::POLICIES {
        let acts: Vec<_> = states.iter().map(|b| p(&b.ir)).collect();
        let mut i = 0;
        rows.push((
            name.into(),
            from_states(cfg, &states, |_| {
                i += 1;
                acts[i - 1]
            }),
            acts,
        ));
    }
    // The one-period greedy oracle: the best of all 256 actions on a copy of the world.
    let oracle: Vec<(i8, i8)> = states
        .iter()
        .map(|b| {
            let mut best = (i32::MIN, (0, 0));
            for a in 0..kh::NUM_ACTIONS {
                let m = kh::action_to_levels(a).expect("in range");
                let f = b.clone().step(cfg, m);
                if f > best.0 {
                    best = (f, m);
                }
            }
            best.1
        })
        .collect();
    let mut i = 0;
    rows.push((
        "greedy oracle (256 actions)".into(),
        from_states(cfg, &states, |_| {
            i += 1;
            oracle[i - 1]
        }),
        oracle,
    ));
    // Ten members of an initial population, pooled.
    let brain = Brain::new(cfg, Variant { hold: 1, ..Variant::default() });
    let evo = Evolution::new(cfg.gp.clone(), direct::machine(), 7)?;
    let (mut pooled, mut pooled_acts) = (Vec::new(), Vec::new());
    for p in evo.population().iter().take(10) {
        let acts: Vec<_> = states.iter().map(|b| brain.act(p, &b.ir)).collect();
        let mut i = 0;
        pooled.extend(from_states(cfg, &states, |_| {
            i += 1;
            acts[i - 1]
        }));
        pooled_acts.extend(acts);
    }
    let forward = rows[0].1.clone();
    println!(
        "{:<28} {:>8} {:>8} {:>10} {:>9} {:>9} {:>8}",
        "controller", "mean f", "sd f", "onsets/1k", "P>fwd same", "P>fwd indep", "forward"
    );
    let print = |name: &str, f: &[(f64, bool)], acts: &[(i8, i8)]| {
        let m = f.len() as f64;
        let mean = f.iter().map(|x| x.0).sum::<f64>() / m;
        let sd = (f.iter().map(|x| (x.0 - mean).powi(2)).sum::<f64>() / m).sqrt();
        let onsets = 1000.0 * f.iter().filter(|x| x.1).count() as f64 / m;
        let same = beats(f, &forward, (0..f.len()).map(|i| (i, i % n)));
        // Independent: the other state a third of the sample away (a different stretch of run).
        let indep = beats(f, &forward, (0..f.len()).map(|i| (i, (i + n / 3) % n)));
        let fwd =
            acts.iter().map(|a| (a.0 + a.1) as f64).sum::<f64>() / (2.0 * kh::MAX_LEVEL as f64 * m);
        println!(
            "{name:<28} {mean:>8.0} {sd:>8.0} {onsets:>10.1} {same:>9.2} {indep:>9.2} {fwd:>8.2}"
        );
    };
    for (name, f, acts) in &rows {
        print(name, f, acts);
    }
    print("random programs (10)", &pooled, &pooled_acts);
    // How much of a period's fitness is the state's, how much the controller's.
    let all: Vec<&Vec<(f64, bool)>> = rows.iter().map(|r| &r.1).collect();
    let k = all.len() as f64;
    let grand = all.iter().flat_map(|r| r.iter()).map(|x| x.0).sum::<f64>() / (k * n as f64);
    let total = all.iter().flat_map(|r| r.iter()).map(|x| (x.0 - grand).powi(2)).sum::<f64>();
    let within: f64 = (0..n)
        .map(|i| {
            let mu = all.iter().map(|r| r[i].0).sum::<f64>() / k;
            all.iter().map(|r| (r[i].0 - mu).powi(2)).sum::<f64>()
        })
        .sum();
    println!(
        "share of the variance of a period's fitness (the controllers above) explained by the state: {:.2}",
        1.0 - within / total
    );
    let gap = |a: &[(f64, bool)], b: &[(f64, bool)], only_near: bool| {
        let idx: Vec<usize> =
            (0..n).filter(|&i| !only_near || states[i].ir.iter().any(|&v| v >= 100)).collect();
        idx.iter().map(|&i| a[i].0 - b[i].0).sum::<f64>() / idx.len().max(1) as f64
    };
    let (oracle_f, spin_f) = (&rows[rows.len() - 1].1, &rows[4].1);
    println!(
        "mean gain over always forward, same state: greedy oracle {:.0} (near walls {:.0}), spin away {:.0} (near walls {:.0})",
        gap(oracle_f, &forward, false),
        gap(oracle_f, &forward, true),
        gap(spin_f, &forward, false),
        gap(spin_f, &forward, true)
    );
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(
        args.len() >= 4,
        "usage: khepera_direct_probe FILE.toml shipped|loop|sample MINUTES [SEEDS] [VARIANT...]"
    );
    let ExperimentConfig::Direct(cfg) = ExperimentConfig::load(std::path::Path::new(&args[1]))
        .map_err(|e| anyhow::anyhow!("{e}"))?
    else {
        anyhow::bail!("{} is not a khepera-direct experiment", args[1]);
    };
    let minutes: f64 = args[3].parse()?;
    anyhow::ensure!(minutes > 0.0, "MINUTES must be positive");
    let seeds: u64 = args.get(4).map_or(Ok(4), |s| s.parse())?;
    match args[2].as_str() {
        "shipped" => {
            let mut runs = Vec::new();
            for seed in 1..=seeds {
                let mut c = cfg.clone();
                c.run.seed = seed;
                c.run.record_every_periods = 1;
                let mut exp = DirectExperiment::new(c)?;
                while exp.sim_seconds() < minutes * 60.0 {
                    exp.advance()?;
                }
                runs.push(exp.track().to_vec());
            }
            report(&cfg, &runs, minutes);
        }
        "loop" => {
            let variant = Variant::parse(&args[5.min(args.len())..])?;
            let mut runs = Vec::new();
            for seed in 1..=seeds {
                runs.push(run_loop(&cfg, seed, minutes, variant, |_| {})?);
            }
            report(&cfg, &runs, minutes);
        }
        "sample" => sample(&cfg, minutes)?,
        m => anyhow::bail!("unknown mode {m}: shipped, loop, sample"),
    }
    Ok(())
}
