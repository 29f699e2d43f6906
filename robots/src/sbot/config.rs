//! The s-bot experiment file: Van Lierde's `experiment.parameters` (§3.5, Table 2) as TOML.
//!
//! Top-level keys are the thesis' names (`experiment_name`, `experiment_type`,
//! `num_generations`, `num_iterations`, `dump_elite_genome_frequency`,
//! `dump_pop_genome_frequency`, `population_size`, `robot_controller_type`, `num_net_hidden`,
//! `has_remote_controlled_robot`, and Table 1's GA names), the `[sbot]` table is the
//! simulator's [`SbotConfig`] (arena, robots, sensors: again the thesis' names). Keys the
//! thesis does not name are ours and say so. Unknown keys are rejected by serde (the message
//! lists the allowed ones); [`SbotExpConfig::validate`] names the first out-of-range value
//! with its allowed range.

use evojit_engine::BackendKind;
use evojit_engine::ga::GaParams;
use evojit_engine::neural::{ControllerType, NetSpec};
use evojit_sim::sbot::SbotConfig;
use serde::{Deserialize, Serialize};

/// The file's `experiment` key.
pub const KEY: &str = "sbot";

/// Table 2's `experiment_type` (plus the §4 experiments the table leaves to "any other").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ExperimentType {
    /// §4.1: fitness += 1/d² to the arena's light.
    LightFinding,
    /// Bricks in the arena; fitness rewards fast, straight, collision-free motion.
    ObstacleAvoiding,
    /// §4.2: two robots, undirected rectilinear pushing of a light-box, the designed fitness
    /// (same side of the box, facing it, box heading kept).
    SameSideFacingBox,
    /// §4.3 / §4.4: push the light-box to the arena's light; `fitness_function` chooses.
    DirectedBoxPushing,
    /// §4.5: directed pushing with environment levels 0-6 raised on the success rate.
    IncrementalBoxPushing,
}

/// §4.3's minimal or §4.4's designed fitness for directed box pushing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FitnessFunction {
    /// Box-to-light proximity only (§4.3).
    Minimal,
    /// Robot-to-box + robot-to-light + (box-to-light)² proximities (§4.4).
    Designed,
    /// Ours, for §4.5: the box's progress towards the light, `(d₀ − d) / d₀` per iteration
    /// (d₀ its distance at the start). Still only the box's proximity to the goal, but
    /// relative to where the evaluation put it, so the random start distance of the levels
    /// does not drown the differences between controllers.
    Progress,
}

/// One leg of the remote-controlled robot's scripted drive: `iterations` steps with wheel
/// inputs `left`, `right` in [0, 1]. (Ours: the viewer has no keyboard, so the person's
/// driving of §3.3.7.2 is a script sent to the `RemoteController`.)
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RemoteLeg {
    pub iterations: u32,
    pub left: f64,
    pub right: f64,
}

/// An s-bot experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SbotExpConfig {
    /// Always `"sbot"` (selects this family).
    pub experiment: String,
    pub experiment_name: String,
    pub experiment_type: ExperimentType,
    #[serde(default = "defaults::fitness_function")]
    pub fitness_function: FitnessFunction,
    /// Ours: the run's seed.
    pub seed: u64,
    pub num_generations: u64,
    /// Time steps per evaluation; 0 = the experiment type's default.
    pub num_iterations: u32,
    /// Ours (the thesis gives it in the text: 16 for light finding): evaluations per
    /// individual and generation (per level, for incremental box pushing).
    pub num_evaluations: u32,
    /// Ours: simulated seconds per iteration (the controller's step; the physics substep
    /// is `sbot.time_step`).
    #[serde(default = "defaults::iteration_seconds")]
    pub iteration_seconds: f64,
    pub dump_elite_genome_frequency: u64,
    pub dump_pop_genome_frequency: u64,
    pub population_size: usize,
    #[serde(default = "defaults::prop_sel_out")]
    pub prop_sel_out: f64,
    #[serde(default = "defaults::num_elite")]
    pub num_elite: usize,
    #[serde(default = "defaults::prob_crossover")]
    pub prob_crossover: f64,
    #[serde(default = "defaults::prob_mutation")]
    pub prob_mutation: f64,
    #[serde(default = "defaults::mutation_sigma")]
    pub mutation_sigma: f64,
    pub robot_controller_type: ControllerType,
    #[serde(default)]
    pub num_net_hidden: usize,
    /// §4.1: in `view` and in the fresh trials of the summary, the arena's light is carried
    /// by a remote-controlled robot driven along `remote_path`.
    #[serde(default)]
    pub has_remote_controlled_robot: bool,
    #[serde(default = "defaults::remote_path")]
    pub remote_path: Vec<RemoteLeg>,
    /// Ours: controller backend, `interp` (nalgebra reference), `jit` (compiled, batched
    /// over the evaluations) or `auto` (jit when available and the evaluations are long
    /// enough for compiling to pay, `CtrnnCompiler::pays`); results are identical.
    #[serde(default)]
    pub backend: BackendKind,
    /// Ours: an evaluation succeeds when, at its end, the robot (light finding) or the box
    /// (directed pushing) is within this distance (m) of the light, or (undirected pushing)
    /// the box has travelled this far.
    pub success_distance: f64,
    /// Ours: fresh random trials the final best is judged on (`success_rate` in the summary).
    #[serde(default = "defaults::fresh_trials")]
    pub fresh_trials: u32,
    /// §4.5.2.2: the level is raised when the population's success rate reaches this.
    #[serde(default = "defaults::level_success_rate")]
    pub level_success_rate: f64,
    /// §4.5.2.1: first and last level (0..=6).
    #[serde(default)]
    pub start_level: u32,
    #[serde(default = "defaults::max_level")]
    pub max_level: u32,
    /// §4.5.3 version 6: evaluations per individual on each earlier level (0 = the current
    /// level only).
    #[serde(default)]
    pub previous_level_evaluations: u32,
    /// Ours: stop early once the generation's best succeeds this often on its own
    /// evaluations (at the last level); 0 = never.
    #[serde(default)]
    pub stop_success_rate: f64,
    pub sbot: SbotConfig,
}

