//! The `evojit` command-line tool: a thin shell over [`evojit_robots::cli`].

fn main() -> std::process::ExitCode {
    evojit_robots::cli::main()
}
