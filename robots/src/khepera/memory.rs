//! Experiment 2: the memory-based world model (seed §8-9, Table 2), as two concurrent
//! processes sharing the memory buffer and the current best model.
//!
//! * Planning ([`PlanSide`], the calling thread): read the 8 sensors, evaluate the best model
//!   g(s0..s7, m1, m2, state) on all 256 actions in one batch and execute the best one (during
//!   childhood, with probability `childhood_noise`, a random action instead, held for
//!   `childhood_hold` periods), wait one
//!   300 ms control period, read the sensors again, compute eq. (3) and store the event. The
//!   chosen action's `next_state` output is the next period's `state` input (eq. 5).
//!   `[memory] horizon` = h > 1 (a departure; 1 is the paper's) stores instead the mean
//!   fitness of the h periods from the action on, so the model predicts where an action
//!   leads, not only its first 300 ms; the planner still re-plans every period.
//! * Learning ([`LearnSide`], a second thread): steady-state GP regression of the fitness
//!   over the buffer (SAE over its events), publishing its best model through an `ArcSwap`.
//!
//! Time modes: `accelerated` (default) hands the learner exactly `tournaments_per_period`
//! tournaments on the buffer as it stood at the start of each period, while the planner
//! simulates that period; the two threads meet at the end of every period (the planner
//! stores its event, the learner its model), so a seed gives the same log whatever the
//! thread count. `realtime` sleeps each period out on the wall clock while the learner
//! runs batch after batch on the newest buffer snapshot.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use arc_swap::ArcSwap;
use evojit_engine::model::Model;
use evojit_engine::objective::Regression;
use evojit_engine::{Evaluator, FitnessSpec, MachineSpec, Program};
use evojit_sim::{RobotId, World, WorldState, khepera};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::buffer::{Buffer, Event, model_inputs, model_outputs};
use super::config::{MemoryExpConfig, TimeMode};
use super::learner::Learner;
use super::planner::{Planner, TieBreak};
use super::run::KheperaRun;
use super::strategy;
use super::track::{self, Sample};
use crate::backend;

/// The planning process's state: the robot, the buffer, the state register.
#[derive(Serialize, Deserialize)]
pub struct PlanState {
    pub world: WorldState,
    pub buffer: Buffer,
    pub state: i32,
    pub ir: [u16; 8],
    #[serde(with = "evojit_engine::exact::rng")]
    pub rng: Xoshiro256PlusPlus,
    pub periods: u64,
    pub track: Vec<Sample>,
    pub logged_collisions: u64,
    pub logged_t: f64,
    /// Childhood noise: the random action being held and for how many more periods.
    pub noise_action: usize,
    pub noise_left: u32,
    /// Events waiting for the rest of their `horizon` fitness values, oldest first.
    #[serde(default)]
    pub pending: VecDeque<Pending>,
    /// Planned periods and their summed tie counts since the last log record.
    #[serde(default)]
    pub planned: u64,
    #[serde(default)]
    pub tied_sum: u64,
    /// Simulated seconds at which the buffer first filled: the end of childhood.
    #[serde(default)]
    pub childhood_end_t: Option<f64>,
}

/// An event whose target is still being accumulated (`[memory] horizon` > 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pending {
    pub event: Event,
    pub sum: i64,
    pub count: u32,
}

/// The learning process's state: the population and its current best model.
#[derive(Serialize, Deserialize)]
pub struct LearnState {
    pub learner: Learner,
    pub best: Program,
    #[serde(with = "evojit_engine::exact::f64_one")]
    pub best_error: f64,
}

pub struct PlanSide {
    pub world: World,
    pub id: RobotId,
    pub s: PlanState,
    pub planner: Planner,
}

pub struct LearnSide {
    pub s: LearnState,
    pub evaluator: Arc<dyn Evaluator<i32>>,
}

pub struct MemoryExperiment {
    pub cfg: MemoryExpConfig,
    pub plan: PlanSide,
    pub learn: LearnSide,
}

pub fn machine() -> MachineSpec {
    MachineSpec::nordin(model_inputs(), model_outputs())
}

impl PlanSide {
    /// Stores a completed event, noting when childhood ends.
    fn store(&mut self, event: Event) {
        self.s.buffer.push(event);
        if !self.s.buffer.in_childhood() && self.s.childhood_end_t.is_none() {
            self.s.childhood_end_t = Some(self.world.time());
        }
    }