mod defaults {
    use super::{FitnessFunction, RemoteLeg};
    pub fn fitness_function() -> FitnessFunction {
        FitnessFunction::Minimal
    }
    pub fn iteration_seconds() -> f64 {
        0.1
    }
    // Table 1's values, from the GA's own defaults.
    fn tuci() -> evojit_engine::ga::GaParams {
        evojit_engine::ga::GaParams::tuci(2, 1)
    }
    pub fn prop_sel_out() -> f64 {
        tuci().prop_sel_out
    }
    pub fn num_elite() -> usize {
        tuci().num_elite
    }
    pub fn prob_crossover() -> f64 {
        tuci().prob_crossover
    }
    pub fn prob_mutation() -> f64 {
        tuci().prob_mutation
    }
    pub fn mutation_sigma() -> f64 {
        tuci().mutation_sigma
    }
    pub fn fresh_trials() -> u32 {
        200
    }
    pub fn level_success_rate() -> f64 {
        0.15
    }
    pub fn max_level() -> u32 {
        6
    }
    pub fn remote_path() -> Vec<RemoteLeg> {
        vec![
            RemoteLeg { iterations: 60, left: 0.8, right: 0.8 },
            RemoteLeg { iterations: 30, left: 0.8, right: 0.6 },
            RemoteLeg { iterations: 60, left: 0.8, right: 0.8 },
            RemoteLeg { iterations: 30, left: 0.6, right: 0.8 },
        ]
    }
}

/// Highest environment level of §4.5.2.1.
pub const TOP_LEVEL: u32 = 6;

fn bad(field: &str, value: impl std::fmt::Display, allowed: &str) -> Result<(), String> {
    Err(format!("{field} = {value}: allowed {allowed}"))
}

impl SbotExpConfig {
    /// Iterations per evaluation (`num_iterations`, or the type's default for 0: 256 for
    /// light finding and the §4.3 setup, 600 for §4.2, 500 otherwise).
    pub fn iterations(&self) -> u32 {
        if self.num_iterations > 0 {
            return self.num_iterations;
        }
        match self.experiment_type {
            ExperimentType::LightFinding | ExperimentType::ObstacleAvoiding => 256,
            ExperimentType::SameSideFacingBox => 600,
            ExperimentType::DirectedBoxPushing | ExperimentType::IncrementalBoxPushing => 500,
        }
    }

    /// Whether levels apply.
    pub fn levelled(&self) -> bool {
        self.experiment_type == ExperimentType::IncrementalBoxPushing
    }

    /// The network's shape: inputs are the robot's IR, ambient-light and camera values (and
    /// the proximity camera's), outputs the two wheels plus the LED when the robot has one.
    pub fn net_spec(&self) -> NetSpec {
        let s = &self.sbot;
        let inputs = s.ir_position.len()
            + s.al_position.len()
            + s.camera_num_sectors as usize * s.camera_visible_colour.len()
            + s.proxi_camera_num_sectors as usize;
        let outputs = 2 + usize::from(s.robot_has_light);
        NetSpec::new(self.robot_controller_type, inputs, self.num_net_hidden, outputs)
    }

    pub fn ga_params(&self) -> GaParams {
        GaParams {
            population_size: self.population_size,
            num_genes: self.net_spec().num_genes(),
            prop_sel_out: self.prop_sel_out,
            num_elite: self.num_elite,
            prob_crossover: self.prob_crossover,
            prob_mutation: self.prob_mutation,
            mutation_sigma: self.mutation_sigma,
            lowest_gene_value: 0.0,
            highest_gene_value: 1.0,
        }
    }

