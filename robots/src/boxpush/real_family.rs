//! The GP+RL experiments as families: `aibo` (seed 001 §2.3-2.4: GP+RL against RL+RL on ten
//! hard situations, Table 2 and Fig. 6) and `hoap` (seed 004 §4-5: six situations before and
//! after learning, Tables 3 and 4). Progress in work units: one per GP generation, one for
//! choosing the situations, one per RL+RL simulator stage, one per `chunk_steps` real learning
//! steps of each method, one for the final tests.

use std::path::{Path, PathBuf};

use evojit_engine::rl::{QLearner, linear_epsilon};
use evojit_engine::tree::control;
use evojit_engine::tree::{Node, PrimitiveSet, Tree, TreeModel};
use evojit_sim::boxpush::{IdealSim, Scene};
use plotters::style::RGBColor;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::gp::{GpStage, IdealWorld, stream};
use super::learn::{self, DQ_BINS, Driver, Episode};
use super::real_config::{AIBO_KEY, HOAP_KEY, RealConfig};
use super::{render, stats, tables};
use crate::error::{self, Error};
use crate::khepera::render::{Series, plot_svg};
use crate::lifecycle::{Experiment, Family, Finished, Report, Schedule, Summary};
use crate::output;

const TAG_SITUATIONS: u64 = 1 << 40;
const TAG_SCREEN: u64 = 2 << 40;
const TAG_TEST: u64 = 3 << 40;
const TAG_LEARN: u64 = 4 << 40;
const TAG_STRAIGHT: u64 = 5 << 40;

/// Greedy test results of one situation (means over the test runs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SitResult {
    pub steps: f64,
    pub lost_box: f64,
    pub lost_goal: f64,
    pub transitions: f64,
    pub success: f64,
}

/// One method's learning.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct MethodRun {
    name: String,
    learner: QLearner,
    #[serde(with = "evojit_engine::exact::rng")]
    rng: Xoshiro256PlusPlus,
    steps: usize,
    episodes: usize,
    successes: usize,
    dq: [u64; DQ_BINS],
    sim_done: bool,
    before: Option<Vec<SitResult>>,
    after: Option<Vec<SitResult>>,
}

#[derive(Serialize, Deserialize)]
struct RealState {
    gp: Option<Json>,
    tree: Option<Tree>,
    gp_success: f64,
    gp_seconds: f64,
    situations: Vec<Scene>,
    screen: Vec<f64>,
    methods: Vec<MethodRun>,
    units: usize,
}

struct RealExperiment {
    config: RealConfig,
    stage: Option<GpStage>,
    s: RealState,
}

fn units_total(c: &RealConfig) -> usize {
    let chunks = c.rl.learn_steps.div_ceil(c.run.chunk_steps);
    let per: usize = c.run.methods.iter().map(|m| chunks + usize::from(m == "rlrl")).sum();
    c.gp.generations + 1 + per + 1
}

fn set() -> PrimitiveSet {
    PrimitiveSet::box_pushing()
}

/// Real action numbers of the three nodes' columns.
fn by_terminal(c: &RealConfig) -> Vec<Vec<usize>> {
    let p = &c.robot.params;
    let ids = |v: &[String]| v.iter().filter_map(|a| p.action(a)).collect::<Vec<_>>();
    vec![ids(&c.nodes.move_forward), ids(&c.nodes.turn_left), ids(&c.nodes.turn_right)]
}

fn driver<'a>(c: &RealConfig, method: &str, tree: &'a Tree, set: &'a PrimitiveSet) -> Driver<'a> {
    if method == "rlrl" {
        Driver::table(c.robot.params.actions.len())
    } else {
        Driver::gprl(tree, set, &by_terminal(c))
    }
}

/// Steps of the GP program in the ideal simulator from `scene` (a failure counts
/// `robot.max_steps`): the situations' screening by the simulation-reality gap.
fn ideal_steps(c: &RealConfig, tree: &Tree, set: &PrimitiveSet, scene: Scene) -> f64 {
    let mut w = IdealWorld { sim: IdealSim::new(&c.gp.world, scene), idle_limit: 0 };
    let max = c.robot.max_steps;
    match control::run_trial(tree, set, &mut w, max) {
        Ok(n) if w.sim.reached() => n as f64,
        _ => max as f64,
    }
}

