//! The GP stage (seed 001 §2.2.2): box-pushing control programs evolved in the ideal
//! simulator, 100 random starts per evaluation, redrawn every generation.
//!
//! Fitness (an error, lower is better; the seeds cite their formula from an earlier paper, so
//! this one is ours, in its spirit): the mean over the trials of
//! `steps / max_steps` for a trial that reached the goal (in `[0, 1)`: fewer steps is
//! better), and `1 + d_end / (d_start + d_end)` for one that did not (in `[1, 2)`: any
//! success beats any failure; among failures, ending nearer the goal than the box started is
//! better), with `d` the box-goal centre distance.
//!
//! Evaluation goes through the configured backend: the reference interpreter
//! (`engine::tree::control::run_trial`) or the control-program JIT (`jit::tree::control`),
//! one program per rayon task; identical trees of a generation are scored once. The starts
//! come from their own stream (seed, generation), so results do not depend on the thread
//! count.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use evojit_engine::BackendKind;
use evojit_engine::tree::control::{self, World};
use evojit_engine::tree::flat::FlatControl;
use evojit_engine::tree::{PrimitiveSet, Tree, TreeEvolution, TreeObjective, TreeState};
use evojit_jit::tree::ControlCompiler;
use evojit_jit::tree::control::CompiledControl;
use evojit_sim::boxpush::view::coarse;
use evojit_sim::boxpush::{IdealSim, Move, Scene, StartSpec};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::config::GpSection;

/// The GP's three actions in the ideal simulator, in the set's terminal order.
pub const IDEAL_ACTIONS: [Move; 3] = [Move::FORWARD, Move::TURN_LEFT, Move::TURN_RIGHT];

/// The ideal simulator as a control program's [`World`]: sensor 0 is `if_box_ahead` (outcome
/// 0 runs the first argument: the box is ahead), 1 `box_where`, 2 `goal_where` (six classes).
pub struct IdealWorld {
    pub sim: IdealSim,
    /// The trial also ends (failed) after this many moves without moving the box (0: never).
    pub idle_limit: usize,
}

impl World for IdealWorld {
    fn sense(&self, sensor: usize) -> usize {
        match sensor {
            0 => usize::from(!self.sim.box_ahead()),
            1 => coarse(self.sim.box_seen()),
            _ => coarse(self.sim.goal_seen()),
        }
    }
    fn act(&mut self, action: usize, _node: usize) {
        self.sim.act(IDEAL_ACTIONS[action]);
    }
    fn done(&self) -> bool {
        self.sim.reached() || (self.idle_limit > 0 && self.sim.idle() >= self.idle_limit)
    }
}

/// One trial's error (see the module doc).
pub fn trial_error(reached: bool, steps: usize, max_steps: usize, d_start: f64, d_end: f64) -> f64 {
    if reached {
        steps as f64 / max_steps as f64
    } else {
        1.0 + d_end / (d_start + d_end).max(1e-12)
    }
}

/// A stream for purpose `tag` (a generation, the fresh test, a situation) of run `seed`.
pub fn stream(seed: u64, tag: u64) -> Xoshiro256PlusPlus {
    // SplitMix64 of the pair: unrelated streams for nearby seeds and tags.
    let mut z = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ tag.wrapping_add(0x632B_E59B_D9B4_E019);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Xoshiro256PlusPlus::seed_from_u64(z ^ (z >> 31))
}

/// The stream tag of the final fresh test.
pub const FRESH: u64 = u64::MAX;

/// `n` random starting scenes.
pub fn starts(spec: &StartSpec, seed: u64, tag: u64, n: usize) -> Vec<Scene> {
    let mut rng = stream(seed, tag);
    (0..n).map(|_| spec.draw(&mut rng)).collect()
}

