//! Shared decoding of fuzz input: a header picks the machine shape and case count, then
//! input values, then genome words (each repaired for the machine).

use evojit_engine::machine::{Kind, MachineSpec};
use evojit_engine::{Cases, Op};
use evojit_jit::{JitEvaluator, JitValue, diff};

pub fn machine(kind: Kind, calc: usize, inputs: usize, outputs: usize) -> MachineSpec {
    MachineSpec {
        kind,
        calc_registers: calc,
        inputs: (0..inputs).map(|k| format!("x{k}")).collect(),
        outputs: (0..outputs).map(|k| format!("y{k}")).collect(),
        ops: match kind {
            Kind::I32 => {
                vec![Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Shl, Op::Shr, Op::And, Op::Or, Op::Xor]
            }
            Kind::F32 => vec![
                Op::Add,
                Op::Sub,
                Op::Mul,
                Op::Div,
                Op::Sin,
                Op::Cos,
                Op::Exp,
                Op::Log,
                Op::Sqrt,
                Op::Abs,
                Op::Aq,
            ],
        },
        constants: match kind {
            Kind::I32 => Vec::new(),
            Kind::F32 => vec![
                0.0,
                -0.0,
                1.0,
                -1.0,
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                1e-40,
                f32::MAX,
                0.5,
                2.0,
                3.5,
            ],
        },
    }
}

pub fn run<T: JitValue>(data: &[u8], kind: Kind, from_bits: fn(u32) -> T) {
    if data.len() < 4 {
        return;
    }
    // Bit 7 of the first byte restricts the machine to the direct x86-64 tier's operations,
    // so that half of the inputs exercise that tier rather than Cranelift.
    let direct_only = data[0] & 0x80 != 0;
    let calc = 1 + (data[0] & 0x7F) as usize % 12;
    let inputs = 1 + data[1] as usize % 4;
    let outputs = 1 + data[2] as usize % 3;
    let n = data[3] as usize % 48;
    let mut m = machine(kind, calc, inputs, outputs);
    if direct_only {
        m.ops = evojit_jit::linear::direct::ops(kind).to_vec();
    }
    let rest = &data[4..];
    // Values: one 32-bit word per case per column (wrapping over the available bytes).
    let values_len = (4 * n * (inputs + 1)).min(rest.len() / 2 / 4 * 4);
    let (vals, genome) = rest.split_at(values_len);
    let word = |k: usize| -> T {
        if vals.len() < 4 {
            return from_bits(k as u32);
        }
        let i = (4 * k) % (vals.len() / 4 * 4);
        from_bits(u32::from_le_bytes([vals[i], vals[i + 1], vals[i + 2], vals[i + 3]]))
    };
    let cols = (0..inputs).map(|c| (0..n).map(|k| word(c * n + k)).collect()).collect();
    let target = (0..n).map(|k| word(inputs * n + k)).collect();
    let cases = Cases::new(cols, target).expect("equal columns");
    let program = diff::program_from_bytes(genome, &m);
    thread_local! {
        static JIT: JitEvaluator = JitEvaluator::new();
    }
    JIT.with(|jit| {
        if let Err(e) = diff::check(jit, &m, &program, &cases) {
            panic!("mismatch: {e}\nmachine {m:?}\nprogram {:?}", program.code);
        }
    });
}