/// Greedy tests of `learner` on every situation (common random numbers across methods).
fn test(c: &RealConfig, d: &Driver, learner: &QLearner, situations: &[Scene]) -> Vec<SitResult> {
    situations
        .par_iter()
        .enumerate()
        .map(|(i, scene)| {
            let mut sum = SitResult::default();
            let n = c.situations.test_repeats;
            for rep in 0..n {
                let mut rng = stream(c.run.seed, TAG_TEST + (i * 100_000 + rep) as u64);
                let mut l = learner.clone();
                let mut dq = [0; DQ_BINS];
                let (e, _) = learn::episode(c, d, &mut l, *scene, &mut rng, None, &mut dq);
                add(&mut sum, &e, c.robot.max_steps);
            }
            scale(sum, n)
        })
        .collect()
}

fn add(sum: &mut SitResult, e: &Episode, max: usize) {
    sum.steps += if e.reached { e.steps } else { max } as f64;
    sum.lost_box += e.lost_box as f64;
    sum.lost_goal += e.lost_goal as f64;
    sum.transitions += e.transitions as f64;
    sum.success += f64::from(u8::from(e.reached));
}

fn scale(s: SitResult, n: usize) -> SitResult {
    let k = 1.0 / n as f64;
    SitResult {
        steps: s.steps * k,
        lost_box: s.lost_box * k,
        lost_goal: s.lost_goal * k,
        transitions: s.transitions * k,
        success: s.success * k,
    }
}

impl RealExperiment {
    fn new(config: &RealConfig) -> anyhow::Result<RealExperiment> {
        let stage = GpStage::new(&config.gp, config.run.seed)?;
        Ok(RealExperiment {
            config: config.clone(),
            stage: Some(stage),
            s: RealState {
                gp: None,
                tree: None,
                gp_success: 0.0,
                gp_seconds: 0.0,
                situations: Vec::new(),
                screen: Vec::new(),
                methods: Vec::new(),
                units: 0,
            },
        })
    }

