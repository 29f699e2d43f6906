//! Both methods as one lifecycle [`Experiment`], advanced one generation per log record:
//! first level 1's generations (subsumption only), then level 2's (or the direct
//! program's). Each level-2 record carries the best program's fitness on the generation's
//! maps and its success rate on the run's fixed set of fresh test maps (Fig. 12 and 13);
//! the test maps come from their own generator and are never used for selection.

use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use evojit_engine::tree::{PrimitiveSet, TreeEvaluator, TreeEvolution, TreeInterpreter, TreeState};
use evojit_jit::tree::TreeJit;
use evojit_sim::eyehand::Map;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::config::SubsumptionConfig;
use super::level1::{Assessor, Level1, Level1Model, rescore_unchanged};
use super::level2::{self, PlanObjective};
use super::plot;
use super::trial::Levels;
use crate::lifecycle::{Experiment, Finished};

/// One generation of the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub level: u8,
    pub generation: usize,
    /// Level 1: mean of the two regressions' best mean errors (cm); level 2: the best
    /// program's fitness (cm).
    pub best_fitness: f64,
    /// Level 1: the best errors of the eye-hand and eye-object regressions (cm).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub level1_errors: Vec<f64>,
    /// Level 2: maps the generation was scored on.
    #[serde(default)]
    pub cases: usize,
    /// Level 2: the best program's success rate on the test maps.
    #[serde(default)]
    pub success_rate: f64,
    #[serde(default)]
    pub size: usize,
}

#[derive(Clone, Serialize, Deserialize)]
struct Rng(#[serde(with = "evojit_engine::exact::rng")] Xoshiro256PlusPlus);

/// What a checkpoint keeps.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    advanced: usize,
    level1: Option<(TreeState, TreeState, Rng)>,
    level1_model: Option<Level1Model>,
    level2: Option<TreeState>,
    maps: Rng,
    history: Vec<Record>,
}

pub struct SubsumptionRun {
    cfg: SubsumptionConfig,
    evaluator: Arc<dyn TreeEvaluator>,
    advanced: usize,
    level1: Option<Level1>,
    level1_model: Option<Level1Model>,
    assessor: Option<Assessor>,
    level2: Option<TreeEvolution>,
    maps: Xoshiro256PlusPlus,
    test_maps: Vec<Map>,
    history: Vec<Record>,
}

/// The run's fresh test maps (their own stream of the seed).
pub fn test_maps(seed: u64, n: usize) -> Vec<Map> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x7e57_0000_0000);
    (0..n).map(|_| Map::random(&mut rng)).collect()
}

impl SubsumptionRun {
    pub fn new(cfg: SubsumptionConfig) -> anyhow::Result<SubsumptionRun> {
        let evaluator: Arc<dyn TreeEvaluator> = match cfg.run.backend.as_str() {
            "jit" => Arc::new(TreeJit::new()),
            _ => Arc::new(TreeInterpreter::default()),
        };
        let seed = cfg.run.seed;
        Ok(SubsumptionRun {
            test_maps: test_maps(seed, cfg.test.maps),
            maps: Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x2000_0000),
            cfg,
            evaluator,
            advanced: 0,
            level1: None,
            level1_model: None,
            assessor: None,
            level2: None,
            history: Vec::new(),
        })
    }

    pub fn restore(cfg: SubsumptionConfig, state: &Json) -> anyhow::Result<SubsumptionRun> {
        let s: State = serde_json::from_value(state.clone()).context("checkpoint state")?;
        let mut run = SubsumptionRun::new(cfg)?;
        let total = run.cfg.schedule().total as usize;
        if s.advanced > total || s.history.len() != s.advanced {
            anyhow::bail!(
                "advanced = {}, {} records: does not fit {total} generations",
                s.advanced,
                s.history.len()
            );
        }
        if let Some((h, o, rng)) = s.level1 {
            let p = Level1::params(run.cfg.level1.population);
            let set = super::level1::primitive_set();
            run.level1 = Some(Level1 {
                hand: TreeEvolution::from_state(p.clone(), set.clone(), h)?,
                obj: TreeEvolution::from_state(p, set, o)?,
                maps: rng.0,
            });
        }
        if let Some(m) = &s.level1_model {
            run.assessor = Some(Assessor::new(m)?);
        }
        run.level1_model = s.level1_model;
        if let Some(t) = s.level2 {
            run.level2 =
                Some(TreeEvolution::from_state(level2::params(&run.cfg.level2), run.set(), t)?);
        }
        run.maps = s.maps.0;
        run.advanced = s.advanced;
        run.history = s.history;
        Ok(run)
    }

    pub fn set(&self) -> PrimitiveSet {
        self.cfg.level2_set()
    }

    fn levels(&self) -> Levels<'_> {
        match &self.assessor {
            Some(a) if !self.cfg.is_direct() => Levels::Subsumption(a),
            _ => Levels::Direct,
        }
    }

    fn advance_level1(&mut self, g: usize) -> anyhow::Result<Record> {
        let (maps, ev) = (self.cfg.level1.maps, self.evaluator.as_ref());
        let best = match &mut self.level1 {
            None => {
                let (l, best) =
                    Level1::new(self.cfg.level1.population, maps, self.cfg.run.seed, ev)?;
                self.level1 = Some(l);
                best
            }
            Some(l) => l.step(maps, ev),
        };
        if g + 1 == self.cfg.level1_generations() {
            let model = self.level1.as_ref().expect("level 1 runs").model();
            self.assessor = Some(Assessor::new(&model)?);
            self.level1_model = Some(model);
        }
        Ok(Record {
            level: 1,
            generation: g,
            best_fitness: (best[0] + best[1]) / 2.0,
            level1_errors: best.to_vec(),
            cases: maps,
            success_rate: 0.0,
            size: 0,
        })
    }

    fn advance_level2(&mut self, g: usize) -> anyhow::Result<Record> {
        let cases = self.cfg.cases_at(g);
        let maps: Vec<Map> = (0..cases).map(|_| Map::random(&mut self.maps)).collect();
        let set = self.set();
        let rules = self.cfg.rules();
        let taken = self.level2.take();
        let levels = self.levels();
        let aggregate = self.cfg.aggregate();
        let deliver = self.cfg.level2.trial == "deliver";
        let objective = PlanObjective::new(levels, &maps, rules, aggregate, deliver);
        let evo = match taken {
            None => TreeEvolution::new(
                level2::params(&self.cfg.level2),
                set.clone(),
                self.cfg.run.seed ^ 0x3000_0000,
                &objective,
            )?,
            Some(mut evo) => {
                let before = evo.population.clone();
                evo.step(&objective);
                rescore_unchanged(&mut evo, &before, &objective);
                evo
            }
        };
        let (best, fitness) = evo.best();
        let success = level2::success_rate(best, &set, levels, &self.test_maps, rules);
        let size = best.len();
        self.level2 = Some(evo);
        Ok(Record {
            level: 2,
            generation: g,
            best_fitness: fitness,
            level1_errors: Vec::new(),
            cases,
            success_rate: success,
            size,
        })
    }

    /// The best level-2 program so far, as text.
    pub fn best_program(&self) -> Option<String> {
        self.level2.as_ref().map(|e| e.best().0.to_sexpr(&e.set))
    }
}

