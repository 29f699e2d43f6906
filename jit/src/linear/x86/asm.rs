//! A minimal x86-64 assembler for the x86 tier: VEX-encoded AVX/AVX2 operations on xmm
//! (128-bit) or ymm (256-bit, [`Asm::set_wide`]) registers, the handful of 64-bit integer instructions a counted loop needs, and a
//! RIP-relative constant pool placed after the code.
//!
//! Only the forms the x86 tier emits are implemented, so every encoding here is
//! exercised by the differential tests (a wrong byte shows up as a wrong lane, not silently).
//! Reference: Intel SDM vol. 2, §2.1 (ModRM/SIB), §2.3 (VEX) and §2.7 (EVEX).
//!
//! Vector registers 16..31 exist only with AVX-512 (VL for 128/256-bit operations): an
//! instruction naming one is EVEX-encoded instead ([`Asm::v3`] and the others choose), with
//! the same operation, no masking and no broadcast. Only operations marked so ([`VOp`]'s
//! `evex`) may: `vcmpps` and `vblendvps`, for one, have no EVEX form with the same semantics
//! (EVEX compares write a mask register), so they take registers 0..15 only.

/// A 64-bit general-purpose register, by hardware number (0 = rax … 15 = r15).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Gpr(pub u8);

pub const RAX: Gpr = Gpr(0);
pub const RCX: Gpr = Gpr(1);
pub const RDX: Gpr = Gpr(2);
pub const RBX: Gpr = Gpr(3);
pub const RSP: Gpr = Gpr(4);
pub const RBP: Gpr = Gpr(5);
pub const RSI: Gpr = Gpr(6);
pub const RDI: Gpr = Gpr(7);
pub const R8: Gpr = Gpr(8);
pub const R9: Gpr = Gpr(9);
pub const R10: Gpr = Gpr(10);
pub const R11: Gpr = Gpr(11);
pub const R12: Gpr = Gpr(12);
pub const R13: Gpr = Gpr(13);
pub const R14: Gpr = Gpr(14);
pub const R15: Gpr = Gpr(15);

impl Gpr {
    /// Callee-saved in the System V ABI (must be pushed before use).
    pub fn callee_saved(self) -> bool {
        matches!(self.0, 3 | 5 | 12..=15)
    }
}

/// A vector register, 0..32 (16..32 need AVX-512VL): xmm, or ymm while the assembler is wide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Xmm(pub u8);

/// A memory operand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mem {
    /// `[base + index + disp]` (scale 1).
    Base { base: Gpr, index: Option<Gpr>, disp: i32 },
    /// Entry `k` of the constant pool ([`Asm::pool_entry_bytes`] each), addressed RIP-relative.
    Const(u32),
}

impl Mem {
    pub fn at(base: Gpr, disp: i32) -> Mem {
        Mem::Base { base, index: None, disp }
    }

    pub fn indexed(base: Gpr, index: Gpr, disp: i32) -> Mem {
        Mem::Base { base, index: Some(index), disp }
    }

    /// The same location `bytes` further on (constant pool entries cannot be offset).
    pub fn offset(self, bytes: i32) -> Mem {
        match self {
            Mem::Base { base, index, disp } => Mem::Base { base, index, disp: disp + bytes },
            Mem::Const(_) => panic!("constant pool operands have no offset form"),
        }
    }
}

/// The r/m operand of a vector instruction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rm {
    Reg(Xmm),
    Mem(Mem),
}

/// VEX opcode map.
#[derive(Clone, Copy)]
pub enum Map {
    M0F = 1,
    M0F38 = 2,
    M0F3A = 3,
}

/// VEX implied prefix.
#[derive(Clone, Copy)]
pub enum Pp {
    None = 0,
    P66 = 1,
    F3 = 2,
}

/// Vector operations by (prefix, map, opcode, ModRM.reg extension).
#[derive(Clone, Copy)]
pub struct VOp {
    pp: Pp,
    map: Map,
    opcode: u8,
    /// The EVEX form (W0, full-vector memory operand) is the same operation, so the
    /// instruction may name registers 16..31. False for the compare and blend (EVEX
    /// compares write mask registers; there is no EVEX `vblendvps`), the f64 operations
    /// (EVEX.W1), the half-vector conversions (their disp8 scale differs) and the
    /// broadcast (EVEX W0 is `vbroadcasti32x2`).
    evex: bool,
}

const fn vop(pp: Pp, map: Map, opcode: u8) -> VOp {
    VOp { pp, map, opcode, evex: false }
}

/// An operation whose EVEX.W0 form is the same instruction ([`VOp::evex`]).
const fn vop_evex(pp: Pp, map: Map, opcode: u8) -> VOp {
    VOp { pp, map, opcode, evex: true }
}

pub const VMOVUPS_LOAD: VOp = vop_evex(Pp::None, Map::M0F, 0x10);
pub const VMOVUPS_STORE: VOp = vop_evex(Pp::None, Map::M0F, 0x11);
pub const VSQRTPS: VOp = vop_evex(Pp::None, Map::M0F, 0x51);
pub const VANDPS: VOp = vop_evex(Pp::None, Map::M0F, 0x54);
pub const VXORPS: VOp = vop(Pp::None, Map::M0F, 0x57);
pub const VADDPS: VOp = vop_evex(Pp::None, Map::M0F, 0x58);
pub const VMULPS: VOp = vop_evex(Pp::None, Map::M0F, 0x59);
pub const VCVTPS2PD: VOp = vop(Pp::None, Map::M0F, 0x5A);
pub const VSUBPS: VOp = vop_evex(Pp::None, Map::M0F, 0x5C);
pub const VDIVPS: VOp = vop_evex(Pp::None, Map::M0F, 0x5E);
pub const VCMPPS: VOp = vop(Pp::None, Map::M0F, 0xC2);
pub const VANDPD: VOp = vop(Pp::P66, Map::M0F, 0x54);
pub const VADDPD: VOp = vop(Pp::P66, Map::M0F, 0x58);
pub const VMULPD: VOp = vop(Pp::P66, Map::M0F, 0x59);
pub const VSUBPD: VOp = vop(Pp::P66, Map::M0F, 0x5C);
pub const VPSHIFTD_IMM: VOp = vop_evex(Pp::P66, Map::M0F, 0x72);
pub const VPCMPGTQ: VOp = vop(Pp::P66, Map::M0F38, 0x37);
pub const VPBROADCASTQ: VOp = vop(Pp::P66, Map::M0F38, 0x59);
pub const VPAND: VOp = vop_evex(Pp::P66, Map::M0F, 0xDB);
pub const VPOR: VOp = vop_evex(Pp::P66, Map::M0F, 0xEB);
pub const VPXOR: VOp = vop_evex(Pp::P66, Map::M0F, 0xEF);
pub const VPSUBD: VOp = vop_evex(Pp::P66, Map::M0F, 0xFA);
pub const VPADDD: VOp = vop_evex(Pp::P66, Map::M0F, 0xFE);
pub const VPMULLD: VOp = vop_evex(Pp::P66, Map::M0F38, 0x40);
pub const VPSRLVD: VOp = vop_evex(Pp::P66, Map::M0F38, 0x45);
pub const VPSLLVD: VOp = vop_evex(Pp::P66, Map::M0F38, 0x47);
pub const VBLENDVPS: VOp = vop(Pp::P66, Map::M0F3A, 0x4A);
pub const VCVTDQ2PD: VOp = vop(Pp::F3, Map::M0F, 0xE6);
// Used by the transcendental sequences only, in registers below 16 (VEX forms).
pub const VCVTPS2DQ: VOp = vop(Pp::P66, Map::M0F, 0x5B);
pub const VCVTDQ2PS: VOp = vop(Pp::None, Map::M0F, 0x5B);
pub const VMINPS: VOp = vop(Pp::None, Map::M0F, 0x5D);
pub const VMAXPS: VOp = vop(Pp::None, Map::M0F, 0x5F);
pub const VROUNDPS: VOp = vop(Pp::P66, Map::M0F3A, 0x08);
/// `vbroadcastss v, m32`: one f32 from memory into every lane (AVX; used by the CTRNN
/// emitter for per-weight constants, 4 bytes each instead of a 32-byte splat).
pub const VBROADCASTSS: VOp = vop(Pp::P66, Map::M0F38, 0x18);

