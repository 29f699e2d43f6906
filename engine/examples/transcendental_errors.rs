//! Exhaustive error measurement of the f32 machine's transcendental functions
//! (`evojit_engine::approx`) against the correctly rounded result (f64 libm rounded to f32),
//! over every f32 of each function's domain: the figures in `docs/transcendentals.md`.
//!
//! `cargo run --release -p evojit-engine --example transcendental_errors [STEP]`: every
//! `STEP`-th f32 bit pattern (default 1: all of them).

use evojit_engine::approx;

/// Distance in units in the last place between `got` and `want` rounded to f32.
fn ulps(got: f32, want: f64) -> u64 {
    let ord = |v: f32| {
        let b = v.to_bits() as i32;
        if b < 0 { i32::MIN.wrapping_sub(b) as i64 } else { b as i64 }
    };
    (ord(got) - ord(want as f32)).unsigned_abs()
}

#[derive(Default, Clone, Copy)]
struct Worst {
    ulp: u64,
    ulp_at: f32,
    abs: f64,
    abs_at: f32,
    count: u64,
}

fn measure(f: fn(f32) -> f32, g: fn(f64) -> f64, lo: f32, hi: f32, step: u32) -> Worst {
    // All f32 in [lo, hi]: the non-negative ones by bit pattern, each also negated.
    let from = lo.max(0.0).min(hi.max(0.0));
    let to = hi.abs().max(lo.abs());
    let (b0, b1) = (from.to_bits(), to.to_bits());
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u32;
    let chunk = ((b1 - b0) / threads + 1).next_multiple_of(step);
    let parts: Vec<Worst> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..threads)
            .map(|t| {
                s.spawn(move || {
                    let mut w = Worst::default();
                    let start = b0 + t * chunk;
                    let end = (start.saturating_add(chunk)).min(b1.saturating_add(1));
                    for b in (start..end).step_by(step as usize) {
                        for x in [f32::from_bits(b), -f32::from_bits(b)] {
                            if x < lo || x > hi {
                                continue;
                            }
                            let (got, want) = (f(x), g(x as f64));
                            w.count += 1;
                            let u = ulps(got, want);
                            if u > w.ulp {
                                (w.ulp, w.ulp_at) = (u, x);
                            }
                            let a = (got as f64 - want).abs();
                            if a > w.abs {
                                (w.abs, w.abs_at) = (a, x);
                            }
                        }
                    }
                    w
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    parts.into_iter().fold(Worst::default(), |a, b| Worst {
        ulp: a.ulp.max(b.ulp),
        ulp_at: if b.ulp > a.ulp { b.ulp_at } else { a.ulp_at },
        abs: a.abs.max(b.abs),
        abs_at: if b.abs > a.abs { b.abs_at } else { a.abs_at },
        count: a.count + b.count,
    })
}

fn main() {
    let step: u32 =
        std::env::args().nth(1).map_or(1, |s| s.parse().expect("STEP: a positive integer"));
    let pi = std::f32::consts::PI;
    let log_abs: fn(f64) -> f64 = |x| x.abs().ln();
    /// Name, approximation, f64 reference, and the domain swept.
    type Row = (&'static str, fn(f32) -> f32, fn(f64) -> f64, f32, f32);
    let rows: [Row; 9] = [
        ("sin", approx::sin, f64::sin, -pi, pi),
        ("sin", approx::sin, f64::sin, -100.0, 100.0),
        ("sin", approx::sin, f64::sin, -3000.0, 3000.0),
        ("cos", approx::cos, f64::cos, -pi, pi),
        ("cos", approx::cos, f64::cos, -100.0, 100.0),
        ("cos", approx::cos, f64::cos, -3000.0, 3000.0),
        ("exp", approx::exp, f64::exp, -87.33655, 88.72283),
        ("exp", approx::exp, f64::exp, -103.9, -87.33655),
        ("log", approx::log, log_abs, f32::MIN_POSITIVE, f32::MAX),
    ];
    println!("every {step}th f32 of each domain");
    println!("| function | domain | values | max ulp (at) | max abs error (at) |");
    println!("|---|---|---|---|---|");
    for (name, f, g, lo, hi) in rows {
        let w = measure(f, g, lo, hi, step);
        println!(
            "| {name} | [{lo:e}, {hi:e}] | {} | {} ({:e}) | {:.3e} ({:e}) |",
            w.count, w.ulp, w.ulp_at, w.abs, w.abs_at
        );
    }
}
