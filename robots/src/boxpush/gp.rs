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
use super::memo::{FlatTable, Memoised, StepMemo};
use super::trie::{self, TrialTrie};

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
    /// With every program's transition table and start state when trials are shared
    /// (filled once per program, in parallel, for all blocks of starts).
    Flat(&'a PrimitiveSet, &'a [&'a Tree], Vec<Option<FlatControl>>, Vec<Option<(FlatTable, u32)>>),
    /// The compiled programs and their numbers of action leaves (the compiler numbers
    /// one action per leaf).
    Jit(Vec<Arc<CompiledControl>>, Vec<usize>),
}

impl Programs<'_> {
    fn len(&self) -> usize {
        match self {
            Programs::Interp(_, t) | Programs::Flat(_, t, ..) => t.len(),
            Programs::Jit(p, _) => p.len(),
        }
    }

    /// Runs program `k` for one trial; returns its steps.
    #[inline]
    fn run<W: World>(&self, k: usize, w: &mut W, max: usize) -> usize {
        match self {
            Programs::Interp(set, t) => control::run_trial(t[k], set, w, max).unwrap_or(max),
            Programs::Flat(set, t, f, _) => match &f[k] {
                Some(f) => f.run_trial(w, max),
                None => control::run_trial(t[k], set, w, max).unwrap_or(max),
            },
            Programs::Jit(p, _) => p[k].run_trial(w, max),
        }
    }

    /// Program `k` from the start of every trie ([`trie::run_block`]: interleaved, with
    /// all its transitions in its table when flat, else memoised in `memo`); `ends[j]` =
    /// (steps, end node) of trie `j`. The interpreter, the reference, has no step function
    /// and walks each trie plainly.
    fn run_block(
        &self,
        k: usize,
        tries: &mut [TrialTrie],
        memo: &mut StepMemo,
        max: usize,
        ends: &mut [(usize, u32)],
    ) {
        let flat = match self {
            Programs::Flat(.., tables) => tables.get(k).and_then(Option::as_ref),
            _ => None,
        };
        match (self, flat) {
            (_, Some((table, start))) => trie::run_block(tries, table, *start, max, ends),
            (Programs::Jit(p, actions), _) if memo.start(actions[k]) => {
                let p = &p[k];
                let program = Memoised {
                    memo,
                    step: |s, o: [u8; 3]| {
                        p.step(s, &[u32::from(o[0]), u32::from(o[1]), u32::from(o[2])])
                    },
                    terminal: |s| p.action(s).0,
                };
                trie::run_block(tries, program, 0, max, ends);
            }
            _ => {
                for (t, end) in tries.iter_mut().zip(ends.iter_mut()) {
                    let mut w = t.walk();
                    let steps = self.run(k, &mut w, max);
                    *end = (steps, w.node);
                }
            }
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
            Runner::Flat => {
                let flat: Vec<Option<FlatControl>> =
                    trees.par_iter().map(|t| FlatControl::new(t, set).ok()).collect();
                // A table serves every block of starts: filled once here, not per block.
                let tables = if section.share_trials {
                    flat.par_iter()
                        .map(|f| {
                            let mut table = FlatTable::default();
                            let start = table.load(f.as_ref()?)?;
                            Some((table, start))
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                Programs::Flat(set, trees, flat, tables)
            }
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

/// Starts per task of [`shared_trials`]: four tasks of 100 starts balance two threads, and
/// 25 trials in flight overlap their loads; measured faster than 10 or 20 and as fast as
/// 50 (docs/gprl.md; then with the tables filled per block, now once per call).
const START_BLOCK: usize = 25;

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
    let per_block: Vec<Vec<(f64, bool)>> = starts
        .par_chunks(START_BLOCK)
        .map(|block| {
            let mut tries: Vec<TrialTrie> = POOL.with_borrow_mut(|pool| {
                let keep = pool.len().saturating_sub(block.len());
                pool.split_off(keep)
            });
            tries.truncate(block.len());
            for (j, s) in block.iter().enumerate() {
                match tries.get_mut(j) {
                    Some(t) => t.restart(section, *s),
                    None => tries.push(TrialTrie::new(section, *s)),
                }
            }
            let d0: Vec<f64> = tries.iter_mut().map(|t| t.outcome(0).1).collect();
            // Program-major: entry `k * block.len() + j` is program k's trial from start j.
            let mut out: Vec<(f64, bool)> = Vec::with_capacity(n * block.len());
            let mut ends = vec![(0usize, 0u32); block.len()];
            let mut memo = StepMemo::default();
            for k in 0..n {
                progs.run_block(k, &mut tries, &mut memo, section.max_steps, &mut ends);
                for ((t, &(steps, end)), &d0) in tries.iter_mut().zip(&ends).zip(&d0) {
                    let (ok, d) = t.outcome(end);
                    out.push((trial_error(ok, steps, section.max_steps, d0, d), ok));
                }
            }
            POOL.with_borrow_mut(|pool| pool.extend(tries));
            out
        })
        .collect();
    // Summed over the starts in their order, as `score_with` sums them.
    (0..n)
        .map(|k| {
            let (mut err, mut reached) = (0.0, 0usize);
            for (block, trials) in starts.chunks(START_BLOCK).zip(&per_block) {
                for &(e, ok) in &trials[k * block.len()..(k + 1) * block.len()] {
                    err += e;
                    reached += usize::from(ok);
                }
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
        // Identical trees (copies from failed crossovers, elites) are scored once. The
        // trees are hashed in parallel (hashing every node was a measurable serial part).
        let hasher = std::hash::RandomState::new();
        let keys: Vec<Prehashed> = trees
            .par_iter()
            .map(|t| Prehashed { hash: std::hash::BuildHasher::hash_one(&hasher, t), tree: t })
            .collect();
        let mut first: HashMap<&Prehashed, usize> = HashMap::with_capacity(trees.len());
        let mut unique: Vec<&Tree> = Vec::with_capacity(trees.len());
        let slot: Vec<usize> = keys
            .iter()
            .map(|key| {
                *first.entry(key).or_insert_with(|| {
                    unique.push(key.tree);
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

/// A tree with its hash computed beforehand: hashing it is hashing one number.
struct Prehashed<'a> {
    hash: u64,
    tree: &'a Tree,
}

impl std::hash::Hash for Prehashed<'_> {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        state.write_u64(self.hash);
    }
}

impl PartialEq for Prehashed<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.hash == other.hash && self.tree == other.tree
    }
}

impl Eq for Prehashed<'_> {}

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
        // The JSON of `StageState`, with the population (nearly all of it: one map per
        // node) built in parallel; a checkpoint was the largest serial part of the stage.
        let mut evolution = self.evo.state();
        let population = std::mem::take(&mut evolution.population);
        let mut json = serde_json::to_value(StageState { evolution, seconds: self.seconds })?;
        let trees: Vec<Json> =
            population.par_iter().map(serde_json::to_value).collect::<Result<_, _>>()?;
        json["evolution"]["population"] = Json::Array(trees);
        Ok(json)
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

#[cfg(test)]
mod tests {
    use evojit_engine::tree::Limits;
    use evojit_engine::tree::create::ramped_half_and_half;

    use super::*;
    use crate::boxpush::config::GpConfig;

    fn section(idle_limit: usize, max_steps: usize, turn_deg: f64, share: bool) -> GpSection {
        let c: GpConfig = toml::from_str(include_str!("../../experiments/boxpush-gp.toml"))
            .expect("the shipped file");
        let mut s = c.gp;
        s.idle_limit = idle_limit;
        s.max_steps = max_steps;
        s.world.turn_deg = turn_deg;
        s.share_trials = share;
        s
    }

    /// The shared path (tries, flat tables, memoised JIT steps, interleaved trials; blocks
    /// of starts including a short last one) gives every program the interpreter's
    /// plain per-trial result, bit for bit, in several worlds.
    #[test]
    fn shared_trials_equal_the_plain_interpreter() {
        let set = PrimitiveSet::box_pushing();
        let limits = Limits { max_size: 150, max_depth: 15 };
        let mut reached = 0.0;
        for (seed, idle, max, turn) in [(1, 30, 100, 30.0), (2, 0, 60, 45.0), (3, 5, 7, 20.0)] {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut trees = ramped_half_and_half(&set, &limits, 40, 2, 9, &mut rng);
            trees.push(trees[3].clone());
            let refs: Vec<&Tree> = trees.iter().collect();
            let plain = section(idle, max, turn, false);
            let st = starts(&plain.start, seed, 1, START_BLOCK + 7);
            let want = Runner::Interp.score(&plain, &set, &refs, &st);
            reached += want.iter().map(|w| w.1).sum::<f64>();
            for runner in [Runner::Flat, Runner::new(BackendKind::Jit)] {
                for share in [true, false] {
                    let got = runner.score(&section(idle, max, turn, share), &set, &refs, &st);
                    let name = runner.name();
                    assert_eq!(got, want, "{name} share {share} seed {seed}");
                }
            }
        }
        assert!(reached > 0.0, "some program reaches the goal");
    }
}
