//! `evojit bench`: interpreter against JIT on this machine, in about 30 seconds.
//!
//! The measurements are in [`measure`] (with statistics, the criterion benches under
//! `benches/` measure the same workloads); this is the command-line front.

pub mod measure;

use clap::Args;
use evojit_engine::Kind;
use evojit_robots::error;

use crate::Out;
use measure::BenchConfig;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Print one JSON object on stdout instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// A shorter run (a few seconds): fewer cells, smaller time budget.
    #[arg(long)]
    pub quick: bool,
    /// Machines to measure, comma separated (i32, f32).
    #[arg(long, value_delimiter = ',', value_parser = parse_kind)]
    pub machines: Option<Vec<Kind>>,
    /// Threads for the scaling measurement (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
}

fn parse_kind(s: &str) -> Result<Kind, String> {
    s.parse()
}

pub fn run(args: &BenchArgs, out: &mut Out) -> error::Result<()> {
    let mut config = BenchConfig::default();
    if args.quick {
        config.lengths = vec![16, 256];
        config.cases = vec![10, 1000, 10_000];
        config.budget_ms = 10;
    }
    if let Some(m) = &args.machines {
        config.machines = m.clone();
    }
    if let Some(t) = args.threads {
        config.threads = t as usize;
    }
    if !args.json {
        eprintln!("evojit bench: measuring (about {} s) ...", if args.quick { 3 } else { 15 });
    }
    let report = measure::run(&config);
    if args.json {
        out.line(&serde_json::to_string(&report)?)
    } else {
        out.line(&report.to_string())
    }
}
