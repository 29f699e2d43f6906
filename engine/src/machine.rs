//! Register machines: which registers a program sees, which operations it may use, and the
//! exact arithmetic of each operation (the reference semantics every backend must match).
//!
//! Register numbering is `[calculation | outputs | inputs]`: `r0..c` are calculation
//! registers (`a`, `b`, `c`, ... as in the paper's listing), the next `o` are the named outputs
//! (`motor1`, `motor2`, `y`, ...), the last `i` are the read-only inputs (`s0..s7`, `x`, ...).
//! Calculation and output registers start every fitness case at zero. A program's result is
//! the final value of its output registers.
//!
//! Constants (float machine): the 13-bit immediate of an instruction indexes the run's
//! constant table. [`ConstantTable::draw`] fills it from the run seed: the first entries are
//! fixed "useful" values (0, 1, 2, 3, 0.5, 10, pi, e, -1), the rest uniform in
//! `[-range, range]` rounded to 3 decimals, so that printed programs stay readable. Mutation of
//! a constant changes which entry an instruction points at.

use std::collections::HashSet;

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::approx;
use crate::isa::{MAX_REGISTERS, Op};

/// Which arithmetic the machine does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// 32-bit two's-complement integers, the paper's machine.
    I32,
    /// IEEE-754 single precision, for general symbolic regression.
    F32,
}

impl Kind {
    pub const fn is_float(self) -> bool {
        matches!(self, Kind::F32)
    }
    /// Whether a machine of this kind may have `op`.
    pub const fn allows(self, op: Op) -> bool {
        match self {
            Kind::I32 => !op.is_float_only(),
            Kind::F32 => !op.is_integer_only(),
        }
    }
    /// Every operation a machine of this kind may have, in [`Op::ALL`]'s order.
    pub fn ops(self) -> Vec<Op> {
        Op::ALL.into_iter().filter(|&op| self.allows(op)).collect()
    }
    pub const fn name(self) -> &'static str {
        match self {
            Kind::I32 => "i32",
            Kind::F32 => "f32",
        }
    }
}

impl std::str::FromStr for Kind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "i32" => Ok(Kind::I32),
            "f32" => Ok(Kind::F32),
            other => Err(format!("unknown machine '{other}' (allowed: i32, f32)")),
        }
    }
}

/// Everything needed to decode and run a program: saved with every model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineSpec {
    pub kind: Kind,
    /// Number of calculation registers (the paper uses five: a..e).
    pub calc_registers: usize,
    /// Names of the read-only input registers, in register order.
    pub inputs: Vec<String>,
    /// Names of the output registers, in register order.
    pub outputs: Vec<String>,
    /// The function set.
    pub ops: Vec<Op>,
    /// Float machine only: the constant table indexed by immediates.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub constants: Vec<f32>,
}

/// Why a machine description is unusable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MachineError {
    #[error("machine.calc_registers = {0}: must be 1..=26")]
    CalcRegisters(usize),
    #[error("machine.outputs: at least one output is needed")]
    NoOutputs,
    #[error(
        "machine has {0} registers (calculation + outputs + inputs), the 5-bit register fields allow at most 32"
    )]
    TooManyRegisters(usize),
    #[error("machine.ops: empty function set")]
    NoOps,
    #[error("machine.ops: '{0}' is not available on the {1} machine")]
    OpNotAllowed(&'static str, &'static str),
    #[error("machine.ops: '{0}' is listed twice")]
    DuplicateOp(&'static str),
    #[error("machine.constants: the f32 machine needs 1..=8192 constants, got {0}")]
    Constants(usize),
    #[error("machine.constants: the i32 machine uses immediates directly and takes no table")]
    IntConstants,
    #[error("machine: register name '{0}' is used twice")]
    DuplicateName(String),
}

impl MachineSpec {
    /// The paper's integer machine: ADD SUB MUL SHL SHR AND OR XOR, five calculation registers.
    pub fn nordin(inputs: Vec<String>, outputs: Vec<String>) -> MachineSpec {
        MachineSpec {
            kind: Kind::I32,
            calc_registers: 5,
            inputs,
            outputs,
            ops: vec![Op::Add, Op::Sub, Op::Mul, Op::Shl, Op::Shr, Op::And, Op::Or, Op::Xor],
            constants: Vec::new(),
        }
    }