/// ModRM.reg extensions of `VPSHIFTD_IMM`.
pub const SHIFT_RIGHT_LOGICAL: u8 = 2;
pub const SHIFT_RIGHT_ARITHMETIC: u8 = 4;
pub const SHIFT_LEFT: u8 = 6;

/// Condition codes (the low nibble of `Jcc rel32`'s second opcode byte).
#[derive(Clone, Copy)]
pub enum Cc {
    /// Unsigned below.
    B = 0x2,
    /// Unsigned above or equal.
    Ae = 0x3,
    Z = 0x4,
    /// Unsigned below or equal.
    Be = 0x6,
    /// Unsigned above.
    A = 0x7,
}

/// ModRM.mod for `[base + disp]` (base register number's low 3 bits `low`): no displacement
/// (except for rbp/r13, whose mod 00 form means RIP-relative or no base), disp8, or disp32.
#[inline(always)]
fn disp_mode(low: u8, disp: i32) -> u8 {
    if disp == 0 && low != 5 {
        0
    } else if (-128..=127).contains(&disp) {
        1
    } else {
        2
    }
}

/// The ModRM byte (with a SIB byte when there is an index or the base is rsp/r12) and the
/// displacement of `[base (+ index) + disp]`, for a ModRM.mod `mode` already chosen; `disp8`
/// is the byte a mod-01 form stores (EVEX stores `disp` scaled by the vector size).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn push_mem_operand(
    push: &mut impl FnMut(&mut u128, u64, usize),
    v: &mut u128,
    mode: u8,
    reg3: u8,
    low: u8,
    index: Option<Gpr>,
    disp8: i8,
    disp32: i32,
) {
    if index.is_some() || low == 4 {
        let sib = index.map_or(0b100, |i| i.0 & 7) << 3 | low;
        push(v, (mode << 6 | reg3 | 0b100) as u64 | (sib as u64) << 8, 2);
    } else {
        push(v, (mode << 6 | reg3 | low) as u64, 1);
    }
    match mode {
        1 => push(v, disp8 as u8 as u64, 1),
        2 => push(v, disp32 as u32 as u64, 4),
        _ => {}
    }
}

/// A forward jump whose target is bound later.
pub struct Label(usize);

/// The code buffer.
pub struct Asm {
    buf: Vec<u8>,
    /// (position of a rel32 to the constant pool, end of its instruction, pool entry).
    fixups: Vec<(usize, usize, u32)>,
    /// VEX.L of the vector instructions emitted now: 1 for 256-bit.
    l: u8,
    /// Constant pool entries are 32 bytes (ymm-sized) rather than 16.
    wide_pool: bool,
}

impl Asm {
    /// A buffer for 128-bit code, or for 256-bit code with 32-byte pool entries if `wide`.
    pub fn with_capacity(bytes: usize, wide: bool) -> Asm {
        Asm::reusing(bytes, Vec::with_capacity(bytes / 16), wide)
    }

    /// The same, keeping pool references in `fixups` (cleared): a vector an earlier
    /// [`Self::finish_parts`] gave back, so that compiling allocates only the code.
    pub fn reusing(bytes: usize, mut fixups: Vec<(usize, usize, u32)>, wide: bool) -> Asm {
        fixups.clear();
        Asm { buf: Vec::with_capacity(bytes), fixups, l: wide as u8, wide_pool: wide }
    }

    /// Emit 256-bit (ymm) vector instructions from here on, or 128-bit ones. Only a buffer
    /// created wide may switch to 256 bits (its pool entries cover a ymm operand).
    pub fn set_wide(&mut self, wide: bool) {
        assert!(!wide || self.wide_pool, "256-bit code needs 32-byte pool entries");
        self.l = wide as u8;
    }

    /// Bytes per constant pool entry.
    pub fn pool_entry_bytes(&self) -> usize {
        if self.wide_pool { 32 } else { 16 }
    }

    /// The position of the next instruction.
    pub fn pos(&self) -> usize {
        self.buf.len()
    }

    /// Appends one encoded instruction.
    fn put(&mut self, e: &Enc, fixup: Option<(usize, u32)>) {
        let at = self.buf.len();
        if let Some((rel, k)) = fixup {
            self.fixups.push((at + rel, at + e.n, k));
        }
        // A fixed-size copy compiles to one vector store; a variable-length one to memmove.
        self.buf.extend_from_slice(&e.b);
        self.buf.truncate(at + e.n);
    }

