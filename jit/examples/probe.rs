//! Compile-time breakdown probe (development aid).
use cranelift_codegen::Context;
use cranelift_codegen::control::ControlPlane;
use cranelift_frontend::FunctionBuilderContext;
use evojit_engine::machine::Kind;
use evojit_jit::linear::codegen;
use evojit_jit::workload::*;
use evojit_jit::{Entry, JitSettings};
use rand::SeedableRng;
use std::time::Instant;

fn main() {
    let len: usize = std::env::args().nth(1).map_or(256, |s| s.parse().unwrap());
    let groups: usize = std::env::args().nth(2).map_or(2, |s| s.parse().unwrap());
    let sp: bool = std::env::args().nth(3).is_none_or(|s| s == "sp");
    let m = bench_machine(Kind::F32);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let code = effective_program(&m, len, &mut rng);
    let s = JitSettings {
        groups,
        single_pass: sp,
        reload_inputs: std::env::var("RELOAD").map_or(true, |v| v == "1"),
        rematerialize_constants: std::env::var("REMAT").is_ok_and(|v| v == "1"),
        opt_speed: std::env::var("SPEED").is_ok_and(|v| v == "1"),
        ..JitSettings::default()
    };
    let isa = s.isa().unwrap();
    let mut ctx = Context::new();
    let mut fctx = FunctionBuilderContext::new();
    let entry = Entry::Fused(evojit_engine::fitness::Terms::Moments);
    let build = |ctx: &mut Context, fctx: &mut FunctionBuilderContext| {
        let (cc, frontend) = (isa.default_call_conv(), isa.frontend_config());
        codegen::build::<f32>(&mut ctx.func, fctx, &code, &m, entry, &s, cc, frontend)
            .expect("valid");
    };
    if std::env::var("SHOW").is_ok() {
        build(&mut ctx, &mut fctx);
        println!("{}", ctx.func.display());
        ctx.set_disasm(true);
        let c = ctx.compile(&*isa, &mut ControlPlane::default()).unwrap();
        println!("{}", c.vcode.clone().unwrap_or_default());
        return;
    }
    let n = 200;
    let (mut tb, mut tc) = (0.0, 0.0);
    let mut size = 0;
    for _ in 0..n {
        let t = Instant::now();
        ctx.clear();
        build(&mut ctx, &mut fctx);
        tb += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let c = ctx.compile(&*isa, &mut ControlPlane::default()).unwrap();
        size = c.code_buffer().len();
        tc += t.elapsed().as_secs_f64();
    }
    println!("{}", cranelift_codegen::timing::take_current());
    println!(
        "len {len} groups {groups} sp {sp}: build {:.1} µs, compile {:.1} µs, {} bytes",
        tb / n as f64 * 1e6,
        tc / n as f64 * 1e6,
        size
    );
    let jit = evojit_jit::JitEvaluator::with_settings(s).unwrap();
    let t = Instant::now();
    for _ in 0..n {
        drop(jit.compile::<f32>(&m, &[&code], entry));
    }
    println!("full single-program batch: {:.1} µs", t.elapsed().as_secs_f64() / n as f64 * 1e6);
    let ncases: usize = std::env::args().nth(4).map_or(10000, |s| s.parse().unwrap());
    let cases: evojit_engine::Cases<f32> = random_cases(&m, ncases, &mut rng);
    let mut tot = 0.0;
    let progs: Vec<_> = (0..8).map(|_| effective_program(&m, len, &mut rng)).collect();
    for p in &progs {
        let c = jit.compile::<f32>(&m, &[p], entry).unwrap().pop().unwrap();
        tot += time_per_call(std::time::Duration::from_millis(30), || {
            std::hint::black_box(c.sums(&cases));
        });
    }
    println!("run: {:.2} GPops/s", (len * ncases * progs.len()) as f64 / tot / 1e9);
}

#[allow(dead_code)]
fn unused() {}
