//! `evojit plot DIR`: the thesis' §4 graphs from the log — fitness per generation (max, upper
//! quartile, mean, lower quartile, min) and the population's success rate with the level
//! (drawn, as in Figures 16-23, at one tenth of the height per level).

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;
use serde_json::Value as Json;

use super::config::SbotExpConfig;
use crate::error::{self, Error};
use crate::khepera::render::{Series, plot_svg};

/// The log's records, in order.
pub fn records(dir: &Path) -> error::Result<Vec<Json>> {
    let path = dir.join("log.ndjson");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map_err(|e| Error::user(format!("{}:{}: {e}", path.display(), i + 1)))
        })
        .collect()
}

fn column(recs: &[Json], key: &str, scale: f64) -> Vec<(f64, f64)> {
    recs.iter()
        .filter_map(|r| Some((r["generation"].as_f64()?, r[key].as_f64()? * scale)))
        .collect()
}

/// Draws `fitness.svg` and `success.svg` into `dir`.
pub fn draw(cfg: &SbotExpConfig, dir: &Path) -> error::Result<Vec<PathBuf>> {
    let recs = records(dir)?;
    let name = &cfg.experiment_name;
    let s = |name: &str, key: &str, scale: f64, c: (u8, u8, u8)| Series {
        name: name.into(),
        points: column(&recs, key, scale),
        color: RGBColor(c.0, c.1, c.2),
    };
    let fitness = dir.join("fitness.svg");
    plot_svg(
        &fitness,
        &format!("{name}: fitness per generation"),
        "generation",
        "fitness",
        &[
            s("max", "max_fitness", 1.0, (200, 30, 30)),
            s("upper quartile", "upper_quartile_fitness", 1.0, (230, 140, 40)),
            s("mean", "mean_fitness", 1.0, (30, 30, 200)),
            s("lower quartile", "lower_quartile_fitness", 1.0, (40, 160, 160)),
            s("min", "min_fitness", 1.0, (120, 120, 120)),
        ],
    )?;
    let success = dir.join("success.svg");
    let mut series = vec![
        s("population success rate", "success_rate", 1.0, (30, 30, 200)),
        s("best's success rate", "best_success_rate", 1.0, (30, 150, 30)),
    ];
    if cfg.levelled() {
        series.push(s("level / 10", "level", 0.1, (220, 40, 160)));
    }
    plot_svg(
        &success,
        &format!("{name}: success rate per generation"),
        "generation",
        "rate",
        &series,
    )?;
    Ok(vec![fitness, success])
}
