//! A running s-bot experiment: Tuci's GA over the controller genomes, one log record per
//! generation (§3.5's fields), the level of incremental box pushing raised when the
//! population's success rate reaches `level_success_rate` (§4.5.2.2), and at the end the
//! best judged on fresh random trials.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Mutex;

use evojit_engine::ga::{Ga, GenerationReport, Population};
use evojit_jit::ctrnn::CtrnnCompiler;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::config::{SbotExpConfig, TOP_LEVEL};
use super::evaluate::{SbotEvaluator, fresh_success};
use super::plot;
use crate::lifecycle::{Experiment, Finished};
use crate::output;

/// What a checkpoint holds besides the GA's population.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub population: Population,
    pub level: u32,
    /// The last evaluated generation's best: (genome, fitness, its own success rate).
    pub best: Option<(Vec<f64>, f64, f64)>,
    pub stopped: bool,
}

pub struct SbotRun {
    cfg: SbotExpConfig,
    ga: Ga,
    level: u32,
    best: Option<(Vec<f64>, f64, f64)>,
    stopped: bool,
    compiler: Option<CtrnnCompiler>,
}

/// The host's CTRNN compiler, if the backend may use one.
pub fn compiler_for(cfg: &SbotExpConfig) -> anyhow::Result<Option<CtrnnCompiler>> {
    use evojit_engine::BackendKind as B;
    match (cfg.backend, CtrnnCompiler::new()) {
        (B::Interp, _) => Ok(None),
        (_, Ok(c)) => Ok(Some(c)),
        (B::Auto, Err(_)) => Ok(None),
        (B::Jit, Err(e)) => anyhow::bail!("backend = \"jit\": {e}"),
    }
}

/// Fitness quantiles as §3.5 logs them (linear interpolation between order statistics).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x.fract());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + (sorted[j] - sorted[i]) * f
}

impl SbotRun {
    pub fn new(cfg: SbotExpConfig) -> anyhow::Result<SbotRun> {
        let ga = Ga::new(cfg.ga_params(), cfg.seed)?;
        let compiler = compiler_for(&cfg)?;
        let level = cfg.start_level;
        Ok(SbotRun { cfg, ga, level, best: None, stopped: false, compiler })
    }

    pub fn restore(cfg: SbotExpConfig, state: &Json) -> anyhow::Result<SbotRun> {
        let s: State = serde_json::from_value(state.clone())?;
        if s.level > cfg.max_level {
            anyhow::bail!("state.level = {}: allowed [0, max_level = {}]", s.level, cfg.max_level);
        }
        let genes = cfg.net_spec().num_genes();
        // The final report replays `best`: a run with generations done must carry one that
        // fits the network (a damaged checkpoint is refused here, not at the end of the run).
        match &s.best {
            None if s.population.generation > 0 => anyhow::bail!(
                "state.best = null, but {} generations are done",
                s.population.generation
            ),
            Some((genome, ..)) if genome.len() != genes => anyhow::bail!(
                "state.best has {} genes: the {:?} network needs {genes}",
                genome.len(),
                cfg.robot_controller_type
            ),
            _ => {}
        }
        let ga = Ga::resume(cfg.ga_params(), cfg.seed, s.population)?;
        let compiler = compiler_for(&cfg)?;
        Ok(SbotRun { cfg, ga, level: s.level, best: s.best, stopped: s.stopped, compiler })
    }

    fn generations_done(&self) -> u64 {
        self.ga.population().generation
    }

    fn record(
        &self,
        rep: &GenerationReport,
        pop: Option<Vec<Vec<f64>>>,
        rates: (f64, f64),
    ) -> Json {
        let mut sorted = rep.fitness.clone();
        sorted.sort_by(f64::total_cmp);
        let g = rep.generation;
        let mut r = json!({
            "generation": g,
            "max_fitness": rep.best_fitness(),
            "min_fitness": rep.min_fitness(),
            "upper_quartile_fitness": quantile(&sorted, 0.75),
            "median_fitness": quantile(&sorted, 0.5),
            "lower_quartile_fitness": quantile(&sorted, 0.25),
            "mean_fitness": rep.mean_fitness(),
            "success_rate": rates.0,
            "best_success_rate": rates.1,
        });
        if self.cfg.levelled() {
            r["level"] = json!(self.level);
        }
        if g.is_multiple_of(self.cfg.dump_elite_genome_frequency) {
            r["elite_genome"] = json!(rep.best_genome);
        }
        if let Some(p) = pop {
            r["population_genomes"] = json!(p);
        }
        r
    }

    /// The best's fresh success rate at `level`.
    fn fresh(&self, genome: &[f64], level: u32) -> anyhow::Result<f64> {
        fresh_success(&self.cfg, genome, level, self.cfg.fresh_trials, self.compiler.as_ref())
    }
}