    /// Screens random starts with the initial program and keeps the hard ones.
    fn choose_situations(&mut self, tree: &Tree) -> Json {
        let c = &self.config;
        let set = set();
        let d = driver(c, "gprl", tree, &set);
        let init = QLearner::new(c.rl.params, learn::initial_tables(c, &d));
        let mut rng = stream(c.run.seed, TAG_SITUATIONS);
        let mut candidates: Vec<Scene> =
            (0..c.situations.candidates).map(|_| learn::draw_start(c, &mut rng)).collect();
        let regular = candidates.len();
        if c.situations.straight_situations > 0 {
            let mut rng = stream(c.run.seed, TAG_STRAIGHT);
            candidates.extend(
                (0..c.situations.straight_candidates)
                    .filter_map(|_| learn::draw_straight_start(c, &mut rng)),
            );
        }
        let screen = |d: &Driver, init: &QLearner| -> Vec<(f64, f64)> {
            candidates
                .par_iter()
                .enumerate()
                .map(|(i, scene)| {
                    let (mut total, mut ok) = (0.0, 0.0);
                    for rep in 0..c.situations.screen_repeats {
                        let mut rng = stream(c.run.seed, TAG_SCREEN + (i * 1000 + rep) as u64);
                        let mut l = init.clone();
                        let mut dq = [0; DQ_BINS];
                        let (e, _) = learn::episode(c, d, &mut l, *scene, &mut rng, None, &mut dq);
                        total += if e.reached { e.steps } else { c.robot.max_steps } as f64;
                        ok += f64::from(u8::from(e.reached));
                    }
                    let n = c.situations.screen_repeats as f64;
                    (total / n, ok / n)
                })
                .collect()
        };
        let mut screened = screen(&d, &init);
        // `screen_both`: RL+RL's initial policy too (its simulator stage, from the stream its
        // learning uses, so the same table it will start from); hard for both.
        let rlrl_k = c.run.methods.iter().position(|m| m == "rlrl");
        let mut rlrl_screen = None;
        if c.situations.screen_both
            && let (Some(k), Some(rl)) = (rlrl_k, c.rlrl.as_ref())
        {
            let mut rng = stream(c.run.seed, TAG_LEARN + k as u64);
            let (table, _) = learn::rlrl_sim_table(c, rl, &mut rng);
            let dr = driver(c, "rlrl", tree, &set);
            let other = screen(&dr, &QLearner::new(c.rl.params, vec![table]));
            for (s, o) in screened.iter_mut().zip(&other) {
                *s = (s.0.min(o.0), s.1.min(o.1));
            }
            rlrl_screen = Some(other);
        }
        let means: Vec<f64> = screened.iter().map(|s| s.0).collect();
        // With `hard_gap`, hardness is the real steps' excess over the ideal simulator's.
        let ideal: Option<Vec<f64>> = c
            .situations
            .hard_gap
            .map(|_| candidates.par_iter().map(|s| ideal_steps(c, tree, &set, *s)).collect());
        let hardness: Vec<f64> = match &ideal {
            Some(v) => means.iter().zip(v).map(|(m, i)| m - i).collect(),
            None => means.clone(),
        };
        let is_hard = |i: usize| {
            means[i] > c.situations.hard_steps
                && c.situations.hard_gap.is_none_or(|g| hardness[i] > g)
                && screened[i].1 >= c.situations.min_success
        };
        // The first `count` hard candidates of a pool; too few: the hardest of those that
        // are not hopeless, then of the rest.
        let pick = |pool: std::ops::Range<usize>, count: usize| {
            let mut hard: Vec<usize> = pool.clone().filter(|&i| is_hard(i)).collect();
            if hard.len() < count {
                let mut rest: Vec<usize> = pool.filter(|i| !hard.contains(i)).collect();
                let solvable = |i: usize| screened[i].1 >= c.situations.min_success;
                rest.sort_by(|a, b| {
                    solvable(*b)
                        .cmp(&solvable(*a))
                        .then(hardness[*b].total_cmp(&hardness[*a]))
                        .then(a.cmp(b))
                });
                hard.extend(rest);
            }
            hard.truncate(count);
            hard.sort_unstable();
            hard
        };
        let straight = c.situations.straight_situations.min(candidates.len() - regular);
        let mut chosen = pick(regular..candidates.len(), straight);
        chosen.extend(pick(0..regular, c.situations.count - straight));
        self.s.situations = chosen.iter().map(|&i| candidates[i]).collect();
        self.s.screen = chosen.iter().map(|&i| means[i]).collect();
        let qualified = (0..candidates.len()).filter(|&i| is_hard(i)).count();
        for (k, m) in c.run.methods.iter().enumerate() {
            let d = driver(c, m, tree, &set);
            let learner = QLearner::new(c.rl.params, learn::initial_tables(c, &d));
            let before = (m == "gprl").then(|| test(c, &d, &learner, &self.s.situations));
            self.s.methods.push(MethodRun {
                name: m.clone(),
                learner,
                rng: stream(c.run.seed, TAG_LEARN + k as u64),
                steps: 0,
                episodes: 0,
                successes: 0,
                dq: [0; DQ_BINS],
                sim_done: m != "rlrl",
                before,
                after: None,
            });
        }
        let mut rec = json!({"phase": "situations", "candidates": candidates.len(), "hard": qualified, "screen_steps": self.s.screen});
        if let Some(v) = &ideal {
            rec["ideal_steps"] = json!(chosen.iter().map(|&i| v[i]).collect::<Vec<_>>());
        }
        if let Some(v) = &rlrl_screen {
            rec["screen_steps_rlrl"] = json!(chosen.iter().map(|&i| v[i].0).collect::<Vec<_>>());
        }
        rec
    }

