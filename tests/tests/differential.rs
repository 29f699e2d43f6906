//! Differential property tests: the JIT against the scalar and batched interpreter, bit for bit.
//!
//! Random programs come from raw words through `isa::repair` and from valid fields; inputs mix
//! edge values (0, ±1, INT_MIN/MAX, NaN, ±inf, ±0, subnormals, f32::MAX) with random ones;
//! case counts 0..=37 exercise the SIMD body and the padded tail, plus some larger counts.
//! Every op of each machine is enabled. Each proptest case checks predict and the three fused
//! reductions (see `evojit_jit::diff::check`).
//!
//! A failing input is saved (proptest failure persistence) to
//! `tests/proptest-regressions/tests/differential.txt`, which is committed: every later run
//! replays it first. The x86 tier's AVX2 paths (VEX, registers 0..15) are tested on every
//! x86-64 host; its AVX-512VL paths (EVEX, registers 16..31) only where the CPU has them,
//! detected at run time: `x86_tier_paths_on_this_host` says on stderr which ran.

use std::io::Write;
use std::sync::LazyLock;

use evojit_engine::edge::f32_edges_and;
use evojit_engine::isa::{self, Instr, Op, Operand};
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_engine::{Cases, Program};
use evojit_jit::linear::x86;
use evojit_jit::{JitEvaluator, JitSettings, diff, workload};
use proptest::prelude::*;
use proptest::test_runner::{FailurePersistence, FileFailurePersistence};

/// Saves failing inputs beside the crate (`tests/proptest-regressions/`), to be committed.
fn persistence() -> Option<Box<dyn FailurePersistence>> {
    Some(Box::new(FileFailurePersistence::SourceParallel("proptest-regressions")))
}

static JIT: LazyLock<JitEvaluator> = LazyLock::new(JitEvaluator::new);

/// The other code-generation settings (tiers, group counts, vector widths, register
/// allocators, optimiser), each checked on fewer programs.
static VARIANTS: LazyLock<Vec<JitEvaluator>> = LazyLock::new(|| {
    let d = JitSettings::default();
    [
        JitSettings { x86: false, ..d.clone() },
        JitSettings { x86_groups: 1, ..d.clone() },
        JitSettings { x86_groups: 3, ..d.clone() },
        JitSettings { x86_groups: 4, ..d.clone() },
        JitSettings { x86_wide: false, ..d.clone() },
        JitSettings { x86_wide: false, x86_groups: 2, ..d.clone() },
        JitSettings { x86_wide: false, x86_groups: 4, ..d.clone() },
        JitSettings { x86_groups: 2, ..d.clone() },
        // Without registers 16..31 (an AVX2-only host), machines with more than 14
        // writable registers in all groups take the allocator.
        JitSettings { x86_evex: false, x86_groups: 1, ..d.clone() },
        JitSettings { x86_evex: false, x86_groups: 2, ..d.clone() },
        JitSettings { x86_evex: false, x86_groups: 3, ..d.clone() },
        JitSettings { x86_evex: false, x86_groups: 4, ..d.clone() },
        JitSettings::tuned(),
        JitSettings { groups: 1, ..d.clone() },
        JitSettings { groups: 4, ..d.clone() },
        JitSettings { opt_speed: true, reload_inputs: true, ..d.clone() },
        JitSettings { groups: 3, rematerialize_constants: true, single_pass: false, ..d },
    ]
    .into_iter()
    .map(|s| JitEvaluator::with_settings(s).expect("host ISA"))
    .collect()
});

const INT_EDGE: [i32; 14] =
    [0, 1, -1, i32::MIN, i32::MAX, i32::MIN + 1, 2, 31, 32, 33, -31, -32, 0x7fff, 8191];
const FLOAT_EDGE: [f32; 22] = f32_edges_and([
    -f32::NAN,
    -1.0e-40,
    f32::MIN_POSITIVE,
    f32::MAX,
    f32::MIN,
    0.5,
    2.0,
    1.0e-30,
    88.7,
    89.0,
    -104.0,
    std::f32::consts::PI,
    1.0e30,
    -7.5,
]);