    /// A VEX-encoded instruction (128- or 256-bit per `self.l`): `reg` is ModRM.reg (destination or extension),
    /// `vvvv` the extra source (0 when unused), `imm` a trailing immediate byte.
    #[inline(always)]
    fn vex(&mut self, op: VOp, w: bool, reg: u8, vvvv: u8, rm: Rm, imm: Option<u8>) {
        let rm_reg = match rm {
            Rm::Reg(x) => x.0,
            Rm::Mem(_) => 0,
        };
        if (reg | vvvv | rm_reg) >= 16 {
            return self.evex(op, w, reg, vvvv, rm, imm);
        }
        // Fast paths for the forms nearly all instructions take (register or constant-pool
        // operand, no immediate): fixed-size appends, no per-byte bookkeeping. This encoder is
        // a large part of compile time.
        if !w {
            let r = ((reg >> 3) ^ 1) << 7;
            let tail = ((!vvvv & 0xF) << 3) | (self.l << 2) | op.pp as u8;
            let two_byte = matches!(op.map, Map::M0F);
            // The instruction's bytes little-endian in one integer, appended in one store.
            let (imm_n, imm) = imm.map_or((0, 0u64), |i| (1, i as u64));
            match rm {
                Rm::Reg(x) => {
                    let modrm = (0xC0 | ((reg & 7) << 3) | (x.0 & 7)) as u64;
                    let (bytes, n) = if two_byte && x.0 < 8 {
                        let v = 0xC5 | ((r | tail) as u64) << 8 | (op.opcode as u64) << 16;
                        (v | modrm << 24 | imm << 32, 4 + imm_n)
                    } else {
                        let p1 = r | 1 << 6 | ((x.0 >> 3) ^ 1) << 5 | op.map as u8;
                        let v = 0xC4 | (p1 as u64) << 8 | (tail as u64) << 16;
                        (v | (op.opcode as u64) << 24 | modrm << 32 | imm << 40, 5 + imm_n)
                    };
                    let at = self.buf.len();
                    self.buf.extend_from_slice(&bytes.to_le_bytes());
                    self.buf.truncate(at + n);
                    return;
                }
                Rm::Mem(Mem::Const(k)) => {
                    // RIP-relative: ModRM 00 reg 101 and a rel32, fixed up in `finish`, that
                    // counts from the end of the instruction (after any immediate).
                    let modrm = (((reg & 7) << 3) | 0b101) as u64;
                    let (head, hn) = if two_byte {
                        (
                            0xC5 | ((r | tail) as u64) << 8
                                | (op.opcode as u64) << 16
                                | modrm << 24,
                            4,
                        )
                    } else {
                        let p1 = r | 0b11 << 5 | op.map as u8;
                        let v = 0xC4 | (p1 as u64) << 8 | (tail as u64) << 16;
                        (v | (op.opcode as u64) << 24 | modrm << 32, 5)
                    };
                    let at = self.buf.len();
                    self.buf.extend_from_slice(&head.to_le_bytes());
                    let rel_at = at + hn;
                    self.buf.truncate(rel_at);
                    // The rel32's four zero bytes, then the immediate.
                    self.buf.extend_from_slice(&(imm << 32).to_le_bytes());
                    self.buf.truncate(rel_at + 4 + imm_n);
                    self.fixups.push((rel_at, rel_at + 4 + imm_n, k));
                    return;
                }
                Rm::Mem(Mem::Base { base, index, disp }) => {
                    // [base (+ index) + disp]: input columns, spill slots, the epilogue's sums.
                    let (bb, xb) = (base.0 >> 3, index.map_or(0, |i| i.0 >> 3));
                    let low = base.0 & 7;
                    let mode = disp_mode(low, disp);
                    let sib = index.is_some() || low == 4;
                    // Built in registers, not in a stack array: a 16-byte reload of bytes
                    // just stored one by one stalls on store forwarding.
                    let (mut v, mut n) = if two_byte && bb == 0 && xb == 0 {
                        (0xC5 | ((r | tail) as u64) << 8, 2)
                    } else {
                        let p1 = r | (xb ^ 1) << 6 | (bb ^ 1) << 5 | op.map as u8;
                        (0xC4 | (p1 as u64) << 8 | (tail as u64) << 16, 3)
                    };
                    let modrm = mode << 6 | (reg & 7) << 3 | if sib { 0b100 } else { low };
                    v |= (op.opcode as u64) << (8 * n) | (modrm as u64) << (8 * n + 8);
                    n += 2;
                    if sib {
                        let sib = index.map_or(0b100, |i| i.0 & 7) << 3 | low;
                        v |= (sib as u64) << (8 * n);
                        n += 1;
                    }
                    // disp8 or disp32, then the immediate, in a second word.
                    let dn = [0, 1, 4][mode as usize];
                    let disp = disp as u32 as u64 & ((1u64 << (8 * dn)) - 1);
                    let rest = disp | imm << (8 * dn);
                    let at = self.buf.len();
                    self.buf.extend_from_slice(&v.to_le_bytes());
                    self.buf.truncate(at + n);
                    self.buf.extend_from_slice(&rest.to_le_bytes());
                    let n = n + dn + imm_n;
                    self.buf.truncate(at + n);
                    return;
                }
            }
        }
        self.vex_general(op, w, reg, vvvv, rm, imm);
    }

    /// The EVEX form of a VEX operation (W0, 128/256-bit per `self.l`, no masking or
    /// broadcast), for operands among registers 16..31. An 8-bit displacement is scaled by
    /// the vector size (EVEX's compressed disp8*N, N = the full vector a memory operand of
    /// these instructions is), so other displacements take 32 bits. The bytes are built in
    /// one integer and appended in one store, like the VEX fast paths: code with 3-4 groups
    /// emits most of its instructions here.
    fn evex(&mut self, op: VOp, w: bool, reg: u8, vvvv: u8, rm: Rm, imm: Option<u8>) {
        assert!(!w && op.evex, "this operation has no EVEX form with the VEX semantics");
        let (x, b) = match rm {
            // A register operand's bit 4 travels in EVEX.X.
            Rm::Reg(r) => (r.0 >> 4 & 1, r.0 >> 3 & 1),
            Rm::Mem(Mem::Base { base, index, .. }) => {
                (index.map_or(0, |i| i.0 >> 3 & 1), base.0 >> 3 & 1)
            }
            Rm::Mem(Mem::Const(_)) => (0, 0),
        };
        let p0 = ((reg >> 3 & 1) ^ 1) << 7
            | (x ^ 1) << 6
            | (b ^ 1) << 5
            | ((reg >> 4 & 1) ^ 1) << 4
            | op.map as u8;
        let p1 = (!vvvv & 0xF) << 3 | 0b100 | op.pp as u8;
        let p2 = self.l << 5 | ((vvvv >> 4 & 1) ^ 1) << 3;
        let mut v: u128 = 0x62
            | (p0 as u128) << 8
            | (p1 as u128) << 16
            | (p2 as u128) << 24
            | (op.opcode as u128) << 32;
        let mut n = 5;
        let mut push = |v: &mut u128, bytes: u64, k: usize| {
            *v |= (bytes as u128) << (8 * n);
            n += k;
        };
        let reg3 = (reg & 7) << 3;
        let mut fixup = None;
        match rm {
            Rm::Reg(r) => push(&mut v, (0xC0 | reg3 | (r.0 & 7)) as u64, 1),
            Rm::Mem(Mem::Const(k)) => {
                push(&mut v, (reg3 | 0b101) as u64, 1);
                fixup = Some((6, k));
                push(&mut v, 0, 4);
            }
            Rm::Mem(Mem::Base { base, index, disp }) => {
                let low = base.0 & 7;
                // disp8 counts vectors of 16 << l bytes (shifts: a division here was a
                // quarter of this function's time).
                let shift = 4 + self.l as u32;
                let scaled = disp >> shift;
                let mode = if disp == 0 && low != 5 {
                    0
                } else if disp & ((1 << shift) - 1) == 0 && (-128..=127).contains(&scaled) {
                    1
                } else {
                    2
                };
                push_mem_operand(&mut push, &mut v, mode, reg3, low, index, scaled as i8, disp);
            }
        }
        if let Some(i) = imm {
            push(&mut v, i as u64, 1);
        }
        let at = self.buf.len();
        if let Some((rel, k)) = fixup {
            self.fixups.push((at + rel, at + n, k));
        }
        self.buf.extend_from_slice(&v.to_le_bytes());
        self.buf.truncate(at + n);
    }

    /// Every VEX form, byte by byte: the reference the fast paths above are tested against.
    fn vex_general(&mut self, op: VOp, w: bool, reg: u8, vvvv: u8, rm: Rm, imm: Option<u8>) {
        let rm = match rm {
            Rm::Reg(x) => RmAny::Reg(x.0),
            Rm::Mem(m) => RmAny::Mem(m),
        };
        let (x, b) = match rm {
            RmAny::Reg(r) => (0, r >> 3),
            RmAny::Mem(Mem::Base { base, index, .. }) => {
                (index.map_or(0, |i| i.0 >> 3), base.0 >> 3)
            }
            RmAny::Mem(Mem::Const(_)) => (0, 0),
        };
        let r = reg >> 3;
        let tail = ((!vvvv & 0xF) << 3) | (self.l << 2) | op.pp as u8;
        let mut e = Enc::default();
        if x == 0 && b == 0 && !w && matches!(op.map, Map::M0F) {
            e.byte(0xC5);
            e.byte(((r ^ 1) << 7) | tail);
        } else {
            e.byte(0xC4);
            e.byte(((r ^ 1) << 7) | ((x ^ 1) << 6) | ((b ^ 1) << 5) | op.map as u8);
            e.byte(((w as u8) << 7) | tail);
        }
        e.byte(op.opcode);
        let fixup = e.modrm(reg, rm);
        if let Some(i) = imm {
            e.byte(i);
        }
        self.put(&e, fixup);
    }

