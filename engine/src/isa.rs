//! The instruction word: how one 32-bit gene encodes one register-machine instruction.
//!
//! The layout mirrors SPARC "format 3" (arithmetic/logic), as Nordin's genomes were real
//! SPARC machine code:
//!
//! ```text
//!  31 30 | 29 .. 25 | 24 .. 19 | 18 .. 14 | 13 | 12 ..  5 | 4 .. 0
//!   op   |    rd    |   op3    |   rs1    | i  | reserved |  rs2      (i = 0: register operand)
//!   op   |    rd    |   op3    |   rs1    | i  |      imm13          (i = 1: immediate 0..8191)
//! ```
//!
//! * `op` is always `0b10` (SPARC's arithmetic class); any other value is invalid.
//! * `op3` selects the operation ([`Op::op3`]); the integer codes are SPARC's own
//!   (ADD 0x00, AND 0x01, OR 0x02, XOR 0x03, SUB 0x04, SMUL 0x0B, SDIV 0x0F, SLL 0x25,
//!   SRL 0x26); the float functions use codes of evojit's own in 0x28..0x2E.
//! * `rd` must be a writable register (calculation or output), `rs1`/`rs2` any register.
//! * With `i = 0` the reserved bits 12..5 must be zero; unary operations (float functions)
//!   read only `rs1` and need `i = 0, rs2 = 0`, so every instruction has exactly one word.
//! * `imm13` is zero-extended (the paper's "integers in the range 0-8192"). On the integer
//!   machine it is the operand itself; on the float machine it indexes the run's constant table.
//!
//! Because every field is checked, a word either decodes to exactly one valid instruction for
//! its machine or is rejected; [`repair`] maps any word to the nearest valid one (it keeps every
//! in-range field and folds the others into range), which is what mutation relies on.

use serde::{Deserialize, Serialize};

use crate::machine::MachineSpec;

/// The arithmetic class that every valid word carries in bits 31..30.
pub const OP_CLASS: u32 = 0b10;
/// Largest immediate (13 bits, zero-extended).
pub const IMM_MAX: u16 = 8191;
/// Register numbers are 5 bits wide.
pub const MAX_REGISTERS: usize = 32;

/// One operation of a register machine. Which ones a machine offers is part of its spec.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Op {
    Add,
    Sub,
    Mul,
    Div,
    Shl,
    Shr,
    And,
    Or,
    Xor,
    Sin,
    Cos,
    Exp,
    Log,
    Sqrt,
    Abs,
    /// Analytic quotient `a / sqrt(1 + b²)` (Ni, Drieberg & Rockett 2013): a smooth
    /// division without poles, which generalises better than protected division.
    Aq,
}

impl Op {
    pub const ALL: [Op; 16] = [
        Op::Add,
        Op::Sub,
        Op::Mul,
        Op::Div,
        Op::Shl,
        Op::Shr,
        Op::And,
        Op::Or,
        Op::Xor,
        Op::Sin,
        Op::Cos,
        Op::Exp,
        Op::Log,
        Op::Sqrt,
        Op::Abs,
        Op::Aq,
    ];

    /// The SPARC-style `op3` code of this operation.
    pub const fn op3(self) -> u32 {
        match self {
            Op::Add => 0x00,
            Op::And => 0x01,
            Op::Or => 0x02,
            Op::Xor => 0x03,
            Op::Sub => 0x04,
            Op::Mul => 0x0B,
            Op::Div => 0x0F,
            Op::Shl => 0x25,
            Op::Shr => 0x26,
            Op::Sin => 0x28,
            Op::Cos => 0x29,
            Op::Exp => 0x2A,
            Op::Log => 0x2B,
            Op::Sqrt => 0x2C,
            Op::Abs => 0x2D,
            Op::Aq => 0x2E,
        }
    }

    pub fn from_op3(op3: u32) -> Option<Op> {
        Op::ALL.into_iter().find(|op| op.op3() == op3)
    }

    /// Unary operations read `rs1` only.
    pub const fn is_unary(self) -> bool {
        matches!(self, Op::Sin | Op::Cos | Op::Exp | Op::Log | Op::Sqrt | Op::Abs)
    }

    /// Operations that only make sense on the integer machine.
    pub const fn is_integer_only(self) -> bool {
        matches!(self, Op::Shl | Op::Shr | Op::And | Op::Or | Op::Xor)
    }

    /// Operations that only make sense on the float machine.
    pub const fn is_float_only(self) -> bool {
        self.is_unary() || matches!(self, Op::Aq)
    }

    /// The C-like operator symbol used by the disassembler (binary operations); the name for
    /// the operations it writes as calls (the unary ones and `aq`).
    pub const fn symbol(self) -> &'static str {
        match self {
            Op::Add => "+",
            Op::Sub => "-",
            Op::Mul => "*",
            Op::Div => "/",
            Op::Shl => "<<",
            Op::Shr => ">>",
            Op::And => "&",
            Op::Or => "|",
            Op::Xor => "^",
            Op::Sin | Op::Cos | Op::Exp | Op::Log | Op::Sqrt | Op::Abs | Op::Aq => self.name(),
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            Op::Add => "add",
            Op::Sub => "sub",
            Op::Mul => "mul",
            Op::Div => "div",
            Op::Shl => "shl",
            Op::Shr => "shr",
            Op::And => "and",
            Op::Or => "or",
            Op::Xor => "xor",
            Op::Sin => "sin",
            Op::Cos => "cos",
            Op::Exp => "exp",
            Op::Log => "log",
            Op::Sqrt => "sqrt",
            Op::Abs => "abs",
            Op::Aq => "aq",
        }
    }
}