    fn learn_chunk(&mut self, k: usize, tree: &Tree) -> Json {
        let c = &self.config;
        let set = set();
        let m = &mut self.s.methods[k];
        let d = driver(c, &m.name, tree, &set);
        if !m.sim_done {
            let rl = c.rlrl.as_ref().expect("validated: rlrl has its table");
            let (table, sim_successes) = learn::rlrl_sim_table(c, rl, &mut m.rng);
            m.learner = QLearner::new(c.rl.params, vec![table]);
            m.sim_done = true;
            m.before = Some(test(c, &d, &m.learner, &self.s.situations));
            self.s.units += 1;
            return json!({"phase": "rlrl-sim", "method": m.name, "sim_steps": rl.sim_steps, "sim_successes": sim_successes});
        }
        let chunk = c.run.chunk_steps;
        let done_before = m.steps.div_ceil(chunk);
        let target = c.rl.learn_steps.min((m.steps / chunk + 1) * chunk);
        let (mut eps, mut ok) = (0, 0);
        while m.steps < target {
            let scene = learn::learning_start(c, &self.s.situations, &mut m.rng);
            let epsilon = c.rl.epsilon_end.map_or(c.rl.epsilon, |end| {
                linear_epsilon(c.rl.epsilon, end, m.steps, c.rl.learn_steps)
            });
            let learn = Some(epsilon);
            let (e, _) = learn::episode(c, &d, &mut m.learner, scene, &mut m.rng, learn, &mut m.dq);
            m.steps += if c.rl.count_transitions { e.transitions } else { e.steps };
            eps += 1;
            ok += usize::from(e.reached);
        }
        m.episodes += eps;
        m.successes += ok;
        let limit = c.rl.learn_steps.div_ceil(chunk);
        self.s.units += m.steps.div_ceil(chunk).min(limit) - done_before.min(limit);
        json!({"phase": "learn", "method": m.name, "steps": m.steps, "episodes": eps, "successes": ok, "dq": m.dq})
    }
}

impl Experiment for RealExperiment {
    fn progress(&self) -> f64 {
        self.s.units as f64
    }

    fn advance(&mut self) -> anyhow::Result<Json> {
        if let Some(stage) = &mut self.stage {
            let mut rec = stage.step();
            self.s.units += 1;
            if stage.done() {
                let tree = stage.best().0.clone();
                self.s.gp_success = stage.fresh_success(&tree, 100);
                self.s.gp_seconds = stage.seconds;
                self.s.tree = Some(tree);
                self.stage = None;
            }
            rec["phase"] = json!("gp");
            return Ok(rec);
        }
        let tree = self.s.tree.clone().ok_or_else(|| anyhow::anyhow!("no GP program"))?;
        if self.s.situations.is_empty() {
            self.s.units += 1;
            return Ok(self.choose_situations(&tree));
        }
        for k in 0..self.s.methods.len() {
            let m = &self.s.methods[k];
            if !m.sim_done || m.steps < self.config.rl.learn_steps {
                return Ok(self.learn_chunk(k, &tree));
            }
        }
        let set = set();
        let c = self.config.clone();
        for m in &mut self.s.methods {
            let d = driver(&c, &m.name, &tree, &set);
            m.after = Some(test(&c, &d, &m.learner, &self.s.situations));
        }
        self.s.units = units_total(&self.config);
        Ok(json!({"phase": "test", "results": self.results()}))
    }

    fn status(&self, r: &Json) -> String {
        r["phase"].as_str().unwrap_or("").to_string()
    }

    fn state(&mut self) -> anyhow::Result<Json> {
        self.s.gp = match &self.stage {
            Some(st) => Some(st.state()?),
            None => None,
        };
        Ok(serde_json::to_value(&self.s)?)
    }

    fn snapshot(&self) -> anyhow::Result<Json> {
        Ok(json!({}))
    }

    fn finish(&self, dir: &Path) -> anyhow::Result<Finished> {
        let tree = self.s.tree.as_ref().ok_or_else(|| anyhow::anyhow!("no GP program"))?;
        let set = set();
        output::write_atomic(
            &dir.join("model.json"),
            TreeModel::new(&set, tree, None).to_json().as_bytes(),
        )?;
        output::write_json(
            &dir.join("tables.json"),
            &self.s.methods.iter().map(|m| (&m.name, &m.learner)).collect::<Vec<_>>(),
        )?;
        let pic = dir.join("dq.svg");
        dq_svg(&pic, &self.s.methods.iter().map(|m| (m.name.clone(), m.dq)).collect::<Vec<_>>())?;
        let mut details = self.results();
        details["gp_success_rate"] = json!(self.s.gp_success);
        details["gp_seconds"] = json!(self.s.gp_seconds);
        details["program"] = json!(tree.to_sexpr(&set));
        let lines = tables::lines(&self.config.experiment, &details);
        Ok(Finished { details, pictures: vec![pic], lines })
    }
}

