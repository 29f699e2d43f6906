//! `evojit batch FILE --seeds A..B`: one run per seed into `OUT/seed<N>`, then the family's
//! table over them ([`Family::batch`](super::Family::batch)), saved as `OUT/batch.json`.
//! Seeds already in `OUT` with the same config continue from their checkpoints, so the same
//! command finishes an interrupted batch.

use std::path::Path;

use super::registry::Setup;
use super::run::{Held, Outcome, continue_run, held, launch};
use super::{Report, RunOptions, Summary};
use crate::error::{self, Error};
use crate::output;

/// `A..B` (inclusive) or a comma list.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    if let Some((a, b)) = s.split_once("..") {
        let a: u64 = a.trim().parse().map_err(|_| format!("'{s}': expected A..B"))?;
        let b: u64 = b
            .trim_start_matches('=')
            .trim()
            .parse()
            .map_err(|_| format!("'{s}': expected A..B"))?;
        if a > b || b - a >= 10_000 {
            return Err(format!("'{s}': need A <= B and at most 10000 seeds"));
        }
        return Ok((a..=b).collect());
    }
    s.split(',')
        .map(|x| x.trim().parse::<u64>().map_err(|_| format!("'{s}': not a seed list")))
        .collect()
}

/// The runs of a batch and the family's table.
pub struct BatchSummary {
    pub runs: Vec<Summary>,
    pub report: Report,
}

/// Runs `setup` once per seed. `each` sees every finished run (to print a line as it ends).
pub fn batch(
    setup: &dyn Setup,
    seeds: &[u64],
    out: &Path,
    opts: &RunOptions,
    each: &mut dyn FnMut(&Summary),
) -> error::Result<BatchSummary> {
    let mut runs = Vec::new();
    for &seed in seeds {
        let mut one = setup.clone_box();
        one.set_seed(seed);
        let dir = out.join(format!("seed{seed}"));
        let run_opts = RunOptions {
            out: Some(dir.clone()),
            interrupt: opts.interrupt.clone(),
            interrupt_at: None,
            progress: None,
        };
        // A seed already run (or interrupted) with this config is continued from its
        // checkpoint: running the same batch again finishes an interrupted batch, and a
        // finished seed only writes its summary again.
        let outcome = match held(&dir, one.as_ref()) {
            Held::Same { checkpoint: Some(_) } => continue_run(one.as_ref(), &dir, &run_opts)?,
            _ => launch(one.as_ref(), &run_opts)?,
        };
        match outcome {
            Outcome::Finished(s) => {
                each(&s);
                runs.push(s);
            }
            // The seed's checkpoint is written; the caller says how to continue.
            Outcome::Interrupted { .. } => return Err(Error::Interrupted),
        }
    }
    let report = setup.batch(&runs, out);
    output::write_json(&out.join("batch.json"), &report.json)?;
    Ok(BatchSummary { runs, report })
}