    /// A float machine with `+ - * /` and the given constant table.
    pub fn float(inputs: Vec<String>, outputs: Vec<String>, constants: Vec<f32>) -> MachineSpec {
        MachineSpec {
            kind: Kind::F32,
            calc_registers: 5,
            inputs,
            outputs,
            ops: vec![Op::Add, Op::Sub, Op::Mul, Op::Div],
            constants,
        }
    }

    pub fn validate(&self) -> Result<(), MachineError> {
        if !(1..=26).contains(&self.calc_registers) {
            return Err(MachineError::CalcRegisters(self.calc_registers));
        }
        if self.outputs.is_empty() {
            return Err(MachineError::NoOutputs);
        }
        if self.register_count() > MAX_REGISTERS {
            return Err(MachineError::TooManyRegisters(self.register_count()));
        }
        if self.ops.is_empty() {
            return Err(MachineError::NoOps);
        }
        for (k, op) in self.ops.iter().enumerate() {
            if !self.kind.allows(*op) {
                return Err(MachineError::OpNotAllowed(op.name(), self.kind.name()));
            }
            if self.ops[..k].contains(op) {
                return Err(MachineError::DuplicateOp(op.name()));
            }
        }
        match self.kind {
            Kind::F32 if self.constants.is_empty() || self.constants.len() > 8192 => {
                return Err(MachineError::Constants(self.constants.len()));
            }
            Kind::I32 if !self.constants.is_empty() => return Err(MachineError::IntConstants),
            _ => {}
        }
        // Calculation-register names are chosen to differ from each other and from every
        // input and output name (see `calc_name`), so only outputs and inputs can clash;
        // checking just those (in register order) finds the same first duplicate without
        // building every name, which the JIT's per-program checks would pay for.
        let mut names: HashSet<&str> = HashSet::with_capacity(self.register_count());
        for name in self.outputs.iter().chain(&self.inputs) {
            if !names.insert(name) {
                return Err(MachineError::DuplicateName(name.clone()));
            }
        }
        Ok(())
    }

    pub fn register_count(&self) -> usize {
        self.calc_registers + self.outputs.len() + self.inputs.len()
    }

    /// Registers an instruction may write: calculation registers and outputs.
    pub fn writable(&self) -> usize {
        self.calc_registers + self.outputs.len()
    }

    pub fn first_output(&self) -> usize {
        self.calc_registers
    }

    pub fn first_input(&self) -> usize {
        self.calc_registers + self.outputs.len()
    }

    /// Calculation registers are `a`, `b`, `c`, ... as in the paper's listing, unless an input
    /// or output already uses one of those names: then they are `r0`, `r1`, ... (prefixed with
    /// `_` until no name clashes), so listings stay unambiguous.
    fn calc_name(&self, r: usize) -> String {
        let named = |n: &str| self.inputs.iter().chain(&self.outputs).any(|x| x == n);
        let letters =
            (0..self.calc_registers).all(|k| !named(&((b'a' + k as u8) as char).to_string()));
        if letters {
            return ((b'a' + r as u8) as char).to_string();
        }
        let mut prefix = String::from("r");
        while (0..self.calc_registers).any(|k| named(&format!("{prefix}{k}"))) {
            prefix.insert(0, '_');
        }
        format!("{prefix}{r}")
    }

    /// The name of a register as the disassembler prints it.
    pub fn register_name(&self, r: u8) -> String {
        let r = r as usize;
        if r < self.calc_registers {
            self.calc_name(r)
        } else if r < self.first_input() {
            self.outputs[r - self.calc_registers].clone()
        } else {
            self.inputs.get(r - self.first_input()).cloned().unwrap_or_else(|| format!("r{r}"))
        }
    }
}

/// How the constant table of a float run is drawn.
pub struct ConstantTable;

impl ConstantTable {
    /// Fixed values that make short exact solutions reachable.
    pub const FIXED: [f32; 9] =
        [0.0, 1.0, 2.0, 3.0, 0.5, 10.0, std::f32::consts::PI, std::f32::consts::E, -1.0];

    /// `size` constants: the fixed values first, then uniform in `[-range, range]` rounded to
    /// three decimals, drawn from `seed`.
    pub fn draw(size: usize, range: f32, seed: u64) -> Vec<f32> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0xC05_7A77_AB1E);
        let mut table: Vec<f32> = Self::FIXED.iter().copied().take(size).collect();
        while table.len() < size {
            let v: f32 = rng.random_range(-range..=range);
            table.push((v * 1000.0).round() / 1000.0);
        }
        table
    }
}