    /// `dst = op(a, b)` (three-operand form).
    #[inline(always)]
    pub fn v3(&mut self, op: VOp, dst: Xmm, a: Xmm, b: Rm) {
        self.vex(op, false, dst.0, a.0, b, None);
    }

    /// `dst = op(src)` (two-operand form: moves, conversions, square root).
    #[inline(always)]
    pub fn v2(&mut self, op: VOp, dst: Xmm, src: Rm) {
        self.vex(op, false, dst.0, 0, src, None);
    }

    /// `vmovups [mem], src`.
    #[inline(always)]
    pub fn store(&mut self, mem: Mem, src: Xmm) {
        self.vex(VMOVUPS_STORE, false, src.0, 0, Rm::Mem(mem), None);
    }

    #[inline(always)]
    pub fn load(&mut self, dst: Xmm, mem: Mem) {
        self.v2(VMOVUPS_LOAD, dst, Rm::Mem(mem));
    }

    /// `vcmpps dst, a, b, pred` (predicate 0 = EQ_OQ).
    pub fn vcmpps(&mut self, dst: Xmm, a: Xmm, b: Rm, pred: u8) {
        self.vex(VCMPPS, false, dst.0, a.0, b, Some(pred));
    }

    /// `dst = mask ? b : a`, lane by lane on the mask's sign bits.
    pub fn vblendvps(&mut self, dst: Xmm, a: Xmm, b: Rm, mask: Xmm) {
        self.vex(VBLENDVPS, false, dst.0, a.0, b, Some(mask.0 << 4));
    }

    /// `vpslld / vpsrld dst, src, imm` (`ext` = [`SHIFT_LEFT`] or [`SHIFT_RIGHT_LOGICAL`]).
    pub fn vpshiftd_imm(&mut self, ext: u8, dst: Xmm, src: Xmm, imm: u8) {
        self.vex(VPSHIFTD_IMM, false, ext, dst.0, Rm::Reg(src), Some(imm));
    }

    /// `vroundps dst, src, imm` (imm 0: to nearest, ties to even).
    pub fn vroundps(&mut self, dst: Xmm, src: Rm, imm: u8) {
        self.vex(VROUNDPS, false, dst.0, 0, src, Some(imm));
    }

    /// Variable per-lane shifts (AVX2; W0 is part of the encoding).
    pub fn vpshiftvd(&mut self, op: VOp, dst: Xmm, a: Xmm, b: Rm) {
        self.vex(op, false, dst.0, a.0, b, None);
    }

    /// `vzeroupper`: clears the ymm upper halves, so that SSE code after a return from
    /// 256-bit code pays no state-transition penalty.
    pub fn vzeroupper(&mut self) {
        self.buf.extend_from_slice(&[0xC5, 0xF8, 0x77]);
    }

    /// `vpshufd dst, src, imm`.
    pub fn vpshufd(&mut self, dst: Xmm, src: Xmm, imm: u8) {
        self.vex(vop(Pp::P66, Map::M0F, 0x70), false, dst.0, 0, Rm::Reg(src), Some(imm));
    }

    // --- 64-bit integer instructions ---------------------------------------------------

    #[cfg(test)]
    fn rex(e: &mut Enc, w: bool, reg: u8, rm: RmAny) {
        let (x, b) = match rm {
            RmAny::Reg(r) => (0, r >> 3),
            RmAny::Mem(Mem::Base { base, index, .. }) => {
                (index.map_or(0, |i| i.0 >> 3), base.0 >> 3)
            }
            RmAny::Mem(Mem::Const(_)) => (0, 0),
        };
        let rex = 0x40 | ((w as u8) << 3) | ((reg >> 3) << 2) | (x << 1) | b;
        if rex != 0x40 {
            e.byte(rex);
        }
    }

    /// A 64-bit integer instruction (REX.W, one opcode byte), built in one integer and
    /// appended in one store: bytes stored one by one and then copied as 16 stalled on store
    /// forwarding, which made these few prologue, loop and epilogue instructions ≈14 % of
    /// the batch path at 16 instructions.
    // Inlined: call sites pass constant registers and forms, which then fold away.
    #[inline(always)]
    fn gpr_insn(&mut self, opcode: &[u8], reg: u8, rm: RmAny, imm: Option<Imm>) {
        debug_assert_eq!(opcode.len(), 1, "one-byte opcodes only");
        let (x, b) = match rm {
            RmAny::Reg(r) => (0, r >> 3),
            RmAny::Mem(Mem::Base { base, index, .. }) => {
                (index.map_or(0, |i| i.0 >> 3), base.0 >> 3)
            }
            RmAny::Mem(Mem::Const(_)) => (0, 0),
        };
        let rex = 0x48 | (reg >> 3) << 2 | x << 1 | b;
        let mut v: u128 = rex as u128 | (opcode[0] as u128) << 8;
        let mut n = 2;
        let mut push = |v: &mut u128, bytes: u64, k: usize| {
            *v |= (bytes as u128) << (8 * n);
            n += k;
        };
        let reg3 = (reg & 7) << 3;
        let mut fixup = None;
        match rm {
            RmAny::Reg(r) => push(&mut v, (0xC0 | reg3 | (r & 7)) as u64, 1),
            RmAny::Mem(Mem::Const(k)) => {
                push(&mut v, (reg3 | 0b101) as u64, 1);
                fixup = Some((3, k));
                push(&mut v, 0, 4);
            }
            RmAny::Mem(Mem::Base { base, index, disp }) => {
                let low = base.0 & 7;
                let mode = disp_mode(low, disp);
                debug_assert!(index != Some(RSP), "rsp cannot be an index");
                push_mem_operand(&mut push, &mut v, mode, reg3, low, index, disp as i8, disp);
            }
        }
        match imm {
            Some(Imm::I8(i)) => push(&mut v, i as u8 as u64, 1),
            Some(Imm::I32(i)) => push(&mut v, i as u32 as u64, 4),
            None => {}
        }
        let at = self.buf.len();
        if let Some((rel, k)) = fixup {
            self.fixups.push((at + rel, at + n, k));
        }
        self.buf.extend_from_slice(&v.to_le_bytes());
        self.buf.truncate(at + n);
    }

    /// [`Self::gpr_insn`] byte by byte: the reference it is tested against.
    #[cfg(test)]
    fn gpr_general(&mut self, opcode: &[u8], reg: u8, rm: RmAny, imm: Option<Imm>) {
        let mut e = Enc::default();
        Self::rex(&mut e, true, reg, rm);
        for &b in opcode {
            e.byte(b);
        }
        let fixup = e.modrm(reg, rm);
        match imm {
            Some(Imm::I8(v)) => e.byte(v as u8),
            Some(Imm::I32(v)) => e.i32(v),
            None => {}
        }
        self.put(&e, fixup);
    }

    /// `mov dst, [mem]`.
    #[inline(always)]
    pub fn mov_load(&mut self, dst: Gpr, mem: Mem) {
        self.gpr_insn(&[0x8B], dst.0, RmAny::Mem(mem), None);
    }

    /// `lea dst, [mem]`.
    #[inline(always)]
    pub fn lea(&mut self, dst: Gpr, mem: Mem) {
        self.gpr_insn(&[0x8D], dst.0, RmAny::Mem(mem), None);
    }

    /// `shl dst, imm`.
    #[inline(always)]
    pub fn shl_imm(&mut self, dst: Gpr, imm: u8) {
        self.gpr_insn(&[0xC1], 4, RmAny::Reg(dst.0), Some(Imm::I8(imm as i8)));
    }

    /// `add dst, imm32`.
    #[inline(always)]
    pub fn add_imm(&mut self, dst: Gpr, imm: i32) {
        self.gpr_insn(&[0x81], 0, RmAny::Reg(dst.0), Some(Imm::I32(imm)));
    }