impl Experiment for SubsumptionRun {
    fn progress(&self) -> f64 {
        self.advanced as f64
    }

    fn advance(&mut self) -> anyhow::Result<Json> {
        let g1 = self.cfg.level1_generations();
        let rec = if self.advanced < g1 {
            self.advance_level1(self.advanced)?
        } else {
            self.advance_level2(self.advanced - g1)?
        };
        self.advanced += 1;
        self.history.push(rec.clone());
        Ok(serde_json::to_value(rec)?)
    }

    fn status(&self, record: &Json) -> String {
        format!(
            "level {} gen {} best {:.1} cm success {:.0} %",
            record["level"],
            record["generation"],
            record["best_fitness"].as_f64().unwrap_or(f64::NAN),
            100.0 * record["success_rate"].as_f64().unwrap_or(0.0)
        )
    }

    fn state(&mut self) -> anyhow::Result<Json> {
        let s = State {
            advanced: self.advanced,
            level1: self
                .level1
                .as_ref()
                .map(|l| (l.hand.state(), l.obj.state(), Rng(l.maps.clone()))),
            level1_model: self.level1_model.clone(),
            level2: self.level2.as_ref().map(TreeEvolution::state),
            maps: Rng(self.maps.clone()),
            history: self.history.clone(),
        };
        Ok(serde_json::to_value(s)?)
    }

    fn snapshot(&self) -> anyhow::Result<Json> {
        Ok(json!({ "level1": self.level1_model, "program": self.best_program() }))
    }

    fn finish(&self, dir: &Path) -> anyhow::Result<Finished> {
        let evo = self.level2.as_ref().context("no level-2 generation ran")?;
        let (best, fitness) = evo.best();
        let last = self.history.last().map_or(0.0, |r| r.success_rate);
        let model = json!({
            "experiment": self.cfg.experiment,
            "seed": self.cfg.run.seed,
            "level1": self.level1_model,
            "program": best,
            "program_text": best.to_sexpr(&evo.set),
        });
        crate::output::write_json(&dir.join("model.json"), &model)?;
        let mut pictures = plot::run_pictures(&self.history, dir)?;
        pictures.push(plot::trajectory(
            best,
            &evo.set,
            self.levels(),
            self.test_maps[0],
            self.cfg.rules(),
            &dir.join("trajectory.svg"),
        )?);
        let level2: Vec<&Record> = self.history.iter().filter(|r| r.level == 2).collect();
        let level1_errors =
            self.history.iter().rfind(|r| r.level == 1).map(|r| r.level1_errors.clone());
        let details = json!({
            "generations": level2.len(),
            "level1_generations": self.cfg.level1_generations(),
            "success_rate": last,
            "best_fitness": fitness,
            "level1_errors": level1_errors,
            "program": best.to_sexpr(&evo.set),
            "success_per_generation": level2.iter().map(|r| r.success_rate).collect::<Vec<_>>(),
            "fitness_per_generation": level2.iter().map(|r| r.best_fitness).collect::<Vec<_>>(),
        });
        let lines = vec![
            format!(
                "{} seed {}: success {:.0} % of {} fresh maps, best fitness {:.1} cm after {} generations",
                self.cfg.experiment,
                self.cfg.run.seed,
                100.0 * last,
                self.test_maps.len(),
                fitness,
                level2.len()
            ),
            format!("program: {}", best.to_sexpr(&evo.set)),
        ];
        Ok(Finished { details, pictures, lines })
    }
}