fn machine(kind: Kind, calc: usize, inputs: usize, outputs: usize) -> MachineSpec {
    workload::full_machine(kind, calc, inputs, outputs, &FLOAT_EDGE)
}

fn int_value() -> impl Strategy<Value = i32> {
    prop_oneof![
        3 => prop::sample::select(INT_EDGE.to_vec()),
        2 => any::<i32>(),
        2 => -40..40i32,
    ]
}

fn float_value() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => prop::sample::select(FLOAT_EDGE.to_vec()),
        1 => any::<u32>().prop_map(f32::from_bits),
        2 => -10.0..10.0f32,
    ]
}

fn case_count() -> impl Strategy<Value = usize> {
    prop_oneof![8 => 0..=37usize, 2 => 38..=200usize, 1 => 500..=1100usize]
}

/// A word: raw random bits (to be repaired) or a valid instruction built from fields.
fn word(kind: Kind, ops: Option<&'static [Op]>) -> impl Strategy<Value = u32> {
    let ops = ops.map_or_else(|| kind.ops(), <[Op]>::to_vec);
    prop_oneof![
        1 => any::<u32>(),
        3 => (prop::sample::select(ops), 0..32u8, 0..32u8, 0..32u8, any::<bool>(), 0..8192u16).prop_map(
            |(op, dst, src1, r2, imm, v)| isa::encode(&Instr {
                op,
                dst,
                src1,
                src2: if imm { Operand::Imm(v) } else { Operand::Reg(r2) },
            })
        ),
    ]
}

fn scenario<T: evojit_jit::JitValue + std::fmt::Debug>(
    kind: Kind,
    value: fn() -> BoxedStrategy<T>,
) -> impl Strategy<Value = (MachineSpec, Program, Cases<T>)> {
    scenario_with(kind, None, 1..=6, 0..=40, value)
}

/// Scenarios on machines with `ops` only (all of the machine's when `None`).
fn scenario_with<T: evojit_jit::JitValue + std::fmt::Debug>(
    kind: Kind,
    ops: Option<&'static [Op]>,
    calc: std::ops::RangeInclusive<usize>,
    len: std::ops::RangeInclusive<usize>,
    value: fn() -> BoxedStrategy<T>,
) -> impl Strategy<Value = (MachineSpec, Program, Cases<T>)> {
    let words = prop::collection::vec(word(kind, ops), len);
    (calc, 1..=4usize, 1..=3usize, case_count(), words)
        .prop_flat_map(move |(calc, inputs, outputs, n, words)| {
            let mut m = machine(kind, calc, inputs, outputs);
            if let Some(ops) = ops {
                m.ops = ops.to_vec();
            }
            let code: Vec<u32> = words.iter().map(|&w| isa::repair(w, &m)).collect();
            let program = Program::load(code, &m).expect("repaired words are valid");
            (
                Just(m),
                Just(program),
                prop::collection::vec(prop::collection::vec(value(), n), inputs),
                prop::collection::vec(value(), n),
            )
        })
        .prop_map(|(m, p, cols, target)| (m, p, Cases::new(cols, target).expect("equal columns")))
}