    /// `sub dst, imm32`.
    #[inline(always)]
    pub fn sub_imm(&mut self, dst: Gpr, imm: i32) {
        self.gpr_insn(&[0x81], 5, RmAny::Reg(dst.0), Some(Imm::I32(imm)));
    }

    /// `and dst, imm32`.
    #[inline(always)]
    pub fn and_imm(&mut self, dst: Gpr, imm: i32) {
        self.gpr_insn(&[0x81], 4, RmAny::Reg(dst.0), Some(Imm::I32(imm)));
    }

    /// `add dst, src`.
    #[inline(always)]
    pub fn add(&mut self, dst: Gpr, src: Gpr) {
        self.gpr_insn(&[0x01], src.0, RmAny::Reg(dst.0), None);
    }

    /// `mov dst, src`.
    #[inline(always)]
    pub fn mov(&mut self, dst: Gpr, src: Gpr) {
        self.gpr_insn(&[0x89], src.0, RmAny::Reg(dst.0), None);
    }

    /// `sub dst, src`.
    #[inline(always)]
    pub fn sub(&mut self, dst: Gpr, src: Gpr) {
        self.gpr_insn(&[0x29], src.0, RmAny::Reg(dst.0), None);
    }

    /// `cmp a, imm32` (flags of `a − imm`).
    #[inline(always)]
    pub fn cmp_imm(&mut self, a: Gpr, imm: i32) {
        self.gpr_insn(&[0x81], 7, RmAny::Reg(a.0), Some(Imm::I32(imm)));
    }

    /// `vmovq dst, src`: a 64-bit integer register into the low lane of `dst` (0..15).
    pub fn vmovq_from_gpr(&mut self, dst: Xmm, src: Gpr) {
        assert!(dst.0 < 16, "VEX form only");
        // VEX.128.66.0F.W1 6E /r: three-byte VEX for W1.
        let p1 = ((dst.0 >> 3) ^ 1) << 7 | 1 << 6 | ((src.0 >> 3) ^ 1) << 5 | Map::M0F as u8;
        let p2 = 1 << 7 | 0xF << 3 | Pp::P66 as u8;
        let modrm = 0xC0 | (dst.0 & 7) << 3 | (src.0 & 7);
        self.buf.extend_from_slice(&[0xC4, p1, p2, 0x6E, modrm]);
    }

    /// `jmp` to a label bound later.
    pub fn jmp_forward(&mut self) -> Label {
        self.buf.push(0xE9);
        let at = self.pos();
        self.buf.extend_from_slice(&[0; 4]);
        Label(at)
    }

    /// `cmp a, b` (flags of `a − b`).
    #[inline(always)]
    pub fn cmp(&mut self, a: Gpr, b: Gpr) {
        self.gpr_insn(&[0x39], b.0, RmAny::Reg(a.0), None);
    }

    /// `test a, a`.
    #[inline(always)]
    pub fn test(&mut self, a: Gpr) {
        self.gpr_insn(&[0x85], a.0, RmAny::Reg(a.0), None);
    }

    /// `xor dst, dst` (32-bit form, zero-extends).
    pub fn zero(&mut self, dst: Gpr) {
        if dst.0 >= 8 {
            self.buf.push(0x45);
        }
        self.buf.push(0x31);
        self.buf.push(0xC0 | ((dst.0 & 7) << 3) | (dst.0 & 7));
    }

    pub fn push(&mut self, r: Gpr) {
        if r.0 >= 8 {
            self.buf.push(0x41);
        }
        self.buf.push(0x50 | (r.0 & 7));
    }

    pub fn pop(&mut self, r: Gpr) {
        if r.0 >= 8 {
            self.buf.push(0x41);
        }
        self.buf.push(0x58 | (r.0 & 7));
    }

    pub fn ret(&mut self) {
        self.buf.push(0xC3);
    }

    /// `jz` to a label bound later.
    pub fn jz_forward(&mut self) -> Label {
        self.jcc_forward(Cc::Z)
    }

    /// A conditional jump to a label bound later.
    pub fn jcc_forward(&mut self, cc: Cc) -> Label {
        self.buf.extend_from_slice(&[0x0F, 0x80 | cc as u8]);
        let at = self.pos();
        self.buf.extend_from_slice(&[0; 4]);
        Label(at)
    }

    /// Binds `label` to the current position.
    pub fn bind(&mut self, label: Label) {
        let rel = (self.pos() - (label.0 + 4)) as i32;
        self.buf[label.0..label.0 + 4].copy_from_slice(&rel.to_le_bytes());
    }

    /// `jb target` (unsigned below) to an earlier position.
    pub fn jb_back(&mut self, target: usize) {
        self.jcc_back(Cc::B, target)
    }

    /// A conditional jump to an earlier position.
    pub fn jcc_back(&mut self, cc: Cc, target: usize) {
        self.buf.extend_from_slice(&[0x0F, 0x80 | cc as u8]);
        let rel = target as i64 - (self.pos() as i64 + 4);
        self.buf.extend_from_slice(&(rel as i32).to_le_bytes());
    }

    /// Where a recording ([`Self::recorded`]) starts: the code and pool references so far.
    pub fn mark(&self) -> (usize, usize) {
        (self.buf.len(), self.fixups.len())
    }

    /// The code since `mark`, with its constant-pool references relative to its start, for
    /// [`Self::replay`]. Code is position-independent apart from those references (jumps are
    /// relative), so a replay anywhere with the same pool entries is the same code.
    pub fn recorded(&self, mark: (usize, usize)) -> (Vec<u8>, Vec<(usize, usize, u32)>) {
        let (at, f) = mark;
        let fixups = self.fixups[f..].iter().map(|&(p, e, k)| (p - at, e - at, k)).collect();
        (self.buf[at..].to_vec(), fixups)
    }

    /// Appends recorded code whose pool references point at entries `entry(k)`.
    pub fn replay(
        &mut self,
        bytes: &[u8],
        fixups: &[(usize, usize, u32)],
        mut entry: impl FnMut(usize) -> u32,
    ) {
        let at = self.buf.len();
        self.buf.extend_from_slice(bytes);
        for (i, &(p, e, _)) in fixups.iter().enumerate() {
            self.fixups.push((at + p, at + e, entry(i)));
        }
    }

    /// Appends the constant pool (aligned to its entry size, after the code) and resolves
    /// references. Each entry is 8 words; a 16-byte pool keeps the first 4 of each.
    pub fn finish(self, pool: &[[u32; 8]]) -> Vec<u8> {
        self.finish_parts(pool).0
    }

    /// [`Self::finish`], also giving back the vector of pool references for reuse.
    pub fn finish_parts(mut self, pool: &[[u32; 8]]) -> (Vec<u8>, Vec<(usize, usize, u32)>) {
        let entry_bytes = self.pool_entry_bytes();
        // int3 padding: never executed.
        let base = self.buf.len().next_multiple_of(entry_bytes);
        self.buf.reserve(base - self.buf.len() + pool.len() * entry_bytes);
        self.buf.resize(base, 0xCC);
        for entry in pool {
            let mut bytes = [0u8; 32];
            for (b, w) in bytes.chunks_exact_mut(4).zip(entry) {
                b.copy_from_slice(&w.to_le_bytes());
            }
            self.buf.extend_from_slice(&bytes[..entry_bytes]);
        }
        for &(at, end, k) in &self.fixups {
            let rel = (base + entry_bytes * k as usize) as i64 - end as i64;
            self.buf[at..at + 4].copy_from_slice(&(rel as i32).to_le_bytes());
        }
        (self.buf, self.fixups)
    }
}