    /// One control period with `model`; returns the event completed by it, if any.
    fn period(&mut self, cfg: &MemoryExpConfig, model: &Program) -> Option<Event> {
        let s = self.s.ir;
        let state = self.s.state;
        let ties = TieBreak::new(cfg.memory.ties, &mut self.s.rng);
        let choice = self.planner.choose(model, &s, state, ties);
        self.s.planned += 1;
        self.s.tied_sum += choice.tied as u64;
        let (m, next_state) =
            if self.s.buffer.in_childhood() && self.s.rng.random_bool(cfg.memory.childhood_noise) {
                if self.s.noise_left == 0 {
                    self.s.noise_action = self.s.rng.random_range(0..khepera::NUM_ACTIONS);
                    self.s.noise_left = cfg.memory.childhood_hold;
                }
                self.s.noise_left -= 1;
                let a = self.s.noise_action;
                let (_, next) = self.planner.outputs_for(model, &s, state, a);
                (khepera::action_to_levels(a).expect("in range"), next)
            } else {
                (choice.m, choice.next_state)
            };
        self.world.control_step(self.id, m.0, m.1, khepera::CONTROL_PERIOD);
        let after = self.world.read_ir(self.id);
        let fitness = super::fitness(&cfg.fitness, m.0, m.1, &after);
        self.s.ir = after;
        self.s.state = next_state;
        self.s.periods += 1;
        if self.s.periods.is_multiple_of(cfg.run.record_every_periods as u64) {
            self.s.track.push(Sample::of(&self.world, self.id, m, after));
        }
        complete(
            &mut self.s.pending,
            cfg.memory.horizon,
            Event { s, m: [m.0, m.1], fitness, state },
        )
    }
}

/// Adds `new.fitness` to every pending event and queues `new`; returns the oldest event once
/// it has `horizon` values, its target then being their mean (rounded down). With horizon 1
/// this returns `new` unchanged: the paper's event.
pub fn complete(pending: &mut VecDeque<Pending>, horizon: u32, new: Event) -> Option<Event> {
    let f = new.fitness as i64;
    for p in pending.iter_mut() {
        p.sum += f;
        p.count += 1;
    }
    pending.push_back(Pending { event: new, sum: f, count: 1 });
    if pending.front().is_some_and(|p| p.count >= horizon) {
        let p = pending.pop_front().expect("non-empty");
        let mean = p.sum.div_euclid(p.count as i64);
        return Some(Event { fitness: mean as i32, ..p.event });
    }
    None
}

impl LearnSide {
    /// `tournaments` of learning on `buffer`, then the best model on it.
    fn chunk(&mut self, buffer: &Buffer, tournaments: u64, candidates: usize) {
        if buffer.events.is_empty() {
            return;
        }
        let objective =
            Regression::new(machine(), self.evaluator.clone(), buffer.cases(), FitnessSpec::sae())
                .expect("valid cases");
        self.s.learner.work(&objective, tournaments);
        let (best, error) = self.s.learner.best(&objective, &self.s.best, candidates);
        self.s.best = best;
        self.s.best_error = error;
    }
}

