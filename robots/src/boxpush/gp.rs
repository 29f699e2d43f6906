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
use evojit_engine::tree::{Node, PrimitiveSet, Tree, TreeEvolution, TreeObjective, TreeState};
use evojit_jit::tree::ControlCompiler;
use evojit_jit::tree::control::CompiledControl;
use evojit_sim::boxpush::{IdealSim, Move, Scene, StartSpec};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::config::GpSection;
use super::memo::{Situated, StepMemo};
use super::trie::TrialTrie;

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
    #[inline]
    fn sense(&self, sensor: usize) -> usize {
        match sensor {
            0 => usize::from(!self.sim.box_ahead()),
            1 => self.sim.box_coarse(),
            _ => self.sim.goal_coarse(),
        }
    }
    #[inline]
    fn act(&mut self, action: usize, _node: usize) {
        self.sim.act(IDEAL_ACTIONS[action]);
    }
    #[inline]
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

/// A call's programs, ready to run in any [`World`].
enum Programs<'a> {
    Interp(&'a PrimitiveSet, &'a [&'a Tree]),
    /// A tree the table cannot hold (none is known: it checks what the interpreter checks)
    /// is interpreted.
    Flat(&'a PrimitiveSet, &'a [&'a Tree], Vec<Option<FlatControl>>),
    /// The compiled programs and their numbers of action leaves (the compiler numbers
    /// one action per leaf).
    Jit(Vec<Arc<CompiledControl>>, Vec<usize>),
}

impl Programs<'_> {
    fn len(&self) -> usize {
        match self {
            Programs::Interp(_, t) | Programs::Flat(_, t, _) => t.len(),
            Programs::Jit(p, _) => p.len(),
        }
    }

    /// Runs program `k` for one trial; returns its steps.
    #[inline]
    fn run<W: World>(&self, k: usize, w: &mut W, max: usize) -> usize {
        match self {
            Programs::Interp(set, t) => control::run_trial(t[k], set, w, max).unwrap_or(max),
            Programs::Flat(set, t, f) => match &f[k] {
                Some(f) => f.run_trial(w, max),
                None => control::run_trial(t[k], set, w, max).unwrap_or(max),
            },
            Programs::Jit(p, _) => p[k].run_trial(w, max),
        }
    }

    /// [`Programs::run`] through `memo`, which holds program `k`'s transitions (the
    /// interpreter, the reference, has no step function and runs plainly).
    #[inline]
    fn run_memo<W: Situated>(&self, k: usize, memo: &mut StepMemo, w: &mut W, max: usize) -> usize {
        match self {
            Programs::Flat(_, _, f) if f[k].is_some() => {
                let f = f[k].as_ref().expect("checked");
                memo.run_trial(
                    f.actions(),
                    |s, o| f.step(s, |i| usize::from(o[i])),
                    |s| f.action(s),
                    w,
                    max,
                )
            }
            Programs::Jit(p, actions) => {
                let p = &p[k];
                memo.run_trial(
                    actions[k],
                    |s, o| p.step(s, &[u32::from(o[0]), u32::from(o[1]), u32::from(o[2])]),
                    |s| p.action(s),
                    w,
                    max,
                )
            }
            _ => self.run(k, w, max),
        }
    }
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

    /// (mean error, success share) of every tree over `starts`, in order: with
    /// `section.share_trials` through one [`TrialTrie`] per start ([`shared_trials`]), else
    /// one plain simulator per tree ([`score_with`]); the results are the same (tested).
    pub fn score(
        &self,
        section: &GpSection,
        set: &PrimitiveSet,
        trees: &[&Tree],
        starts: &[Scene],
    ) -> Vec<(f64, f64)> {
        let progs = match self {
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
                    Ok(compiled) => {
                        let mut next: HashMap<Tree, Arc<CompiledControl>> = fresh
                            .iter()
                            .zip(compiled)
                            .map(|(t, p)| ((*t).clone(), Arc::new(p)))
                            .collect();
                        for t in trees {
                            if let Some((k, v)) = cache.remove_entry(*t) {
                                next.insert(k, v);
                            }
                        }
                        let progs = trees.iter().map(|t| next[*t].clone()).collect();
                        *cache = next;
                        let leaves = trees
                            .iter()
                            .map(|t| t.nodes.iter().filter(|n| matches!(n, Node::Term(_))).count())
                            .collect();
                        Programs::Jit(progs, leaves)
                    }
                    // Code that cannot be compiled is interpreted (the reference semantics).
                    Err(_) => Programs::Interp(set, trees),
                }
            }
            Runner::Interp => Programs::Interp(set, trees),
            Runner::Flat => Programs::Flat(
                set,
                trees,
                trees.par_iter().map(|t| FlatControl::new(t, set).ok()).collect(),
            ),
        };
        if section.share_trials {
            shared_trials(section, starts, &progs)
        } else {
            let max = section.max_steps;
            (0..progs.len())
                .into_par_iter()
                .map(|k| score_with(section, starts, |w| progs.run(k, w, max)))
                .collect()
        }
    }
}

