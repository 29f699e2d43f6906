//! Progress bars on stderr (when it is a terminal), behind the library's `Progress` trait.

use std::io::IsTerminal;
use std::sync::Arc;
use std::time::Duration;

use evojit_robots::lifecycle::Progress;
use indicatif::{ProgressBar, ProgressStyle};

/// Positions are scaled by this so that fractional progress (simulated minutes) moves the bar.
const STEPS: f64 = 1000.0;

pub struct Bar {
    bar: ProgressBar,
    total: std::sync::Mutex<(f64, String)>,
}

/// A bar when stderr is a terminal and `quiet` is off; `None` otherwise, so that logs and
/// pipes stay clean.
pub fn bar(quiet: bool) -> Option<Arc<Bar>> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    Some(Arc::new(Bar { bar: ProgressBar::hidden(), total: Default::default() }))
}

impl Progress for Bar {
    fn start(&self, total: f64, unit: &str) {
        *self.total.lock().unwrap_or_else(|e| e.into_inner()) = (total, unit.to_string());
        self.bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        self.bar.set_length((total * STEPS).round().max(1.0) as u64);
        self.bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40.cyan/blue} {percent:>3}% {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        self.bar.enable_steady_tick(Duration::from_millis(200));
    }

    fn update(&self, position: f64, status: &str) {
        let (total, unit) = self.total.lock().unwrap_or_else(|e| e.into_inner()).clone();
        self.bar.set_position((position * STEPS).round() as u64);
        self.bar.set_message(format!("{position:.2}/{total:.2} {unit} {status}"));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