/// One instruction being encoded (at most 15 bytes on x86-64), kept in registers/stack and
/// appended to the buffer in one go.
#[derive(Default)]
struct Enc {
    b: [u8; 16],
    n: usize,
}

impl Enc {
    // `& 15` (x86 instructions are at most 15 bytes) lets the compiler drop the bounds checks.
    fn byte(&mut self, b: u8) {
        self.b[self.n & 15] = b;
        self.n += 1;
    }

    fn i32(&mut self, v: i32) {
        for (k, byte) in v.to_le_bytes().into_iter().enumerate() {
            self.b[(self.n + k) & 15] = byte;
        }
        self.n += 4;
    }

    /// ModRM (+ SIB + displacement) for `reg` and `rm`; returns the position (in this
    /// instruction) of a pending constant-pool rel32, if any.
    #[inline(always)]
    fn modrm(&mut self, reg: u8, rm: RmAny) -> Option<(usize, u32)> {
        let reg = (reg & 7) << 3;
        match rm {
            RmAny::Reg(r) => {
                self.byte(0xC0 | reg | (r & 7));
                None
            }
            RmAny::Mem(Mem::Const(k)) => {
                self.byte(reg | 0b101);
                let at = self.n;
                self.i32(0);
                Some((at, k))
            }
            RmAny::Mem(Mem::Base { base, index, disp }) => {
                let b = base.0 & 7;
                let mode = disp_mode(b, disp);
                if index.is_some() || b == 4 {
                    self.byte((mode << 6) | reg | 0b100);
                    let i = index.map_or(0b100, |i| {
                        debug_assert!(i != RSP, "rsp cannot be an index");
                        i.0 & 7
                    });
                    self.byte((i << 3) | b);
                } else {
                    self.byte((mode << 6) | reg | b);
                }
                match mode {
                    1 => self.byte(disp as i8 as u8),
                    2 => self.i32(disp),
                    _ => {}
                }
                None
            }
        }
    }
}

#[derive(Clone, Copy)]
enum RmAny {
    Reg(u8),
    Mem(Mem),
}

#[derive(Clone, Copy)]
enum Imm {
    I8(i8),
    I32(i32),
}

#[cfg(test)]
mod tests {
    use super::*;

    // Expected bytes from GNU as 2.40 (`.intel_syntax`, objdump -d).
    #[test]
    fn evex_encodings_for_registers_16_to_31() {
        let ymm = |f: &dyn Fn(&mut Asm)| {
            let mut a = Asm::with_capacity(64, true);
            f(&mut a);
            a.buf
        };
        let x = Xmm;
        let cases: Vec<(Vec<u8>, &[u8])> = vec![
            // vaddps ymm17, ymm2, ymm20
            (
                ymm(&|a| a.v3(VADDPS, x(17), x(2), Rm::Reg(x(20)))),
                &[0x62, 0xa1, 0x6c, 0x28, 0x58, 0xcc],
            ),
            // vaddps ymm1, ymm18, [rax + rdx + 64]  (disp8 * 32)
            (
                ymm(&|a| a.v3(VADDPS, x(1), x(18), Rm::Mem(Mem::indexed(RAX, RDX, 64)))),
                &[0x62, 0xf1, 0x6c, 0x20, 0x58, 0x4c, 0x10, 0x02],
            ),
            // vmovups ymm20, [rcx + rdx + 32]
            (
                ymm(&|a| a.load(x(20), Mem::indexed(RCX, RDX, 32))),
                &[0x62, 0xe1, 0x7c, 0x28, 0x10, 0x64, 0x11, 0x01],
            ),
            // vmovups [rsp + 8], ymm20  (8 is no multiple of 32: disp32)
            (
                ymm(&|a| a.store(Mem::at(RSP, 8), x(20))),
                &[0x62, 0xe1, 0x7c, 0x28, 0x11, 0xa4, 0x24, 0x08, 0, 0, 0],
            ),
            // vpaddd ymm31, ymm15, ymm16
            (
                ymm(&|a| a.v3(VPADDD, x(31), x(15), Rm::Reg(x(16)))),
                &[0x62, 0x21, 0x05, 0x28, 0xfe, 0xf8],
            ),
            // vpslld ymm17, ymm18, 5; vpsrld ymm1, ymm30, 31
            (
                ymm(&|a| a.vpshiftd_imm(SHIFT_LEFT, x(17), x(18), 5)),
                &[0x62, 0xb1, 0x75, 0x20, 0x72, 0xf2, 0x05],
            ),
            (
                ymm(&|a| a.vpshiftd_imm(SHIFT_RIGHT_LOGICAL, x(1), x(30), 31)),
                &[0x62, 0x91, 0x75, 0x28, 0x72, 0xd6, 0x1f],
            ),
            // vpsllvd ymm16, ymm3, ymm24; vpmulld ymm21, ymm22, ymm23
            (
                ymm(&|a| a.vpshiftvd(VPSLLVD, x(16), x(3), Rm::Reg(x(24)))),
                &[0x62, 0x82, 0x65, 0x28, 0x47, 0xc0],
            ),
            (
                ymm(&|a| a.v3(VPMULLD, x(21), x(22), Rm::Reg(x(23)))),
                &[0x62, 0xa2, 0x4d, 0x20, 0x40, 0xef],
            ),
            // vpxord ymm16, ymm16, ymm16; vmovups ymm13, ymm20; vsqrtps ymm16, ymm13
            (
                ymm(&|a| a.v3(VPXOR, x(16), x(16), Rm::Reg(x(16)))),
                &[0x62, 0xa1, 0x7d, 0x20, 0xef, 0xc0],
            ),
            (
                ymm(&|a| a.v2(VMOVUPS_LOAD, x(13), Rm::Reg(x(20)))),
                &[0x62, 0x31, 0x7c, 0x28, 0x10, 0xec],
            ),
            (ymm(&|a| a.v2(VSQRTPS, x(16), Rm::Reg(x(13)))), &[0x62, 0xc1, 0x7c, 0x28, 0x51, 0xc5]),
            // vdivps ymm19, ymm19, [rbx + 4096]; vandps ymm16, ymm17, [rax]
            (
                ymm(&|a| a.v3(VDIVPS, x(19), x(19), Rm::Mem(Mem::at(RBX, 4096)))),
                &[0x62, 0xe1, 0x64, 0x20, 0x5e, 0x9b, 0x00, 0x10, 0, 0],
            ),
            (
                ymm(&|a| a.v3(VANDPS, x(16), x(17), Rm::Mem(Mem::at(RAX, 0)))),
                &[0x62, 0xe1, 0x74, 0x20, 0x54, 0x00],
            ),
            // vpandd ymm9, ymm16, [rbp]; vpord ymm25, ymm26, [r12 + r13 - 64]
            (
                ymm(&|a| a.v3(VPAND, x(9), x(16), Rm::Mem(Mem::at(RBP, 0)))),
                &[0x62, 0x71, 0x7d, 0x20, 0xdb, 0x4d, 0x00],
            ),
            (
                ymm(&|a| a.v3(VPOR, x(25), x(26), Rm::Mem(Mem::indexed(R12, R13, -64)))),
                &[0x62, 0x01, 0x2d, 0x20, 0xeb, 0x4c, 0x2c, 0xfe],
            ),
        ];
        for (k, (got, want)) in cases.iter().enumerate() {
            assert_eq!(got.as_slice(), *want, "case {k}");
        }
        // 128-bit: vsubps xmm17, xmm1, xmm2; vmulps xmm16, xmm1, [rsi + 48] (disp8 * 16)
        let mut a = Asm::with_capacity(64, false);
        a.v3(VSUBPS, x(17), x(1), Rm::Reg(x(2)));
        a.v3(VMULPS, x(16), x(1), Rm::Mem(Mem::at(RSI, 48)));
        assert_eq!(
            a.buf,
            [0x62, 0xe1, 0x74, 0x08, 0x5c, 0xca, 0x62, 0xe1, 0x74, 0x08, 0x59, 0x46, 0x03]
        );
        // A constant-pool operand: the rel32 is fixed up from the end of the instruction.
        let mut a = Asm::with_capacity(64, true);
        a.v3(VMULPS, x(16), x(16), Rm::Mem(Mem::Const(0)));
        let code = a.finish(&[[0x3f80_0000; 8]]);
        // vmulps ymm16, ymm16, [rip + rel32]: 62 e1 7c 20 59 05 rel32; the pool follows at 32.
        assert_eq!(&code[..6], &[0x62, 0xe1, 0x7c, 0x20, 0x59, 0x05]);
        let rel = i32::from_le_bytes(code[6..10].try_into().unwrap());
        assert_eq!(10 + rel, 32, "the pool entry, aligned after the code");
    }