impl MemoryExperiment {
    pub fn new(cfg: MemoryExpConfig) -> anyhow::Result<MemoryExperiment> {
        let seed = cfg.run.seed;
        let (mut world, id) = super::new_world(&cfg.arena, &cfg.robot, seed)?;
        let ir = world.read_ir(id);
        let learner = Learner::new(cfg.gp.clone(), machine(), seed ^ 0x006c_6561_726e_6572)?;
        let best = learner.member(0).clone();
        let s = PlanState {
            world: world.snapshot(),
            buffer: Buffer::new(
                cfg.memory.size,
                cfg.memory.policy,
                cfg.memory.protected,
                cfg.memory.protect,
            ),
            state: 0,
            ir,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x706c_616e),
            periods: 0,
            track: Vec::new(),
            logged_collisions: 0,
            logged_t: 0.0,
            noise_action: 0,
            noise_left: 0,
            pending: VecDeque::new(),
            planned: 0,
            tied_sum: 0,
            childhood_end_t: None,
        };
        let ls = LearnState { learner, best, best_error: f64::INFINITY };
        Ok(Self::assemble(cfg, world, id, s, ls))
    }

    fn assemble(
        cfg: MemoryExpConfig,
        world: World,
        id: RobotId,
        s: PlanState,
        ls: LearnState,
    ) -> MemoryExperiment {
        let evaluator = backend::evaluator::<i32>(cfg.run.backend);
        let planner = Planner { machine: machine(), evaluator: evaluator.clone() };
        MemoryExperiment {
            plan: PlanSide { world, id, s, planner },
            learn: LearnSide { s: ls, evaluator },
            cfg,
        }
    }

    pub fn restore(cfg: MemoryExpConfig, state: &Json) -> anyhow::Result<MemoryExperiment> {
        let plan: PlanState = serde_json::from_value(state["plan"].clone())?;
        let learn: LearnState = serde_json::from_value(state["learn"].clone())?;
        check_restored(&cfg, &plan, &learn)?;
        let world = World::restore(&cfg.arena, &plan.world)?;
        Ok(Self::assemble(cfg, world, RobotId(0), plan, learn))
    }

    fn periods_per_log(&self) -> u64 {
        ((self.cfg.run.log_every_s / khepera::CONTROL_PERIOD).round() as u64).max(1)
    }

    fn run_accelerated(&mut self, n: u64) {
        let cfg = &self.cfg;
        let (plan, learn) = (&mut self.plan, &mut self.learn);
        let model = ArcSwap::from_pointee(learn.s.best.clone());
        let shared = ArcSwap::from_pointee(plan.s.buffer.clone());
        let (tpp, k) = (cfg.memory.tournaments_per_period, cfg.memory.best_candidates);
        std::thread::scope(|sc| {
            let (go_tx, go_rx) = mpsc::channel::<bool>();
            let (done_tx, done_rx) = mpsc::channel::<()>();
            let (model, shared) = (&model, &shared);
            sc.spawn(move || {
                while let Ok(true) = go_rx.recv() {
                    learn.chunk(&shared.load_full(), tpp, k);
                    model.store(Arc::new(learn.s.best.clone()));
                    let _ = done_tx.send(());
                }
            });
            for _ in 0..n {
                let current = model.load_full();
                let _ = go_tx.send(true);
                let event = plan.period(cfg, &current);
                // Handshake: the learner has finished this period's tournaments.
                let _ = done_rx.recv();
                if let Some(event) = event {
                    plan.store(event);
                    shared.store(Arc::new(plan.s.buffer.clone()));
                }
            }
            let _ = go_tx.send(false);
        });
    }

    fn run_realtime(&mut self, n: u64) {
        let cfg = &self.cfg;
        let (plan, learn) = (&mut self.plan, &mut self.learn);
        let model = ArcSwap::from_pointee(learn.s.best.clone());
        let shared = ArcSwap::from_pointee(plan.s.buffer.clone());
        let stop = AtomicBool::new(false);
        let batch = cfg.gp.effective_batch() as u64;
        let k = cfg.memory.best_candidates;
        std::thread::scope(|sc| {
            let (model, shared, stop) = (&model, &shared, &stop);
            sc.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let buffer = shared.load_full();
                    if buffer.events.is_empty() {
                        std::thread::sleep(Duration::from_millis(1));
                        continue;
                    }
                    learn.chunk(&buffer, batch, k);
                    model.store(Arc::new(learn.s.best.clone()));
                }
            });
            for _ in 0..n {
                let start = Instant::now();
                let event = plan.period(cfg, &model.load_full());
                let period = Duration::from_secs_f64(khepera::CONTROL_PERIOD);
                if let Some(rest) = period.checked_sub(start.elapsed()) {
                    std::thread::sleep(rest);
                }
                if let Some(event) = event {
                    plan.store(event);
                    shared.store(Arc::new(plan.s.buffer.clone()));
                }
            }
            stop.store(true, Ordering::Relaxed);
        });
    }
}

/// A checkpoint's state must fit its experiment: a population of valid programs for the
/// world-model machine under the file's `[gp]`, a buffer of the file's `[memory]` shape,
/// and a best model that decodes.
fn check_restored(
    cfg: &MemoryExpConfig,
    plan: &PlanState,
    learn: &LearnState,
) -> anyhow::Result<()> {
    track::check(&plan.track, "state.plan.track").map_err(anyhow::Error::msg)?;
    learn.learner.check().map_err(|e| anyhow::anyhow!("state.learn.learner: {e}"))?;
    anyhow::ensure!(
        learn.learner.params() == &cfg.gp,
        "state.learn.learner: its parameters differ from the experiment's [gp] table"
    );
    anyhow::ensure!(
        learn.learner.machine() == &machine(),
        "state.learn.learner: not the world-model machine (11 inputs -> fitness, next_state)"
    );
    learn.best.decode(&machine()).map_err(|e| anyhow::anyhow!("state.learn.best: {e}"))?;
    anyhow::ensure!(
        !learn.best.is_empty() && learn.best.len() <= cfg.gp.max_len,
        "state.learn.best has {} instructions, allowed 1..={}",
        learn.best.len(),
        cfg.gp.max_len
    );
    let b = &plan.buffer;
    anyhow::ensure!(
        b.capacity == cfg.memory.size
            && b.policy == cfg.memory.policy
            && b.protected == cfg.memory.protected
            && b.events.len() <= b.capacity,
        "state.plan.buffer: {} events of capacity {} ({:?}, {} protected) do not fit [memory] size = {}, policy = {:?}, protected = {}",
        b.events.len(),
        b.capacity,
        b.policy,
        b.protected,
        cfg.memory.size,
        cfg.memory.policy,
        cfg.memory.protected
    );
    anyhow::ensure!(
        plan.pending.len() < cfg.memory.horizon.max(1) as usize,
        "state.plan.pending has {} events, [memory] horizon = {} allows at most {}",
        plan.pending.len(),
        cfg.memory.horizon,
        cfg.memory.horizon.saturating_sub(1)
    );
    anyhow::ensure!(
        plan.noise_action < khepera::NUM_ACTIONS,
        "state.plan.noise_action = {}: must be in 0..{}",
        plan.noise_action,
        khepera::NUM_ACTIONS
    );
    Ok(())
}

