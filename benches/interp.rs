//! Interpreter throughput, scalar vs batched path, on both machines.
//!
//! Programs are random and fully effective (each instruction feeds the next, the last writes
//! the output), of 16, 64, 256 and 1024 instructions; 1 to 100k fitness cases. Throughput is
//! instruction-case pairs (`len * cases`), the unit the JIT is compared in. Sample counts are
//! small so that the whole bench takes a few minutes: `cargo bench --bench interp`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use evojit_engine::init;
use evojit_engine::interp::Prepared;
use evojit_engine::isa::{self, Op, Operand};
use evojit_engine::machine::{ConstantTable, Value};
use evojit_engine::{Cases, FitnessSpec, MachineSpec, Program};
use rand::RngExt;

const LENGTHS: [usize; 4] = [16, 64, 256, 1024];
const CASES: [usize; 5] = [1, 100, 1_000, 10_000, 100_000];

fn int_machine() -> MachineSpec {
    MachineSpec::nordin(vec!["x".into(), "y".into()], vec!["out".into()])
}

fn float_machine() -> MachineSpec {
    let mut m = MachineSpec::float(
        vec!["x".into(), "y".into()],
        vec!["out".into()],
        ConstantTable::draw(64, 5.0, 1),
    );
    m.ops.extend([Op::Sin, Op::Cos, Op::Sqrt, Op::Abs]);
    m
}

/// A random program of `len` instructions, all effective.
fn chain(machine: &MachineSpec, len: usize, seed: u64) -> Program {
    let mut rng = init::rng(seed);
    let mut code = Vec::with_capacity(len);
    let mut prev: Option<u8> = None;
    for k in 0..len {
        let mut i = init::random_instr(machine, &mut rng);
        if let Some(r) = prev {
            i.src1 = r;
        }
        if k + 1 == len {
            i.dst = machine.first_output() as u8;
        }
        if i.op.is_unary() {
            i.src2 = Operand::Reg(0);
        }
        prev = Some(i.dst);
        code.push(isa::encode(&i));
    }
    let p = Program::load(code, machine).expect("chain words are valid");
    assert_eq!(p.effective(machine).map(|e| e.len()).unwrap_or(0), len);
    p
}

fn cases<T: Value>(n: usize, seed: u64, sample: impl Fn(&mut init::Rng) -> T) -> Cases<T> {
    let mut rng = init::rng(seed);
    let mut col = || (0..n).map(|_| sample(&mut rng)).collect::<Vec<T>>();
    let (x, y, t) = (col(), col(), col());
    Cases::new(vec![x, y], t).expect("equal columns")
}

fn bench_machine<T: Value>(
    c: &mut Criterion,
    name: &str,
    machine: &MachineSpec,
    data: impl Fn(usize) -> Cases<T>,
) {
    let spec = FitnessSpec::sae();
    let mut group = c.benchmark_group(format!("interp-{name}"));
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for &n in &CASES {
        let cases = data(n);
        for &len in &LENGTHS {
            let p = chain(machine, len, len as u64);
            let prepared = Prepared::<T>::new(&p.effective(machine).expect("valid"), machine);
            group.throughput(Throughput::Elements((len * n) as u64));
            let id = format!("len{len}/cases{n}");
            group.bench_function(BenchmarkId::new("scalar", &id), |b| {
                b.iter(|| black_box(prepared.sums_scalar(&cases, &spec)))
            });
            group.bench_function(BenchmarkId::new("batched", &id), |b| {
                b.iter(|| black_box(prepared.sums_batched(&cases, &spec)))
            });
        }
    }
    group.finish();
}

fn interp(c: &mut Criterion) {
    let mi = int_machine();
    bench_machine::<i32>(c, "i32", &mi, |n| cases(n, 1, |r| r.random_range(-1000..1000)));
    let mf = float_machine();
    bench_machine::<f32>(c, "f32", &mf, |n| cases(n, 2, |r| r.random_range(-3.0f32..3.0)));
}

criterion_group!(benches, interp);
criterion_main!(benches);