/// A machine word type: the values registers hold, with the reference semantics of every
/// operation. The JIT must reproduce these bit for bit.
pub trait Value: Copy + Default + PartialEq + Send + Sync + std::fmt::Debug + 'static {
    const KIND: Kind;
    /// `dst = a op b` (binary) or `dst = op(a)` (unary; `b` is ignored).
    fn apply(op: Op, a: Self, b: Self) -> Self;
    /// The value an immediate stands for.
    fn immediate(imm: u16, constants: &[f32]) -> Self;
    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
}

impl Value for i32 {
    const KIND: Kind = Kind::I32;

    #[inline(always)]
    fn apply(op: Op, a: i32, b: i32) -> i32 {
        match op {
            Op::Add => a.wrapping_add(b),
            Op::Sub => a.wrapping_sub(b),
            Op::Mul => a.wrapping_mul(b),
            Op::Div => int_div(a, b),
            Op::Shl => a.wrapping_shl(b as u32 & 31),
            Op::Shr => ((a as u32) >> (b as u32 & 31)) as i32,
            Op::And => a & b,
            Op::Or => a | b,
            Op::Xor => a ^ b,
            // Float-only operations never decode on the integer machine.
            _ => 0,
        }
    }

    #[inline(always)]
    fn immediate(imm: u16, _: &[f32]) -> i32 {
        imm as i32
    }

    fn from_f64(v: f64) -> i32 {
        v as i32
    }

    fn to_f64(self) -> f64 {
        self as f64
    }
}

/// Protected integer division: `x / 0 = 0`, `INT_MIN / -1 = INT_MIN` (wrapping), otherwise
/// truncating division.
#[inline(always)]
pub fn int_div(a: i32, b: i32) -> i32 {
    if b == 0 { 0 } else { a.wrapping_div(b) }
}

impl Value for f32 {
    const KIND: Kind = Kind::F32;

    #[inline(always)]
    fn apply(op: Op, a: f32, b: f32) -> f32 {
        match op {
            Op::Add => a + b,
            Op::Sub => a - b,
            Op::Mul => a * b,
            Op::Div => float_div(a, b),
            Op::Sin => f32_sin(a),
            Op::Cos => f32_cos(a),
            Op::Exp => f32_exp(a),
            Op::Log => f32_log(a),
            Op::Sqrt => a.abs().sqrt(),
            Op::Abs => a.abs(),
            Op::Aq => analytic_quotient(a, b),
            // Integer-only operations never decode on the float machine.
            _ => 0.0,
        }
    }

    #[inline(always)]
    fn immediate(imm: u16, constants: &[f32]) -> f32 {
        constants[imm as usize]
    }

    fn from_f64(v: f64) -> f32 {
        v as f32
    }

    fn to_f64(self) -> f64 {
        self as f64
    }
}

/// Analytic quotient `a / sqrt(1 + b²)`, evaluated in exactly this order (the JIT emits the
/// same four IEEE operations: no fused multiply-add).
#[inline(always)]
pub fn analytic_quotient(a: f32, b: f32) -> f32 {
    a / (1.0 + b * b).sqrt()
}

/// Protected division (Koza's): `x / 0 = 1` (for both signed zeros); NaN operands propagate.
#[inline(always)]
pub fn float_div(a: f32, b: f32) -> f32 {
    if b == 0.0 { 1.0 } else { a / b }
}

// The transcendental functions are out-of-line `extern "C"` functions so that the Cranelift
// tier can call exactly the code the interpreter runs; the x86 tier emits the same sequence
// of IEEE operations in vector form (`crate::approx`). Bit-identical results by construction.

/// `sin(x)` as every backend computes it: [`approx::sin`].
pub extern "C" fn f32_sin(x: f32) -> f32 {
    approx::sin(x)
}

/// `cos(x)` as every backend computes it: [`approx::cos`].
pub extern "C" fn f32_cos(x: f32) -> f32 {
    approx::cos(x)
}

/// `exp(x)` (overflows to +inf, underflows gradually to 0): [`approx::exp`].
pub extern "C" fn f32_exp(x: f32) -> f32 {
    approx::exp(x)
}

/// Protected logarithm: `log|x|`, and `log 0 = 0` ([`approx::log`]).
pub extern "C" fn f32_log(x: f32) -> f32 {
    approx::log(x)
}
