//! `cargo run --release -p evojit-jit --example bench [-- --json]`: the `evojit bench` report.
fn main() {
    let mut config = evojit_jit::bench::BenchConfig::default();
    let args: Vec<String> = std::env::args().collect();
    if let Some(p) = args.iter().position(|a| a == "--lengths") {
        config.lengths = args[p + 1].split(',').map(|s| s.parse().expect("length")).collect();
    }
    if let Some(p) = args.iter().position(|a| a == "--cases") {
        config.cases = args[p + 1].split(',').map(|s| s.parse().expect("cases")).collect();
    }
    if let Some(p) = args.iter().position(|a| a == "--machine") {
        config.machines = vec![args[p + 1].parse().expect("machine")];
    }
    let report = evojit_jit::bench::run(&config);
    println!("{report}");
}