    // GNU as 2.40: sub r11, rdx; cmp r11, 32; vmovq xmm4, r11; vmovq xmm9, rax;
    // vpbroadcastq ymm4, xmm4; vpcmpgtq ymm5, ymm4, [rip]; jmp rel32.
    #[test]
    fn tail_mask_encodings() {
        let mut a = Asm::with_capacity(64, true);
        a.sub(R11, RDX);
        a.cmp_imm(R11, 32);
        a.vmovq_from_gpr(Xmm(4), R11);
        a.vmovq_from_gpr(Xmm(9), RAX);
        a.v2(VPBROADCASTQ, Xmm(4), Rm::Reg(Xmm(4)));
        let n = a.buf.len();
        a.v3(VPCMPGTQ, Xmm(5), Xmm(4), Rm::Mem(Mem::Const(0)));
        let l = a.jmp_forward();
        a.bind(l);
        #[rustfmt::skip]
        let want = [
            0x49, 0x29, 0xd3,
            0x49, 0x81, 0xfb, 0x20, 0, 0, 0,
            0xc4, 0xc1, 0xf9, 0x6e, 0xe3,
            0xc4, 0x61, 0xf9, 0x6e, 0xc8,
            0xc4, 0xe2, 0x7d, 0x59, 0xe4,
        ];
        assert_eq!(&a.buf[..n], &want);
        assert_eq!(&a.buf[n..n + 6], &[0xc4, 0xe2, 0x5d, 0x37, 0x2d, 0]);
        assert_eq!(&a.buf[a.buf.len() - 5..], &[0xe9, 0, 0, 0, 0]);
    }

    #[test]
    #[should_panic(expected = "no EVEX form")]
    fn compares_and_blends_refuse_registers_16_to_31() {
        let mut a = Asm::with_capacity(64, true);
        a.vblendvps(Xmm(16), Xmm(1), Rm::Reg(Xmm(2)), Xmm(3));
    }

    // Expected bytes from the Intel SDM / GNU as.
    #[test]
    fn encodings() {
        let mut a = Asm::with_capacity(64, false);
        a.v3(VADDPS, Xmm(0), Xmm(1), Rm::Reg(Xmm(2)));
        assert_eq!(a.buf, [0xC5, 0xF0, 0x58, 0xC2]);
        let mut a = Asm::with_capacity(64, false);
        a.v3(VMULPS, Xmm(9), Xmm(10), Rm::Reg(Xmm(11)));
        // vmulps xmm9, xmm10, xmm11 = c4 41 28 59 cb
        assert_eq!(a.buf, [0xC4, 0x41, 0x28, 0x59, 0xCB]);
        let mut a = Asm::with_capacity(64, false);
        a.load(Xmm(3), Mem::indexed(R12, RDX, 16));
        // vmovups xmm3, [r12+rdx+16] = c4 c1 78 10 5c 14 10
        assert_eq!(a.buf, [0xC4, 0xC1, 0x78, 0x10, 0x5C, 0x14, 0x10]);
        let mut a = Asm::with_capacity(64, false);
        a.store(Mem::at(RSP, 0x120), Xmm(4));
        // vmovups [rsp+0x120], xmm4 = c5 f8 11 a4 24 20 01 00 00
        assert_eq!(a.buf, [0xC5, 0xF8, 0x11, 0xA4, 0x24, 0x20, 0x01, 0x00, 0x00]);
        let mut a = Asm::with_capacity(64, false);
        a.vpshiftvd(VPSLLVD, Xmm(1), Xmm(2), Rm::Reg(Xmm(3)));
        // vpsllvd xmm1, xmm2, xmm3 = c4 e2 69 47 cb
        assert_eq!(a.buf, [0xC4, 0xE2, 0x69, 0x47, 0xCB]);
        let mut a = Asm::with_capacity(64, false);
        a.vblendvps(Xmm(1), Xmm(2), Rm::Reg(Xmm(3)), Xmm(4));
        // vblendvps xmm1, xmm2, xmm3, xmm4 = c4 e3 69 4a cb 40
        assert_eq!(a.buf, [0xC4, 0xE3, 0x69, 0x4A, 0xCB, 0x40]);
        let mut a = Asm::with_capacity(64, false);
        a.vpshiftd_imm(SHIFT_LEFT, Xmm(1), Xmm(2), 5);
        // vpslld xmm1, xmm2, 5 = c5 f1 72 f2 05
        assert_eq!(a.buf, [0xC5, 0xF1, 0x72, 0xF2, 0x05]);
        let mut a = Asm::with_capacity(64, false);
        a.mov_load(R13, Mem::at(RDI, 8));
        // mov r13, [rdi+8] = 4c 8b 6f 08
        assert_eq!(a.buf, [0x4C, 0x8B, 0x6F, 0x08]);
        let mut a = Asm::with_capacity(64, false);
        a.mov_load(RAX, Mem::at(RBP, 0));
        // mov rax, [rbp+0] = 48 8b 45 00
        assert_eq!(a.buf, [0x48, 0x8B, 0x45, 0x00]);
        let mut a = Asm::with_capacity(64, false);
        a.cmp(RDX, RSI);
        // cmp rdx, rsi = 48 39 f2
        assert_eq!(a.buf, [0x48, 0x39, 0xF2]);
        let mut a = Asm::with_capacity(64, false);
        a.lea(R11, Mem::indexed(R10, RDX, 32));
        a.zero(RDX);
        a.push(R12);
        // lea r11, [r10+rdx+32] = 4d 8d 5c 12 20 ; xor edx, edx = 31 d2 ; push r12 = 41 54
        assert_eq!(a.buf, [0x4D, 0x8D, 0x5C, 0x12, 0x20, 0x31, 0xD2, 0x41, 0x54]);
    }

