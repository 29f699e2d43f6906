//! What both code generators ([`super::codegen`], [`super::x86`]) derive from effective code
//! before emitting anything: which input columns it reads, and compile-time constant folding.
//! One definition, so the two tiers cannot disagree on what is constant.

use evojit_engine::isa::{Instr, Op, Operand};
use evojit_engine::machine::{MachineSpec, Value};

/// `used[k]`: the code reads input column `k`.
pub fn used_inputs(code: &[Instr], machine: &MachineSpec) -> Vec<bool> {
    let first = machine.first_input();
    // A register bit set first: this runs for every program compiled, and a plain loop over
    // `operands` is several times cheaper than the `reads()` iterator chain.
    let mut read = 0u64;
    for i in code {
        for r in operands(i).into_iter().flatten() {
            read |= 1 << r;
        }
    }
    (0..machine.inputs.len()).map(|k| read >> (first + k) & 1 != 0).collect()
}

/// The registers an instruction reads, as (first, second): [`Instr::reads`] as an array.
#[inline]
pub fn operands(i: &Instr) -> [Option<u8>; 2] {
    let b = match (i.op.is_unary(), i.src2) {
        (false, Operand::Reg(r)) => Some(r),
        _ => None,
    };
    [Some(i.src1), b]
}

/// The result of `a op b` if it is known at compile time (`None` = not constant). Calculation
/// registers start at zero, so much of a random genome folds. Folding uses the engine's own
/// [`Value::apply`], so it is bit-exact by construction. Besides constant operands, a
/// division by a constant zero is constant whatever the dividend (`x/0` is 1 on f32, 0 on i32).
pub fn fold<T: Value>(op: Op, a: Option<T>, b: Option<T>) -> Option<T> {
    match (a, b) {
        (Some(x), Some(y)) => Some(T::apply(op, x, y)),
        (_, Some(y)) if op == Op::Div && y.to_f64() == 0.0 => {
            Some(T::apply(Op::Div, T::default(), y))
        }
        _ => None,
    }
}
