//! Experiment 1: direct control without memory (seed §7, Table 1).
//!
//! A population of 50 i32 linear programs f(s0..s7) = (motor1, motor2) evolves by the
//! engine's steady-state 4-tournament with batch = 1 — exactly the paper's loop. The
//! objective is non-stationary: each of the 4 competitors of a tournament, when evaluated,
//! drives the robot for one 300 ms control period from wherever the robot happens to be
//! (stochastic sampling, no reset); its error is −fitness of eq. (3) with the sensors read
//! after the period. Offspring are not driven when they are created (the engine's scoring
//! of fresh offspring, told apart by its batch size, returns "unscored"): they drive when
//! they first compete, as in the paper's loop. A generation equivalent is thus 25
//! tournaments = 100 periods = 30 s, so 60 minutes are 120 of them (the paper: "40-60
//! minutes, or 120-180 generation equivalents"). Outputs map to levels by
//! `v.rem_euclid(16) − 7`. One log record per generation equivalent (50 evaluations).

use std::sync::{Arc, Mutex};

use evojit_engine::model::Model;
use evojit_engine::objective::FnObjective;
use evojit_engine::{Cases, Evaluator, Evolution, MachineSpec, Program};
use evojit_sim::{RobotId, World, WorldState, khepera};
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::config::{ControlConfig, FitnessConfig};
use super::run::KheperaRun;
use super::track::{self, Sample};
use super::{Controller, level_of, strategy};
use crate::backend;

pub fn machine() -> MachineSpec {
    MachineSpec::nordin(
        (0..8).map(|i| format!("s{i}")).collect(),
        vec!["motor1".into(), "motor2".into()],
    )
}

/// An evolved controller program driving the motors.
pub struct ProgramController {
    pub machine: MachineSpec,
    pub evaluator: Arc<dyn Evaluator<i32>>,
    pub program: Program,
}

impl Controller for ProgramController {
    fn act(&mut self, s: &[u16; 8]) -> (i8, i8) {
        let cases =
            Cases::new(s.iter().map(|&v| vec![v as i32]).collect(), Vec::new()).expect("one case");
        let out = self.evaluator.predict(&self.machine, &self.program, &cases);
        let get = |o: usize| out.get(o).and_then(|c| c.first()).copied().unwrap_or(0);
        (level_of(get(0)), level_of(get(1)))
    }
}

/// The robot side: what the objective drives.
#[derive(Serialize, Deserialize)]
pub struct SimState {
    pub world: WorldState,
    pub ir: [u16; 8],
    pub periods: u64,
    pub track: Vec<Sample>,
    pub logged_collisions: u64,
    pub logged_t: f64,
}

pub struct ControlSim {
    pub world: World,
    pub id: RobotId,
    pub s: SimState,
    pub fitness: FitnessConfig,
    pub record_every: u64,
    pub controller: ProgramController,
}

impl ControlSim {
    /// Lets `program` drive for one control period; returns its error (−fitness).
    fn drive(&mut self, program: &Program) -> f64 {
        self.controller.program = program.clone();
        let m = self.controller.act(&self.s.ir);
        self.world.control_step(self.id, m.0, m.1, khepera::CONTROL_PERIOD);
        let after = self.world.read_ir(self.id);
        self.s.ir = after;
        self.s.periods += 1;
        if self.s.periods.is_multiple_of(self.record_every) {
            self.s.track.push(Sample::of(&self.world, self.id, m, after));
        }
        -(super::fitness(&self.fitness, m.0, m.1, &after) as f64)
    }
}

pub struct ControlExperiment {
    pub cfg: ControlConfig,
    pub evo: Evolution,
    pub sim: ControlSim,
}

impl ControlExperiment {
    pub fn new(cfg: ControlConfig) -> anyhow::Result<ControlExperiment> {
        let seed = cfg.run.seed;
        let (mut world, id) = super::new_world(&cfg.arena, &cfg.robot, seed)?;
        let ir = world.read_ir(id);
        let evo = Evolution::new(cfg.gp.clone(), machine(), seed ^ 0x6469_7265_6374)?;
        let s = SimState {
            world: world.snapshot(),
            ir,
            periods: 0,
            track: Vec::new(),
            logged_collisions: 0,
            logged_t: 0.0,
        };
        Ok(Self::assemble(cfg, evo, world, id, s))
    }