    #[test]
    fn wide_encodings() {
        let mut a = Asm::with_capacity(64, true);
        a.v3(VADDPS, Xmm(0), Xmm(1), Rm::Reg(Xmm(2)));
        // vaddps ymm0, ymm1, ymm2 = c5 f4 58 c2
        assert_eq!(a.buf, [0xC5, 0xF4, 0x58, 0xC2]);
        let mut a = Asm::with_capacity(64, true);
        a.v3(VMULPS, Xmm(9), Xmm(10), Rm::Reg(Xmm(11)));
        // vmulps ymm9, ymm10, ymm11 = c4 41 2c 59 cb
        assert_eq!(a.buf, [0xC4, 0x41, 0x2C, 0x59, 0xCB]);
        let mut a = Asm::with_capacity(64, true);
        a.vpshiftvd(VPSLLVD, Xmm(1), Xmm(2), Rm::Reg(Xmm(3)));
        // vpsllvd ymm1, ymm2, ymm3 = c4 e2 6d 47 cb
        assert_eq!(a.buf, [0xC4, 0xE2, 0x6D, 0x47, 0xCB]);
        let mut a = Asm::with_capacity(64, true);
        a.load(Xmm(3), Mem::indexed(R12, RDX, 32));
        // vmovups ymm3, [r12+rdx+32] = c4 c1 7c 10 5c 14 20
        assert_eq!(a.buf, [0xC4, 0xC1, 0x7C, 0x10, 0x5C, 0x14, 0x20]);
        let mut a = Asm::with_capacity(64, true);
        a.set_wide(false);
        a.v2(VCVTPS2PD, Xmm(0), Rm::Reg(Xmm(1)));
        a.vzeroupper();
        a.mov(RDI, RSI);
        // vcvtps2pd xmm0, xmm1 = c5 f8 5a c1 ; vzeroupper = c5 f8 77 ; mov rdi, rsi = 48 89 f7
        assert_eq!(a.buf, [0xC5, 0xF8, 0x5A, 0xC1, 0xC5, 0xF8, 0x77, 0x48, 0x89, 0xF7]);
    }

    #[test]
    fn transcendental_encodings() {
        // Expected bytes from GNU as (`.intel_syntax`, objdump -d).
        let mut a = Asm::with_capacity(64, true);
        a.set_wide(false);
        a.v2(VCVTPS2DQ, Xmm(0), Rm::Reg(Xmm(1)));
        a.v2(VCVTDQ2PS, Xmm(0), Rm::Reg(Xmm(1)));
        a.v3(VMINPS, Xmm(0), Xmm(1), Rm::Reg(Xmm(2)));
        a.vroundps(Xmm(0), Rm::Reg(Xmm(1)), 0);
        a.vpshiftd_imm(SHIFT_RIGHT_ARITHMETIC, Xmm(0), Xmm(1), 23);
        a.set_wide(true);
        a.v3(VMAXPS, Xmm(14), Xmm(15), Rm::Reg(Xmm(13)));
        #[rustfmt::skip]
        let want = [
            0xC5, 0xF9, 0x5B, 0xC1, // vcvtps2dq xmm0, xmm1
            0xC5, 0xF8, 0x5B, 0xC1, // vcvtdq2ps xmm0, xmm1
            0xC5, 0xF0, 0x5D, 0xC2, // vminps xmm0, xmm1, xmm2
            0xC4, 0xE3, 0x79, 0x08, 0xC1, 0x00, // vroundps xmm0, xmm1, 0
            0xC5, 0xF9, 0x72, 0xE1, 0x17, // vpsrad xmm0, xmm1, 23
            0xC4, 0x41, 0x04, 0x5F, 0xF5, // vmaxps ymm14, ymm15, ymm13
        ];
        assert_eq!(a.buf, want);
    }

    #[test]
    fn fast_paths_encode_like_the_general_encoder() {
        let ops = [VADDPS, VPMULLD, VBLENDVPS, VCMPPS, VMOVUPS_STORE, VCVTDQ2PD];
        let mut rms: Vec<Rm> = (0..16).map(|x| Rm::Reg(Xmm(x))).collect();
        rms.extend([Rm::Mem(Mem::Const(0)), Rm::Mem(Mem::Const(3))]);
        for base in [RAX, RBX, RSP, RBP, R12, R13, R15] {
            for disp in [0, 8, -8, 127, -128, 128, -129, 0x1234, -0x1234] {
                rms.push(Rm::Mem(Mem::at(base, disp)));
                rms.push(Rm::Mem(Mem::indexed(base, RDX, disp)));
                rms.push(Rm::Mem(Mem::indexed(base, R11, disp)));
            }
        }
        let mut forms = 0;
        for wide in [false, true] {
            for op in ops {
                for reg in [0, 5, 8, 15] {
                    for vvvv in [0, 7, 9, 15] {
                        for &rm in &rms {
                            for imm in [None, Some(0x40)] {
                                let mut fast = Asm::with_capacity(64, wide);
                                let mut slow = Asm::with_capacity(64, wide);
                                fast.vex(op, false, reg, vvvv, rm, imm);
                                slow.vex_general(op, false, reg, vvvv, rm, imm);
                                assert_eq!(fast.buf, slow.buf, "{reg} {vvvv} {rm:?} {imm:?}");
                                assert_eq!(fast.fixups, slow.fixups, "{rm:?} {imm:?}");
                                forms += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(forms > 10_000);
    }

    #[test]
    fn integer_instructions_encode_like_the_general_encoder() {
        let mut rms: Vec<RmAny> = (0..16).map(RmAny::Reg).collect();
        rms.extend([RmAny::Mem(Mem::Const(0)), RmAny::Mem(Mem::Const(5))]);
        for base in [RAX, RBX, RSP, RBP, R12, R13, R15] {
            for disp in [0, 8, -8, 127, -128, 128, -129, 0x1234, -0x1234] {
                rms.push(RmAny::Mem(Mem::at(base, disp)));
                rms.push(RmAny::Mem(Mem::indexed(base, RDX, disp)));
                rms.push(RmAny::Mem(Mem::indexed(base, R11, disp)));
            }
        }
        let mut forms = 0;
        for opcode in [0x01u8, 0x8B, 0x8D, 0x81, 0xC1] {
            for reg in [0, 4, 5, 8, 12, 15] {
                for &rm in &rms {
                    for imm in [None, Some(Imm::I8(-3)), Some(Imm::I32(0x1234_5678))] {
                        let mut fast = Asm::with_capacity(64, false);
                        let mut slow = Asm::with_capacity(64, false);
                        fast.gpr_insn(&[opcode], reg, rm, imm);
                        slow.gpr_general(&[opcode], reg, rm, imm);
                        assert_eq!(fast.buf, slow.buf, "{opcode:#x} {reg}");
                        assert_eq!(fast.fixups, slow.fixups);
                        forms += 1;
                    }
                }
            }
        }
        assert!(forms > 5_000);
    }

    #[test]
    fn wide_constant_pool_has_32_byte_entries() {
        let mut a = Asm::with_capacity(64, true);
        a.vcmpps(Xmm(0), Xmm(1), Rm::Mem(Mem::Const(1)), 0);
        let code = a.finish(&[[0; 8], [7; 8]]);
        let rel = i32::from_le_bytes(code[4..8].try_into().unwrap());
        assert_eq!(9 + rel as usize, 64);
        assert_eq!(code.len(), 96);
        assert!(code[64..96].chunks(4).all(|w| w == 7u32.to_le_bytes()));
    }

    #[test]
    fn constant_pool_is_rip_relative() {
        let mut a = Asm::with_capacity(64, false);
        a.vcmpps(Xmm(0), Xmm(1), Rm::Mem(Mem::Const(1)), 0);
        let code = a.finish(&[[0; 8], [7; 8]]);
        // c5 f0 c2 05 <rel32> 00: the rel32 counts from the end of the instruction (after
        // the predicate byte) to entry 1 at offset 16 + 16.
        assert_eq!(&code[..4], &[0xC5, 0xF0, 0xC2, 0x05]);
        let rel = i32::from_le_bytes(code[4..8].try_into().unwrap());
        assert_eq!(9 + rel as usize, 32);
        assert_eq!(&code[32..36], &7u32.to_le_bytes());
    }
}
