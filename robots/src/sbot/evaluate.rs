//! Running an individual's evaluations: every evaluation's world advanced in lockstep, one
//! controller step for all their robots at once (the JIT's lanes), the score kept per
//! evaluation. Also the GA's [`Evaluator`] (which records each individual's successes for the
//! population's success rate) and the fresh trials the final best is judged on.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::mpsc::{Sender, channel};

use evojit_engine::ga::{Evaluator, individual_seed};
use evojit_engine::neural::{Controller, RemoteCommand, RemoteController};
use evojit_jit::ctrnn::CtrnnCompiler;
use evojit_sim::sbot::{SbotSensors, SbotWorld};
use evojit_sim::{Pose, RobotId};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::brain::Brain;
use super::config::SbotExpConfig;
use super::scenario::{self, Score, TrialSpec};

/// Seed streams of the trials that are not a GA individual's own (fresh trials, views).
pub const FRESH_STREAM: u64 = u64::MAX - 2;
pub const VIEW_STREAM: u64 = u64::MAX - 3;

/// How one evaluation went.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    pub fitness: f64,
    pub success: bool,
    pub level: u32,
}

/// Poses of one iteration, for pictures: robots (evolved first, then the remote one),
/// light-box, lights.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    pub robots: Vec<Pose>,
    pub boxes: Vec<Pose>,
    pub lights: Vec<[f64; 2]>,
    pub bricks: Vec<Pose>,
}

/// The remote-controlled light-carrier of §4.1: the last robot, driven by a
/// [`RemoteController`] fed the configured legs; the arena's light rides on it.
struct Remote {
    id: RobotId,
    controller: RemoteController,
    commands: Sender<RemoteCommand>,
    script: Vec<(u32, f64, f64)>,
    at: usize,
    left: u32,
}

impl Remote {
    fn new(cfg: &SbotExpConfig, id: RobotId) -> Remote {
        let (commands, rx) = channel();
        let script = cfg.remote_path.iter().map(|l| (l.iterations, l.left, l.right)).collect();
        Remote {
            id,
            controller: RemoteController::new(rx, 0, 2, 0.5),
            commands,
            script,
            at: 0,
            left: 0,
        }
    }

    fn drive(&mut self, w: &mut SbotWorld) {
        while self.left == 0 {
            let (n, l, r) = self.script[self.at % self.script.len()];
            self.at += 1;
            self.left = n;
            // The receiver lives in `self.controller`: sending cannot fail.
            let _ = self.commands.send(RemoteCommand::Set(vec![l as f32, r as f32]));
        }
        self.left -= 1;
        let mut m = [0.5f32; 2];
        self.controller.step(&[], &mut m);
        w.set_wheels(self.id, m[0] as f64, m[1] as f64);
    }

    fn carry_light(&self, w: &mut SbotWorld) {
        let p = w.robot_pose(self.id).position();
        // The index is in range: light-finding configs have one light (validated).
        let _ = w.set_light_position(0, p);
    }
}

/// Sensor values as network inputs: IR and ambient light as read, each camera sector
/// `1 − d / camera_range` for a light at distance `d` (0 for none: a near light is a strong
/// input), the proximity camera as that value in its sector.
pub fn inputs_of(cfg: &SbotExpConfig, s: &SbotSensors, out: &mut Vec<f32>) {
    out.clear();
    out.extend(s.ir.iter().chain(&s.al).map(|&v| v as f32));
    let range = cfg.sbot.camera_range;
    let seen = |d: f64| if d > 0.0 { (1.0 - d / range).max(0.0) as f32 } else { 0.0 };
    out.extend(s.camera.iter().map(|&d| seen(d)));
    let pn = cfg.sbot.proxi_camera_num_sectors as usize;
    let at = out.len();
    out.resize(at + pn, 0.0);
    if let Some((k, d)) = s.proxi_camera {
        out[at + k] = seen(d);
    }
}