    fn assemble(
        cfg: ControlConfig,
        evo: Evolution,
        world: World,
        id: RobotId,
        s: SimState,
    ) -> ControlExperiment {
        let controller = ProgramController {
            machine: machine(),
            evaluator: backend::evaluator::<i32>(cfg.run.backend),
            program: Program::default(),
        };
        let sim = ControlSim {
            world,
            id,
            s,
            fitness: cfg.fitness.clone(),
            record_every: cfg.run.record_every_periods as u64,
            controller,
        };
        ControlExperiment { cfg, evo, sim }
    }

    pub fn restore(cfg: ControlConfig, state: &Json) -> anyhow::Result<ControlExperiment> {
        let evo = Evolution::from_json(&state["evolution"].to_string())?;
        // A checkpoint of another configuration would continue a different experiment.
        anyhow::ensure!(
            evo.params() == &cfg.gp,
            "state.evolution.params differ from the experiment's [gp] table"
        );
        anyhow::ensure!(
            evo.machine() == &machine(),
            "state.evolution.machine is not the controller machine (8 sensors -> 2 motors)"
        );
        let s: SimState = serde_json::from_value(state["sim"].clone())?;
        super::track::check(&s.track, "state.sim.track").map_err(anyhow::Error::msg)?;
        let world = World::restore(&cfg.arena, &s.world)?;
        Ok(Self::assemble(cfg, evo, world, RobotId(0), s))
    }
}

impl KheperaRun for ControlExperiment {
    fn sim_seconds(&self) -> f64 {
        self.sim.world.time()
    }

    fn advance(&mut self) -> anyhow::Result<Json> {
        // The engine scores through `Fn`; the robot is one, so evaluations take turns on it.
        let cell = Mutex::new(&mut self.sim);
        let competitors = self.cfg.gp.tournament_size * self.cfg.gp.effective_batch();
        let objective = FnObjective {
            f: |progs: &[&Program]| {
                if progs.len() != competitors {
                    // Fresh offspring (and the initial population): not driven now. They are
                    // re-scored by driving when they next compete, before any ranking.
                    return vec![f64::NAN; progs.len()];
                }
                let mut sim = cell.lock().unwrap_or_else(|e| e.into_inner());
                progs.iter().map(|p| sim.drive(p)).collect()
            },
            stationary: false,
        };
        let report = self.evo.step(&objective);
        let sim = &mut self.sim;
        let t = sim.world.time();
        let collisions = sim.world.collisions(sim.id);
        let rate =
            (collisions - sim.s.logged_collisions) as f64 * 60.0 / (t - sim.s.logged_t).max(1e-9);
        sim.s.logged_collisions = collisions;
        sim.s.logged_t = t;
        let (strategy, _) = strategy::classify(track::last(&sim.s.track, 60.0));
        let q = report.quartiles;
        Ok(json!({
            "t_min": t / 60.0,
            "periods": sim.s.periods,
            "generation": report.step,
            "best": -report.best,
            "mean": -report.mean,
            "quartiles": [-q[2], -q[1], -q[0]],
            "collisions": collisions,
            "collisions_per_min": rate,
            "strategy": strategy.name(),
            "evaluations": report.evaluations,
        }))
    }

    fn state(&mut self) -> anyhow::Result<Json> {
        let evolution: Json = serde_json::from_str(&self.evo.to_json())?;
        let sim = &mut self.sim;
        sim.s.world = sim.world.snapshot();
        Ok(json!({ "evolution": evolution, "sim": serde_json::to_value(&sim.s)? }))
    }

    fn model(&self) -> Model {
        let (best, error) = self.evo.best();
        let meta = json!({ "experiment": super::config::DIRECT, "seed": self.cfg.run.seed,
            "t_min": self.sim_seconds() / 60.0, "fitness": -error });
        Model::new(machine(), best, None, meta)
    }

    fn track(&self) -> &[Sample] {
        &self.sim.s.track
    }

    fn world(&self) -> &World {
        &self.sim.world
    }
}