thread_local! {
    /// Each thread's tries of earlier calls, for their allocations.
    static POOL: std::cell::RefCell<Vec<TrialTrie>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Starts per task of [`shared_trials`].
const START_BLOCK: usize = 10;

/// Every program over `starts`, one [`TrialTrie`] per start. Returns (mean error, success
/// share) per program, summed over the starts in order as [`score_with`] sums them.
fn shared_trials(section: &GpSection, starts: &[Scene], progs: &Programs) -> Vec<(f64, f64)> {
    let n = progs.len();
    if starts.is_empty() {
        return vec![(0.0, 0.0); n];
    }
    // Blocks of starts, each block's programs in the outer loop: a program's tables stay in
    // cache over a block's trials, and the block's tries over its programs (one start per
    // task, all programs in turn, reloads every program's tables from memory 100 times and
    // measured slower than no sharing at all).
    let per_start: Vec<Vec<(f64, bool)>> = starts
        .par_chunks(START_BLOCK)
        .flat_map_iter(|block| {
            let mut pooled = POOL.with_borrow_mut(|pool| {
                let keep = pool.len().saturating_sub(block.len());
                pool.split_off(keep)
            });
            let mut tries: Vec<(TrialTrie, f64)> = block
                .iter()
                .map(|s| {
                    let mut t = match pooled.pop() {
                        Some(mut t) => {
                            t.restart(section, *s);
                            t
                        }
                        None => TrialTrie::new(section, *s),
                    };
                    let d0 = t.outcome(0).1;
                    (t, d0)
                })
                .collect();
            let mut out: Vec<Vec<(f64, bool)>> =
                block.iter().map(|_| Vec::with_capacity(n)).collect();
            let mut memo = StepMemo::default();
            for k in 0..n {
                memo.clear();
                for ((trie, d0), res) in tries.iter_mut().zip(&mut out) {
                    let mut w = trie.walk();
                    let steps = progs.run_memo(k, &mut memo, &mut w, section.max_steps);
                    let end = w.node;
                    let (ok, d) = trie.outcome(end);
                    res.push((trial_error(ok, steps, section.max_steps, *d0, d), ok));
                }
            }
            POOL.with_borrow_mut(|pool| pool.extend(tries.into_iter().map(|(t, _)| t)));
            out
        })
        .collect();
    (0..n)
        .map(|k| {
            let (mut err, mut reached) = (0.0, 0usize);
            for trials in &per_start {
                err += trials[k].0;
                reached += usize::from(trials[k].1);
            }
            (err / starts.len() as f64, reached as f64 / starts.len() as f64)
        })
        .collect()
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
        let penalty = self.section.size_penalty;
        slot.into_iter()
            .zip(trees)
            .map(
                |(k, t)| {
                    if penalty > 0.0 { scores[k].0 + penalty * t.len() as f64 } else { scores[k].0 }
                },
            )
            .collect()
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