impl KheperaRun for MemoryExperiment {
    fn sim_seconds(&self) -> f64 {
        self.plan.world.time()
    }

    fn advance(&mut self) -> anyhow::Result<Json> {
        let n = self.periods_per_log();
        match self.cfg.run.time_mode {
            TimeMode::Accelerated => self.run_accelerated(n),
            TimeMode::Realtime => self.run_realtime(n),
        }
        let s = &mut self.plan.s;
        let t = self.plan.world.time();
        let collisions = self.plan.world.collisions(self.plan.id);
        let rate = (collisions - s.logged_collisions) as f64 * 60.0 / (t - s.logged_t).max(1e-9);
        s.logged_collisions = collisions;
        s.logged_t = t;
        let (strategy, _) = strategy::classify(track::last(&s.track, 60.0));
        // How much the model's choice depends on the action: 256 tied = it ignores m1, m2.
        let tied_mean = s.tied_sum as f64 / s.planned.max(1) as f64;
        (s.planned, s.tied_sum) = (0, 0);
        let st = self.learn.s.learner.stats();
        Ok(json!({
            "t_min": t / 60.0,
            "periods": s.periods,
            "best": self.learn.s.best_error,
            "mean": st.mean,
            "quartiles": st.quartiles,
            "collisions": collisions,
            "collisions_per_min": rate,
            "strategy": strategy.name(),
            "tied_actions": tied_mean,
            "childhood": s.buffer.in_childhood(),
            "tournaments": self.learn.s.learner.tournaments,
            "evaluations": self.learn.s.learner.evaluations(),
        }))
    }

    fn state(&mut self) -> anyhow::Result<Json> {
        self.plan.s.world = self.plan.world.snapshot();
        Ok(
            json!({ "plan": serde_json::to_value(&self.plan.s)?, "learn": serde_json::to_value(&self.learn.s)? }),
        )
    }

    fn model(&self) -> Model {
        let meta = json!({ "experiment": super::config::MEMORY, "seed": self.cfg.run.seed,
            "t_min": self.sim_seconds() / 60.0, "sae": self.learn.s.best_error });
        Model::new(machine(), &self.learn.s.best, None, meta)
    }

    fn track(&self) -> &[Sample] {
        &self.plan.s.track
    }

    fn world(&self) -> &World {
        &self.plan.world
    }

    fn learning_from(&self) -> f64 {
        self.plan.s.childhood_end_t.unwrap_or(f64::INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(fitness: i32) -> Event {
        Event { s: [fitness as u16; 8], m: [1, 2], fitness, state: 0 }
    }

    #[test]
    fn horizon_one_is_the_papers_event() {
        let mut q = VecDeque::new();
        assert_eq!(complete(&mut q, 1, ev(-7)), Some(ev(-7)));
        assert!(q.is_empty());
    }

    #[test]
    fn horizon_averages_the_following_periods() {
        let mut q = VecDeque::new();
        assert_eq!(complete(&mut q, 3, ev(10)), None);
        assert_eq!(complete(&mut q, 3, ev(20)), None);
        // First event: mean of 10, 20, -1 = 29/3, rounded down; keeps its own inputs.
        assert_eq!(complete(&mut q, 3, ev(-1)), Some(Event { fitness: 9, ..ev(10) }));
        // Second: (20 - 1 - 30) / 3 = -11/3 → -4 (rounded down, not towards zero).
        assert_eq!(complete(&mut q, 3, ev(-30)), Some(Event { fitness: -4, ..ev(20) }));
        assert_eq!(q.len(), 2);
    }
}