/// Runs the evaluations `trials` of `genome`, all in lockstep; `remote` adds the
/// light-carrying remote robot; `record` receives a frame per iteration of the first one.
pub fn run_trials(
    cfg: &SbotExpConfig,
    genome: &[f64],
    trials: &[TrialSpec],
    remote: bool,
    compiler: Option<&CtrnnCompiler>,
    mut record: Option<&mut Vec<Frame>>,
) -> anyhow::Result<Vec<TrialResult>> {
    let spec = cfg.net_spec();
    let robots = cfg.sbot.num_robots;
    let lanes = trials.len() * robots;
    let mut brain = Brain::new(&spec, genome, lanes, cfg.iterations(), cfg.backend, compiler)?;
    let mut worlds = Vec::with_capacity(trials.len());
    let mut remotes = Vec::with_capacity(trials.len());
    for &t in trials {
        let mut w = scenario::setup(cfg, t, remote)?;
        let r = remote.then(|| Remote::new(cfg, RobotId(robots as u32)));
        if let Some(r) = &r {
            r.carry_light(&mut w);
        }
        worlds.push(w);
        remotes.push(r);
    }
    let mut scores: Vec<Score> = worlds.iter().map(Score::new).collect();
    let mut sensors = SbotSensors::default();
    let mut ir0 = vec![Vec::new(); trials.len()];
    let mut values = Vec::new();
    let led = cfg.sbot.robot_has_light;
    for _ in 0..cfg.iterations() {
        if let Some(frames) = record.as_deref_mut() {
            frames.push(frame(&worlds[0]));
        }
        for (t, w) in worlds.iter_mut().enumerate() {
            for k in 0..robots {
                w.read_sensors_into(RobotId(k as u32), &mut sensors);
                if k == 0 {
                    ir0[t].clone_from(&sensors.ir);
                }
                inputs_of(cfg, &sensors, &mut values);
                brain.set_inputs(t * robots + k, &values);
            }
        }
        brain.step();
        for (t, w) in worlds.iter_mut().enumerate() {
            for k in 0..robots {
                let o = brain.outputs(t * robots + k);
                let id = RobotId(k as u32);
                w.set_wheels(id, o[0] as f64, o[1] as f64);
                if led {
                    w.set_led_output(id, o[2] as f64);
                }
            }
            if let Some(r) = &mut remotes[t] {
                r.drive(w);
            }
            w.step(cfg.iteration_seconds);
            if let Some(r) = &remotes[t] {
                r.carry_light(w);
            }
            scores[t].update(cfg, w, &ir0[t]);
        }
    }
    if let Some(frames) = record {
        frames.push(frame(&worlds[0]));
    }
    Ok(trials
        .iter()
        .zip(&worlds)
        .zip(&scores)
        .map(|((t, w), s)| TrialResult {
            fitness: s.fitness,
            success: s.success(cfg, w, None),
            level: t.level,
        })
        .collect())
}

fn frame(w: &SbotWorld) -> Frame {
    Frame {
        robots: w.robot_ids().map(|id| w.robot_pose(id)).collect(),
        boxes: (0..w.config().num_lightboxes).filter_map(|i| w.lightbox_pose(i)).collect(),
        lights: w.lights().iter().map(|l| [l.position.x, l.position.y]).collect(),
        bricks: (0..w.config().num_bricks).filter_map(|i| w.brick_pose(i)).collect(),
    }
}

/// The seed of evaluation `k` of an individual evaluated with `seed`.
pub fn trial_seed(seed: u64, k: u64) -> u64 {
    individual_seed(seed, k, 0)
}

/// An individual's evaluations at `level`: `num_evaluations` there and
/// `previous_level_evaluations` on each earlier level.
pub fn trials_for(cfg: &SbotExpConfig, seed: u64, level: u32) -> Vec<TrialSpec> {
    let mut v = Vec::new();
    let mut k = 0u64;
    let mut push = |n: u32, level: u32, v: &mut Vec<TrialSpec>| {
        for i in 0..n {
            v.push(TrialSpec { seed: trial_seed(seed, k), index: i, level });
            k += 1;
        }
    };
    push(cfg.num_evaluations, level, &mut v);
    if cfg.levelled() {
        for l in 0..level {
            push(cfg.previous_level_evaluations, l, &mut v);
        }
    }
    v
}

/// The GA's evaluator at one level: mean fitness over the individual's evaluations. It
/// notes each individual's successes at the current level, by seed (so the population's
/// success rate does not depend on the order threads finish in).
pub struct SbotEvaluator<'a> {
    pub cfg: &'a SbotExpConfig,
    pub level: u32,
    pub compiler: Option<&'a CtrnnCompiler>,
    pub successes: Mutex<HashMap<u64, (u32, u32)>>,
    pub error: Mutex<Option<String>>,
}

impl Evaluator for SbotEvaluator<'_> {
    fn evaluate(&self, genome: &[f64], seed: u64) -> f64 {
        let trials = trials_for(self.cfg, seed, self.level);
        match run_trials(self.cfg, genome, &trials, false, self.compiler, None) {
            Ok(rs) => {
                let here = rs.iter().filter(|r| r.level == self.level);
                let (ok, n) = here.fold((0, 0), |(a, b), r| (a + u32::from(r.success), b + 1));
                self.successes.lock().unwrap_or_else(|e| e.into_inner()).insert(seed, (ok, n));
                rs.iter().map(|r| r.fitness).sum::<f64>() / rs.len().max(1) as f64
            }
            Err(e) => {
                self.error
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .get_or_insert(format!("{e:#}"));
                f64::NAN
            }
        }
    }
}

/// Success rate of `genome` over `n` fresh random evaluations at `level` (seeded by the
/// run's seed and `level`, so it is the same for every backend and thread count), with the
/// remote robot when the config has one.
pub fn fresh_success(
    cfg: &SbotExpConfig,
    genome: &[f64],
    level: u32,
    n: u32,
    compiler: Option<&CtrnnCompiler>,
) -> anyhow::Result<f64> {
    let trials: Vec<TrialSpec> = (0..n)
        .map(|i| TrialSpec {
            seed: individual_seed(cfg.seed, FRESH_STREAM - level as u64, i as u64),
            index: i,
            level,
        })
        .collect();
    let chunk = cfg.num_evaluations.max(1) as usize;
    let results: Vec<Vec<TrialResult>> = trials
        .par_chunks(chunk)
        .map(|c| run_trials(cfg, genome, c, cfg.has_remote_controlled_robot, compiler, None))
        .collect::<anyhow::Result<_>>()?;
    let ok = results.iter().flatten().filter(|r| r.success).count();
    Ok(ok as f64 / n as f64)
}