/// Trials of one program: returns (mean error, share of trials that reached the goal).
pub fn score_with(
    section: &GpSection,
    starts: &[Scene],
    mut run: impl FnMut(&mut IdealWorld) -> usize,
) -> (f64, f64) {
    let Some(first) = starts.first() else { return (0.0, 0.0) };
    let mut w =
        IdealWorld { sim: IdealSim::new(&section.world, *first), idle_limit: section.idle_limit };
    let (mut err, mut reached) = (0.0, 0usize);
    for s in starts {
        w.sim.reset(*s);
        let d0 = w.sim.box_goal_distance();
        let steps = run(&mut w);
        let ok = w.sim.reached();
        reached += usize::from(ok);
        err += trial_error(ok, steps, section.max_steps, d0, w.sim.box_goal_distance());
    }
    (err / starts.len() as f64, reached as f64 / starts.len() as f64)
}

/// How programs are run: the interpreter, or the JIT with its compiler.
pub enum Runner {
    /// The reference interpreter.
    Interp,
    /// The table-driven state machine (`engine::tree::flat`): the JIT's control flow as
    /// data, built in linear time.
    Flat,
    /// The compiler and the programs of the last call, kept for the trees that come back
    /// (elites, copies): compiling costs more than a generation's trials of one program.
    Jit(ControlCompiler, Mutex<HashMap<Tree, Arc<CompiledControl>>>),
}

impl Runner {
    /// The runner of a configured backend. `auto` is the flattened state machine: a program
    /// runs a few thousand steps per generation, less than compiling it costs (measured in
    /// docs/gprl.md).
    pub fn new(kind: BackendKind) -> Runner {
        match kind {
            BackendKind::Interp => Runner::Interp,
            BackendKind::Auto => Runner::Flat,
            BackendKind::Jit => {
                ControlCompiler::new().map_or(Runner::Flat, |c| Runner::Jit(c, Mutex::default()))
            }
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Runner::Interp => "interp",
            Runner::Flat => "auto (flat)",
            Runner::Jit(..) => "jit",
        }
    }

    /// (mean error, success share) of every tree over `starts`, in order.
    pub fn score(
        &self,
        section: &GpSection,
        set: &PrimitiveSet,
        trees: &[&Tree],
        starts: &[Scene],
    ) -> Vec<(f64, f64)> {
        let max = section.max_steps;
        let interp = |t: &&Tree| {
            score_with(section, starts, |w| control::run_trial(t, set, w, max).unwrap_or(max))
        };
        match self {
            Runner::Jit(c, cache) => {
                let mut cache = cache.lock().unwrap_or_else(|e| e.into_inner());
                let fresh: Vec<&Tree> = {
                    let mut seen = std::collections::HashSet::new();
                    trees
                        .iter()
                        .copied()
                        .filter(|t| !cache.contains_key(*t) && seen.insert(*t))
                        .collect()
                };
                match c.compile_batch(set, &fresh) {
                    Ok(progs) => {
                        let mut next: HashMap<Tree, Arc<CompiledControl>> = fresh
                            .iter()
                            .zip(progs)
                            .map(|(t, p)| ((*t).clone(), Arc::new(p)))
                            .collect();
                        for t in trees {
                            if let Some((k, v)) = cache.remove_entry(*t) {
                                next.insert(k, v);
                            }
                        }
                        let progs: Vec<&Arc<CompiledControl>> =
                            trees.iter().map(|t| &next[*t]).collect();
                        let out = progs
                            .par_iter()
                            .map(|p| score_with(section, starts, |w| p.run_trial(w, max)))
                            .collect();
                        *cache = next;
                        out
                    }
                    // Code that cannot be compiled is interpreted (the reference semantics).
                    Err(_) => trees.par_iter().map(interp).collect(),
                }
            }
            Runner::Interp => trees.par_iter().map(interp).collect(),
            Runner::Flat => trees
                .par_iter()
                .map(|t| match FlatControl::new(t, set) {
                    Ok(f) => score_with(section, starts, |w| f.run_trial(w, max)),
                    Err(_) => interp(t),
                })
                .collect(),
        }
    }
}

/// The objective of one generation: its starts and the runner.
pub struct Objective<'a> {
    pub section: &'a GpSection,
    pub starts: Vec<Scene>,
    pub runner: &'a Runner,
}