/// The second operand of a binary instruction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Operand {
    Reg(u8),
    /// The raw 13-bit immediate (a value on the integer machine, a constant-table index on
    /// the float machine).
    Imm(u16),
}

/// A decoded, validated instruction: `dst = src1 op src2` (or `dst = op(src1)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Instr {
    pub op: Op,
    pub dst: u8,
    pub src1: u8,
    /// For unary operations this is `Operand::Reg(0)` and is never read.
    pub src2: Operand,
}

impl Instr {
    /// The registers this instruction reads.
    pub fn reads(&self) -> impl Iterator<Item = u8> {
        let second = match (self.op.is_unary(), self.src2) {
            (false, Operand::Reg(r)) => Some(r),
            _ => None,
        };
        std::iter::once(self.src1).chain(second)
    }
}

/// The raw fields of a word, before any validation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fields {
    pub op: u32,
    pub rd: u32,
    pub op3: u32,
    pub rs1: u32,
    pub i: u32,
    pub reserved: u32,
    pub rs2: u32,
    pub imm13: u32,
}

impl Fields {
    pub const fn split(word: u32) -> Fields {
        Fields {
            op: word >> 30,
            rd: (word >> 25) & 0x1F,
            op3: (word >> 19) & 0x3F,
            rs1: (word >> 14) & 0x1F,
            i: (word >> 13) & 1,
            reserved: (word >> 5) & 0xFF,
            rs2: word & 0x1F,
            imm13: word & 0x1FFF,
        }
    }
}

/// Packs an instruction into its word. The result decodes back to `instr` on any machine
/// that accepts the instruction.
pub fn encode(instr: &Instr) -> u32 {
    let head = (OP_CLASS << 30)
        | ((instr.dst as u32) << 25)
        | (instr.op.op3() << 19)
        | ((instr.src1 as u32) << 14);
    match (instr.op.is_unary(), instr.src2) {
        (true, _) => head,
        (false, Operand::Reg(r)) => head | (r as u32 & 0x1F),
        (false, Operand::Imm(v)) => head | (1 << 13) | (v as u32 & 0x1FFF),
    }
}

/// Why a word is not a valid instruction for a machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    #[error("bits 31..30 are {0:#b}, must be 0b10 (arithmetic class)")]
    Class(u32),
    #[error("op3 {0:#04x} is not an operation of this machine")]
    Opcode(u32),
    #[error("destination r{0} is not writable (allowed r0..r{1})")]
    Destination(u32, u32),
    #[error("source r{0} does not exist (allowed r0..r{1})")]
    Source(u32, u32),
    #[error("reserved bits 12..5 are {0:#x}, must be 0")]
    Reserved(u32),
    #[error("unary operation has a second operand field {0:#x}, must be 0")]
    UnaryOperand(u32),
    #[error("immediate {0} indexes no constant (table has {1} entries)")]
    Constant(u32, u32),
}

/// Decodes one word for `machine`, checking every field.
pub fn decode(word: u32, machine: &MachineSpec) -> Result<Instr, DecodeError> {
    let f = Fields::split(word);
    if f.op != OP_CLASS {
        return Err(DecodeError::Class(f.op));
    }
    let op = Op::from_op3(f.op3)
        .filter(|op| machine.ops.contains(op))
        .ok_or(DecodeError::Opcode(f.op3))?;
    let writable = machine.writable() as u32;
    let total = machine.register_count() as u32;
    if f.rd >= writable {
        return Err(DecodeError::Destination(f.rd, writable - 1));
    }
    if f.rs1 >= total {
        return Err(DecodeError::Source(f.rs1, total - 1));
    }
    let src2 = if op.is_unary() {
        let rest = word & 0x3FFF;
        if rest != 0 {
            return Err(DecodeError::UnaryOperand(rest));
        }
        Operand::Reg(0)
    } else if f.i == 1 {
        if machine.kind.is_float() && f.imm13 as usize >= machine.constants.len() {
            return Err(DecodeError::Constant(f.imm13, machine.constants.len() as u32));
        }
        Operand::Imm(f.imm13 as u16)
    } else {
        if f.reserved != 0 {
            return Err(DecodeError::Reserved(f.reserved));
        }
        if f.rs2 >= total {
            return Err(DecodeError::Source(f.rs2, total - 1));
        }
        Operand::Reg(f.rs2 as u8)
    };
    Ok(Instr { op, dst: f.rd as u8, src1: f.rs1 as u8, src2 })
}

/// Maps any word to a valid word for `machine`, changing as little as it can: fields already
/// in range are kept, out-of-range fields are folded into range by modulo, reserved bits are
/// cleared. `repair(w) == w` exactly when `w` is valid.
pub fn repair(word: u32, machine: &MachineSpec) -> u32 {
    let f = Fields::split(word);
    let op = match Op::from_op3(f.op3).filter(|op| machine.ops.contains(op)) {
        Some(op) => op,
        None => machine.ops[f.op3 as usize % machine.ops.len()],
    };
    let writable = machine.writable() as u32;
    let total = machine.register_count() as u32;
    let dst = (f.rd % writable) as u8;
    let src1 = (f.rs1 % total) as u8;
    let src2 = if op.is_unary() {
        Operand::Reg(0)
    } else if f.i == 1 {
        let imm = if machine.kind.is_float() {
            f.imm13 % machine.constants.len() as u32
        } else {
            f.imm13
        };
        Operand::Imm(imm as u16)
    } else {
        Operand::Reg((f.rs2 % total) as u8)
    };
    encode(&Instr { op, dst, src1, src2 })
}