impl Experiment for SbotRun {
    fn progress(&self) -> f64 {
        if self.stopped { self.cfg.num_generations as f64 } else { self.generations_done() as f64 }
    }

    fn advance(&mut self) -> anyhow::Result<Json> {
        let g = self.generations_done();
        let pop = g
            .is_multiple_of(self.cfg.dump_pop_genome_frequency)
            .then(|| self.ga.population().genomes.clone());
        let ev = SbotEvaluator {
            cfg: &self.cfg,
            level: self.level,
            compiler: self.compiler.as_ref(),
            successes: Mutex::new(HashMap::new()),
            error: Mutex::new(None),
        };
        let rep = self.ga.step(&ev);
        if let Some(e) = ev.error.into_inner().unwrap_or_else(|e| e.into_inner()) {
            anyhow::bail!("generation {g}: {e}");
        }
        let successes = ev.successes.into_inner().unwrap_or_else(|e| e.into_inner());
        let (ok, n) =
            successes.values().fold((0u64, 0u64), |(a, b), &(o, t)| (a + o as u64, b + t as u64));
        let rate = if n > 0 { ok as f64 / n as f64 } else { 0.0 };
        let best_seed = evojit_engine::ga::individual_seed(self.cfg.seed, g, rep.best_index as u64);
        let best_rate = successes.get(&best_seed).map_or(0.0, |&(o, t)| o as f64 / t.max(1) as f64);
        let rec = self.record(&rep, pop, (rate, best_rate));
        self.best = Some((rep.best_genome.clone(), rep.best_fitness(), best_rate));
        // §4.5.2.2: the next generation meets the next level.
        if self.cfg.levelled()
            && self.level < self.cfg.max_level
            && rate >= self.cfg.level_success_rate
        {
            self.level += 1;
        }
        let last = !self.cfg.levelled() || self.level == self.cfg.max_level;
        if self.cfg.stop_success_rate > 0.0 && last && best_rate >= self.cfg.stop_success_rate {
            self.stopped = true;
        }
        Ok(rec)
    }

    fn status(&self, record: &Json) -> String {
        let mut s = format!(
            "max {:.1} success {:.2}",
            record["max_fitness"].as_f64().unwrap_or(f64::NAN),
            record["success_rate"].as_f64().unwrap_or(f64::NAN)
        );
        if let Some(l) = record["level"].as_u64() {
            s.push_str(&format!(" level {l}"));
        }
        s
    }

    fn state(&mut self) -> anyhow::Result<Json> {
        Ok(serde_json::to_value(State {
            population: self.ga.population().clone(),
            level: self.level,
            best: self.best.clone(),
            stopped: self.stopped,
        })?)
    }

    fn snapshot(&self) -> anyhow::Result<Json> {
        Ok(json!({ "best": self.best }))
    }

    fn finish(&self, dir: &Path) -> anyhow::Result<Finished> {
        let cfg = &self.cfg;
        let (genome, best_fitness, _) = self.best.clone().unwrap_or_default();
        let level = self.level;
        let success_rate = self.fresh(&genome, level)?;
        let mut details = json!({
            "experiment_name": cfg.experiment_name,
            "experiment_type": cfg.experiment_type,
            "generations": self.generations_done(),
            "best_fitness": best_fitness,
            "success_rate": success_rate,
            "fresh_trials": cfg.fresh_trials,
            "num_genes": cfg.net_spec().num_genes(),
            "backend": if self.compiler.is_some() { "jit" } else { "interp" },
        });
        let mut lines = vec![format!(
            "{} ({:?}) seed {}: {} generations, best fitness {best_fitness:.3}",
            cfg.experiment_name,
            cfg.experiment_type,
            cfg.seed,
            self.generations_done()
        )];
        if cfg.levelled() {
            let by_level = (0..=TOP_LEVEL)
                .map(|l| self.fresh(&genome, l))
                .collect::<anyhow::Result<Vec<f64>>>()?;
            details["level"] = json!(level);
            details["success_rate_by_level"] = json!(by_level);
            lines.push(format!("level reached: {level} of {TOP_LEVEL}"));
            lines.push(format!(
                "best on fresh trials, by level 0..6: {}",
                by_level.iter().map(|r| format!("{:.0}%", 100.0 * r)).collect::<Vec<_>>().join(" ")
            ));
        }
        lines.push(format!(
            "success rate of the best on {} fresh trials{}: {:.1}%",
            cfg.fresh_trials,
            if cfg.has_remote_controlled_robot {
                " (chasing the remote-controlled robot)"
            } else {
                ""
            },
            100.0 * success_rate
        ));
        let best_path = dir.join("best.json");
        output::write_json(
            &best_path,
            &json!({ "genome": genome, "fitness": best_fitness, "spec": cfg.net_spec() }),
        )?;
        details["best"] = json!(best_path);
        let pictures = plot::draw(cfg, dir)?;
        Ok(Finished { details, pictures, lines })
    }
}