impl TreeObjective for Objective<'_> {
    fn errors(&self, set: &PrimitiveSet, trees: &[&Tree]) -> Vec<f64> {
        // Identical trees (copies from failed crossovers, elites) are scored once.
        let mut first: HashMap<&Tree, usize> = HashMap::with_capacity(trees.len());
        let mut unique: Vec<&Tree> = Vec::with_capacity(trees.len());
        let slot: Vec<usize> = trees
            .iter()
            .map(|t| {
                *first.entry(*t).or_insert_with(|| {
                    unique.push(*t);
                    unique.len() - 1
                })
            })
            .collect();
        let scores = self.runner.score(self.section, set, &unique, &self.starts);
        slot.into_iter().map(|k| scores[k].0).collect()
    }
}

/// The checkpointed state of a GP stage.
#[derive(Serialize, Deserialize)]
struct StageState {
    evolution: TreeState,
    seconds: f64,
}

/// A running GP stage.
pub struct GpStage {
    pub section: GpSection,
    pub seed: u64,
    pub evo: TreeEvolution,
    pub runner: Runner,
    /// Wall seconds spent evolving (creation and generations), across resumes.
    pub seconds: f64,
}

impl GpStage {
    /// The initial population, scored on generation 0's starts.
    pub fn new(section: &GpSection, seed: u64) -> anyhow::Result<GpStage> {
        let t = Instant::now();
        let runner = Runner::new(section.backend);
        let obj = Objective {
            section,
            starts: starts(&section.start, seed, 0, section.trials),
            runner: &runner,
        };
        let evo = TreeEvolution::new(section.tree.clone(), PrimitiveSet::box_pushing(), seed, &obj)
            .map_err(|e| anyhow::anyhow!("gp.{e}"))?;
        Ok(GpStage {
            section: section.clone(),
            seed,
            evo,
            runner,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    pub fn generation(&self) -> usize {
        self.evo.generation
    }

    pub fn done(&self) -> bool {
        self.evo.generation >= self.section.generations
    }

    /// One generation on freshly drawn starts; returns its log record.
    pub fn step(&mut self) -> Json {
        let t = Instant::now();
        let g = self.evo.generation as u64 + 1;
        let obj = Objective {
            section: &self.section,
            starts: starts(&self.section.start, self.seed, g, self.section.trials),
            runner: &self.runner,
        };
        self.evo.step(&obj);
        self.seconds += t.elapsed().as_secs_f64();
        let (best, err) = self.evo.best();
        let (_, reached) = self.runner.score(&self.section, &self.evo.set, &[best], &obj.starts)[0];
        let finite: Vec<f64> = self.evo.errors.iter().copied().filter(|e| e.is_finite()).collect();
        let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
        json!({
            "generation": self.evo.generation,
            "best": err,
            "mean": mean,
            "best_size": best.len(),
            "best_reached": reached,
        })
    }

    /// The best program and its error.
    pub fn best(&self) -> (&Tree, f64) {
        self.evo.best()
    }

    /// Share of `n` fresh random trials (their own stream) in which `tree` reaches the goal.
    pub fn fresh_success(&self, tree: &Tree, n: usize) -> f64 {
        let s = starts(&self.section.start, self.seed, FRESH, n);
        self.runner.score(&self.section, &self.evo.set, &[tree], &s)[0].1
    }

    pub fn state(&self) -> anyhow::Result<Json> {
        let st = StageState { evolution: self.evo.state(), seconds: self.seconds };
        Ok(serde_json::to_value(st)?)
    }

    pub fn restore(section: &GpSection, seed: u64, state: &Json) -> anyhow::Result<GpStage> {
        let st: StageState = serde_json::from_value(state.clone())?;
        let generation = st.evolution.generation;
        if generation > section.generations {
            anyhow::bail!("gp state at generation {generation} of {}", section.generations);
        }
        let evo = TreeEvolution::from_state(
            section.tree.clone(),
            PrimitiveSet::box_pushing(),
            st.evolution,
        )
        .map_err(|e| anyhow::anyhow!("gp.{e}"))?;
        Ok(GpStage {
            section: section.clone(),
            seed,
            evo,
            runner: Runner::new(section.backend),
            seconds: st.seconds,
        })
    }
}