fn ints() -> BoxedStrategy<i32> {
    int_value().boxed()
}
fn floats() -> BoxedStrategy<f32> {
    float_value().boxed()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2500, max_shrink_iters: 2000, failure_persistence: persistence(), ..ProptestConfig::default() })]

    #[test]
    fn jit_matches_interpreter_i32((m, p, cases) in scenario::<i32>(Kind::I32, ints)) {
        let r = diff::check(&JIT, &m, &p, &cases);
        prop_assert!(r.is_ok(), "{}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }

    #[test]
    fn jit_matches_interpreter_f32((m, p, cases) in scenario::<f32>(Kind::F32, floats)) {
        let r = diff::check(&JIT, &m, &p, &cases);
        prop_assert!(r.is_ok(), "{}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, max_shrink_iters: 2000, failure_persistence: persistence(), ..ProptestConfig::default() })]

    #[test]
    fn settings_variants_match_interpreter_i32(v in 0..17usize, (m, p, cases) in scenario::<i32>(Kind::I32, ints)) {
        let r = diff::check(&VARIANTS[v], &m, &p, &cases);
        prop_assert!(r.is_ok(), "variant {v}: {}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }

    #[test]
    fn settings_variants_match_interpreter_f32(v in 0..17usize, (m, p, cases) in scenario::<f32>(Kind::F32, floats)) {
        let r = diff::check(&VARIANTS[v], &m, &p, &cases);
        prop_assert!(r.is_ok(), "variant {v}: {}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }
}

/// The x86 tier must really have compiled the program under test: these machines use its
/// operations only, and it runs on every x86-64 CI machine (AVX2).
fn assert_x86<T: evojit_jit::JitValue>(m: &MachineSpec, p: &Program) {
    let code = p.effective(m).expect("valid");
    assert!(x86::host_supported(), "the x86 tier needs x86-64 + AVX2");
    assert!(
        x86::supports::<T>(&code, m, evojit_jit::Entry::Predict),
        "program outside the x86 tier: {code:?}"
    );
    assert_eq!(JIT.tier::<T>(m, &code, evojit_jit::Entry::Predict), evojit_jit::linear::Tier::X86);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, max_shrink_iters: 2000, failure_persistence: persistence(), ..ProptestConfig::default() })]

    /// Long programs over many registers, so that the x86 tier's allocator spills.
    #[test]
    fn x86_tier_matches_interpreter_i32((m, p, cases) in scenario_with::<i32>(Kind::I32, Some(x86::ops(Kind::I32)), 1..=16, 0..=160, ints)) {
        assert_x86::<i32>(&m, &p);
        let r = diff::check(&JIT, &m, &p, &cases);
        prop_assert!(r.is_ok(), "{}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }

    #[test]
    fn x86_tier_matches_interpreter_f32((m, p, cases) in scenario_with::<f32>(Kind::F32, Some(x86::ops(Kind::F32)), 1..=16, 0..=160, floats)) {
        assert_x86::<f32>(&m, &p);
        let r = diff::check(&JIT, &m, &p, &cases);
        prop_assert!(r.is_ok(), "{}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }

    #[test]
    fn x86_tier_groups_match_interpreter_f32(v in 1..12usize, (m, p, cases) in scenario_with::<f32>(Kind::F32, Some(x86::ops(Kind::F32)), 1..=16, 0..=160, floats)) {
        assert_x86::<f32>(&m, &p);
        let r = diff::check(&VARIANTS[v], &m, &p, &cases);
        prop_assert!(r.is_ok(), "variant {v}: {}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }

    #[test]
    fn x86_tier_groups_match_interpreter_i32(v in 1..12usize, (m, p, cases) in scenario_with::<i32>(Kind::I32, Some(x86::ops(Kind::I32)), 1..=16, 0..=160, ints)) {
        assert_x86::<i32>(&m, &p);
        let r = diff::check(&VARIANTS[v], &m, &p, &cases);
        prop_assert!(r.is_ok(), "variant {v}: {}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }
}

/// Which of the x86 tier's register paths this host runs, said on stderr where every run's
/// log shows it (written to the stream directly, outside the test harness's capture), and
/// checked: a machine whose 4 groups need more than 14 vector registers gets EVEX code (with
/// registers 16..31) exactly when the host has AVX-512VL, and VEX code with the allocator
/// otherwise; both compute the interpreter's values (the property tests above run both
/// through `VARIANTS`).
#[test]
fn x86_tier_paths_on_this_host() {
    assert!(x86::host_supported(), "the x86 tier needs x86-64 + AVX2");
    let evex = x86::evex_supported();
    let mut m = machine(Kind::F32, 6, 2, 1);
    m.ops = x86::ops(Kind::F32).to_vec();
    // 6 calculation registers + 1 output = 7 writable, × 4 groups = 28 registers.
    let code: Vec<Instr> = (0..7u8)
        .map(|r| Instr { op: Op::Mul, dst: r, src1: 7, src2: Operand::Reg(8) })
        .chain((0..6u8).map(|r| Instr { op: Op::Add, dst: 6, src1: 6, src2: Operand::Reg(r) }))
        .collect();
    let entry = evojit_jit::Entry::Predict;
    let compile = |evex| x86::compile::<f32>(&code, &m, entry, 4, true, evex).unwrap().unwrap();
    let (with, without) = (compile(true).bytes, compile(false).bytes);
    assert_eq!(with != without, evex, "EVEX code exactly where the host has AVX-512VL");
    let p = Program::new(code.iter().map(isa::encode).collect());
    let cases = Cases::new(
        vec![(0..40).map(|k| k as f32 * 0.25).collect(), (0..40).map(|k| 1.0 - k as f32).collect()],
        (0..40).map(|k| k as f32).collect(),
    )
    .expect("equal columns");
    for s in [true, false] {
        let settings = JitSettings { x86_groups: 4, x86_evex: s, ..JitSettings::default() };
        let jit = JitEvaluator::with_settings(settings).expect("host ISA");
        diff::check(&jit, &m, &p, &cases).expect("matches the interpreter");
    }
    let avx512 = if evex {
        "tested (host has avx512f+vl+dq)"
    } else {
        "SKIPPED: this host lacks avx512f/avx512vl/avx512dq, so only the AVX2 paths ran"
    };
    let _ = writeln!(
        std::io::stderr(),
        "differential: x86 tier AVX2 paths (VEX, registers 0..15): tested; \
         AVX-512VL paths (EVEX, registers 16..31): {avx512}"
    );
}

/// Transcendental-heavy programs: `sin cos exp log` run in the x86 tier as vector
/// approximations that must agree with the engine's scalar ones (`evojit_engine::approx`) bit
/// for bit, on every register path; inputs reach beyond the functions' accurate domains.
const TRANSCENDENTAL_OPS: [Op; 7] = [Op::Sin, Op::Cos, Op::Exp, Op::Log, Op::Add, Op::Mul, Op::Sub];

fn wide_floats() -> BoxedStrategy<f32> {
    prop_oneof![3 => float_value(), 2 => -1.0e4..1.0e4f32, 2 => -120.0..120.0f32].boxed()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, max_shrink_iters: 2000, failure_persistence: persistence(), ..ProptestConfig::default() })]

    #[test]
    fn x86_tier_transcendentals_match_interpreter(v in 0..17usize, (m, p, cases) in scenario_with::<f32>(Kind::F32, Some(&TRANSCENDENTAL_OPS), 1..=16, 0..=60, wide_floats)) {
        assert_x86::<f32>(&m, &p);
        let r = diff::check(&VARIANTS[v], &m, &p, &cases);
        prop_assert!(r.is_ok(), "variant {v}: {}\nmachine {:?}\nprogram {:?}", r.unwrap_err(), m, p.code);
    }
}

/// `y = op(x)` for each transcendental over the edge values and 2^16 bit patterns spread over
/// all of f32 (every sign, exponent, NaN payload region), on every settings variant.
#[test]
fn x86_tier_transcendentals_on_spread_bit_patterns() {
    let mut m = machine(Kind::F32, 1, 1, 1);
    let xs: Vec<f32> = FLOAT_EDGE
        .iter()
        .copied()
        .chain((0..1u32 << 16).map(|k| f32::from_bits(k.wrapping_mul(0x9E37_79B9) ^ k)))
        .collect();
    let cases = Cases::new(vec![xs.clone()], xs).expect("equal columns");
    for op in [Op::Sin, Op::Cos, Op::Exp, Op::Log] {
        m.ops = vec![op];
        let code = vec![isa::encode(&Instr { op, dst: 1, src1: 2, src2: Operand::Reg(0) })];
        let p = Program::load(code, &m).expect("valid");
        assert_x86::<f32>(&m, &p);
        for (v, jit) in VARIANTS.iter().enumerate() {
            let r = diff::check(jit, &m, &p, &cases);
            assert!(r.is_ok(), "{op:?}, variant {v}: {}", r.unwrap_err());
        }
    }
}