    /// Range checks; the first violation as `field = value: allowed range`.
    pub fn validate(&self) -> Result<(), String> {
        if self.experiment != KEY {
            return bad("experiment", &self.experiment, "\"sbot\"");
        }
        let name_ok = !self.experiment_name.is_empty()
            && self.experiment_name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
        if !name_ok {
            return bad(
                "experiment_name",
                format!("{:?}", self.experiment_name),
                "a non-empty name of letters, digits, '-', '_', '.' (it names output files)",
            );
        }
        if !(1..=1_000_000).contains(&self.num_generations) {
            return bad("num_generations", self.num_generations, "[1, 1000000]");
        }
        if self.num_iterations > 100_000 {
            return bad("num_iterations", self.num_iterations, "[0, 100000] (0 = default)");
        }
        if !(1..=1024).contains(&self.num_evaluations) {
            return bad("num_evaluations", self.num_evaluations, "[1, 1024]");
        }
        let dt = self.sbot.time_step;
        if !(self.iteration_seconds.is_finite()
            && self.iteration_seconds >= dt - 1e-12
            && self.iteration_seconds <= 10.0)
        {
            return bad(
                "iteration_seconds",
                self.iteration_seconds,
                &format!("[sbot.time_step = {dt}, 10]"),
            );
        }
        if self.dump_elite_genome_frequency < 1 {
            return bad("dump_elite_genome_frequency", 0, "[1, ...[");
        }
        if self.dump_pop_genome_frequency < 1 {
            return bad("dump_pop_genome_frequency", 0, "[1, ...[");
        }
        if !(2..=10_000).contains(&self.population_size) {
            return bad("population_size", self.population_size, "[2, 10000]");
        }
        if self.robot_controller_type == ControllerType::RemoteController {
            return bad(
                "robot_controller_type",
                "RemoteController",
                "Perceptron, CtrnnML, CtrnnML_iho, CtrnnML_irho, CtrnnFR (the remote controller \
                 cannot be evolved; use has_remote_controlled_robot)",
            );
        }
        if self.num_net_hidden > 256 {
            return bad("num_net_hidden", self.num_net_hidden, "[0, 256]");
        }
        self.net_spec().validate().map_err(|e| match e.field {
            "num_inputs" => format!(
                "sbot.ir_position, al_position, camera_num_sectors: the network has {} inputs, \
                 allowed [1, 1024]",
                e.value
            ),
            _ => e.to_string(),
        })?;
        self.ga_params()
            .validate()
            .map_err(|e| format!("{} = {}: allowed {}", e.field, e.value, e.allowed))?;
        for (i, leg) in self.remote_path.iter().enumerate() {
            for (what, v) in [("left", leg.left), ("right", leg.right)] {
                if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                    return bad(&format!("remote_path[{i}].{what}"), v, "[0, 1]");
                }
            }
        }
        if self.has_remote_controlled_robot && self.remote_path.iter().all(|l| l.iterations == 0) {
            return bad("remote_path", "[]", "at least one leg with iterations > 0");
        }
        if !(self.success_distance.is_finite() && self.success_distance > 0.0) {
            return bad("success_distance", self.success_distance, "]0, ...[ (m)");
        }
        if !(1..=100_000).contains(&self.fresh_trials) {
            return bad("fresh_trials", self.fresh_trials, "[1, 100000]");
        }
        if !(self.level_success_rate.is_finite() && (0.0..=1.0).contains(&self.level_success_rate))
        {
            return bad("level_success_rate", self.level_success_rate, "[0, 1]");
        }
        if self.max_level > TOP_LEVEL {
            return bad("max_level", self.max_level, "[0, 6]");
        }
        if self.start_level > self.max_level {
            return bad(
                "start_level",
                self.start_level,
                &format!("[0, max_level = {}]", self.max_level),
            );
        }
        if self.previous_level_evaluations > 1024 {
            return bad("previous_level_evaluations", self.previous_level_evaluations, "[0, 1024]");
        }
        if !(self.stop_success_rate.is_finite() && (0.0..=1.0).contains(&self.stop_success_rate)) {
            return bad("stop_success_rate", self.stop_success_rate, "[0, 1]");
        }
        self.sbot.validate().map_err(|e| e.to_string())?;
        self.check_scene()
    }

    /// What each experiment type needs in the arena.
    fn check_scene(&self) -> Result<(), String> {
        let s = &self.sbot;
        let need = |field: &str, v: usize, want: &str, ok: bool| {
            if ok {
                Ok(())
            } else {
                bad(&format!("sbot.{field}"), v, &format!("{want} for {:?}", self.experiment_type))
            }
        };
        match self.experiment_type {
            ExperimentType::LightFinding => {
                need("arena_num_lights", s.arena_num_lights, "1", s.arena_num_lights == 1)
            }
            ExperimentType::ObstacleAvoiding => Ok(()),
            ExperimentType::SameSideFacingBox => {
                need("num_lightboxes", s.num_lightboxes, "1", s.num_lightboxes == 1)?;
                need("num_robots", s.num_robots, "2", s.num_robots == 2)
            }
            ExperimentType::DirectedBoxPushing | ExperimentType::IncrementalBoxPushing => {
                need("num_lightboxes", s.num_lightboxes, "1", s.num_lightboxes == 1)?;
                need("arena_num_lights", s.arena_num_lights, "1", s.arena_num_lights == 1)?;
                need("num_robots", s.num_robots, "1", s.num_robots == 1)
            }
        }
    }
}