impl RealExperiment {
    /// The summary's results: per situation and method, and the counts.
    fn results(&self) -> Json {
        let m = |name: &str| self.s.methods.iter().find(|m| m.name == name);
        let sits: Vec<Json> = (0..self.s.situations.len())
            .map(|i| {
                let mut o = json!({"screen_steps": self.s.screen.get(i)});
                for mr in &self.s.methods {
                    o[&mr.name] = json!({
                        "before": mr.before.as_ref().map(|v| v[i]),
                        "after": mr.after.as_ref().map(|v| v[i]),
                    });
                }
                o
            })
            .collect();
        let after = |name: &str| m(name).and_then(|r| r.after.clone());
        let mut out = json!({"situations": sits.len(), "table": sits,
            "dq": self.s.methods.iter().map(|m| json!({"method": m.name, "bins": m.dq, "episodes": m.episodes, "successes": m.successes, "steps": m.steps})).collect::<Vec<_>>()});
        if let (Some(g), Some(r)) = (after("gprl"), after("rlrl")) {
            let better = |a: &[SitResult], b: &[SitResult]| {
                a.iter().zip(b).filter(|(x, y)| x.steps < y.steps).count()
            };
            out["gprl_better"] = json!(better(&g, &r));
            out["rlrl_better"] = json!(better(&r, &g));
        }
        if let Some(g) = m("gprl")
            && let (Some(b), Some(a)) = (&g.before, &g.after)
        {
            out["after_better"] = json!(a.iter().zip(b).filter(|(x, y)| x.steps < y.steps).count());
            out["after_better_transitions"] =
                json!(a.iter().zip(b).filter(|(x, y)| x.transitions < y.transitions).count());
        }
        out
    }
}

/// Fig. 6: the distribution of |ΔQ| of every update during real learning, per method.
fn dq_svg(path: &Path, methods: &[(String, [u64; DQ_BINS])]) -> anyhow::Result<()> {
    let colors = [RGBColor(40, 90, 200), RGBColor(200, 90, 40)];
    let series: Vec<Series> = methods
        .iter()
        .enumerate()
        .map(|(k, (name, bins))| Series {
            name: name.clone(),
            points: bins.iter().enumerate().map(|(b, &n)| (b as f64 - 6.0, n as f64)).collect(),
            color: colors[k % 2],
        })
        .collect();
    plot_svg(
        path,
        "|dQ| during real learning (Fig. 6)",
        "log10 |dQ| (bin lower edge; -6: below 1e-6)",
        "updates",
        &series,
    )
}

fn load(dir: &Path) -> error::Result<(Tree, Vec<(String, QLearner)>)> {
    let (_, tree) =
        TreeModel::load(&dir.join("model.json")).map_err(|e| Error::user(e.to_string()))?;
    let path = dir.join("tables.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
    let tables =
        serde_json::from_str(&text).map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
    Ok((tree, tables))
}

fn view(config: &RealConfig, dir: &Path, at: Option<f64>) -> error::Result<Report> {
    let (tree, tables) = load(dir)?;
    let summary = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary)
        .map_err(|e| Error::user(format!("{}: {e}", summary.display())))?;
    let _: Json = serde_json::from_str(&text)
        .map_err(|e| Error::user(format!("{}: {e}", summary.display())))?;
    let state: Json = serde_json::from_str(
        &std::fs::read_to_string(dir.join("checkpoint.json"))
            .map_err(|e| Error::user(format!("checkpoint.json: {e}")))?,
    )
    .map_err(|e| Error::user(format!("checkpoint.json: {e}")))?;
    let situations: Vec<Scene> = serde_json::from_value(state["state"]["situations"].clone())
        .map_err(|e| Error::user(format!("checkpoint.json: state.situations: {e}")))?;
    let k = at.unwrap_or(0.0).max(0.0) as usize;
    let scene = *situations.get(k).ok_or_else(|| {
        Error::user(format!("--at {k}: there are {} situations (0..)", situations.len()))
    })?;
    let set = set();
    let mut lines = Vec::new();
    let mut pics = Vec::new();
    let b = &config.robot.params.body;
    for (name, learner) in &tables {
        let d = driver(config, name, &tree, &set);
        let mut rng = stream(config.run.seed, TAG_TEST + (k * 100_000) as u64);
        let mut l = learner.clone();
        let (e, track) =
            learn::episode(config, &d, &mut l, scene, &mut rng, None, &mut [0; DQ_BINS]);
        let pic = dir.join(format!("view-{name}-situation-{k}.svg"));
        let title = format!("{name}, situation {k}: {} steps, reached {}", e.steps, e.reached);
        render::trial_svg(&pic, &title, &track, (b.robot_radius, b.box_radius, b.goal_radius))?;
        lines.push(format!("{title}: {}", pic.display()));
        pics.push(pic);
    }
    Ok(Report { json: json!({"situation": k, "pictures": pics}), lines })
}

fn family_batch(config: &RealConfig, runs: &[Summary], out: &Path) -> Report {
    let (json, mut lines) = tables::batch(&config.experiment, runs);
    lines.push(format!("results: {}", out.display()));
    Report { json, lines }
}

fn schedule(c: &RealConfig) -> Schedule {
    Schedule {
        seed: c.run.seed,
        total: units_total(c) as f64,
        unit: "work units",
        checkpoint_every: 1.0,
        snapshot_every: None,
    }
}

fn restore(config: &RealConfig, state: &Json) -> anyhow::Result<RealExperiment> {
    let s: RealState = serde_json::from_value(state.clone())?;
    let stage = match &s.gp {
        Some(g) => Some(GpStage::restore(&config.gp, config.run.seed, g)?),
        None => None,
    };
    if stage.is_none() && s.tree.is_none() {
        anyhow::bail!("state has neither a GP stage nor a program");
    }
    if let Some(t) = &s.tree {
        t.check(&set()).map_err(|e| anyhow::anyhow!("state.tree: {e}"))?;
        if t.nodes.iter().any(|n| matches!(n, Node::Const(_))) {
            anyhow::bail!("state.tree: constants in a control tree");
        }
    }
    Ok(RealExperiment { config: config.clone(), stage, s })
}

macro_rules! real_family {
    ($ty:ident, $key:expr, $doc:literal) => {
        #[doc = $doc]
        pub struct $ty;

        impl Family for $ty {
            type Config = RealConfig;
            const KEY: &'static str = $key;

            fn validate(c: &RealConfig) -> Result<(), String> {
                c.validate()
            }
            fn schedule(c: &RealConfig) -> Schedule {
                schedule(c)
            }
            fn set_seed(c: &mut RealConfig, seed: u64) {
                c.run.seed = seed;
            }
            fn build(c: &RealConfig) -> anyhow::Result<Box<dyn Experiment>> {
                Ok(Box::new(RealExperiment::new(c)?))
            }
            fn restore(c: &RealConfig, state: &Json) -> anyhow::Result<Box<dyn Experiment>> {
                Ok(Box::new(restore(c, state)?))
            }
            fn view(c: &RealConfig, dir: &Path, at: Option<f64>) -> error::Result<Report> {
                view(c, dir, at)
            }
            fn plot(_: &RealConfig, dir: &Path) -> error::Result<Vec<PathBuf>> {
                let text = std::fs::read_to_string(dir.join("summary.json")).map_err(|e| {
                    Error::user(format!("{}: {e}", dir.join("summary.json").display()))
                })?;
                let s: Json = serde_json::from_str(&text)
                    .map_err(|e| Error::user(format!("summary.json: {e}")))?;
                let methods: Vec<(String, [u64; DQ_BINS])> = s["dq"]
                    .as_array()
                    .map(|v| {
                        v.iter()
                            .filter_map(|m| {
                                Some((
                                    m["method"].as_str()?.to_string(),
                                    serde_json::from_value(m["bins"].clone()).ok()?,
                                ))
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                let pic = dir.join("dq.svg");
                dq_svg(&pic, &methods)?;
                Ok(vec![pic])
            }
            fn batch(c: &RealConfig, runs: &[Summary], out: &Path) -> Report {
                family_batch(c, runs, out)
            }
        }
    };
}

real_family!(AiboFamily, AIBO_KEY, "Seed 001's AIBO experiment: GP+RL against RL+RL.");
real_family!(HoapFamily, HOAP_KEY, "Seed 004's HOAP-1 experiment: before and after learning.");

/// Stats over seeds, re-exported for the tables.
pub use stats::mean_sd;
