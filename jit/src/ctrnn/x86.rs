//! A network's step as native AVX2 code, emitted directly with the x86 tier's assembler
//! (`crate::linear::x86::asm`): 256-bit vectors, where Cranelift stops at 128.
//!
//! `extern "C" fn(state, inputs, outputs, blocks: u64, scratch)`: each iteration steps one
//! group of `8·G` trials (`G` ymm vectors per value, [`Shape`]), then advances the three
//! buffer pointers. `scratch` holds the group's sanitised inputs and firing rates (the
//! sums' source values), `(num_inputs + num_neurons) · 8·G` floats.
//!
//! The weighted sums are computed a tile of neurons at a time, source by source: each
//! source vector is loaded once per tile and multiplied by every tile neuron's weight
//! (broadcast from a table after the code, `vbroadcastss`, 4 bytes per weight), so a tile's
//! `T·G` independent sums hide the add latency and each weight costs one load, `G`
//! multiplies and `G` adds for `8·G` trials. Tiling changes which sums are interleaved,
//! never the order of any one sum: neuron `i`'s sum still folds `s = w₀v₀`, then
//! `s = wⱼvⱼ + s`, over its blocks in topology order, exactly as
//! `evojit_engine::neural::Network::step` (and [`super::codegen`]) do. The sigmoid and the
//! clamps are the engine's operation sequence (`vcmpps` + `vblendvps` for its
//! compare-and-select), without FMA, so results are bit-identical lane by lane; the
//! differential tests and the fuzz target `ctrnn` check it against the reference.

use evojit_engine::neural::sigmoid::{INPUT_LIMIT, P, Q, U_MAX};
use evojit_engine::neural::{Layer, NetParams, Source};

use crate::arena::CodeBytes;
use crate::linear::x86::asm::{
    self, Asm, Cc, Gpr, Mem, Rm, VADDPS, VBROADCASTSS, VDIVPS, VMULPS, VSUBPS, VXORPS, Xmm,
};

/// Bytes per ymm vector.
const VBYTES: usize = 32;

/// Registers: `rdi` state, `rsi` inputs, `rdx` outputs, `rcx` iterations left, `r8` scratch,
/// `r9` the weight table (moved along it so that displacements fit in a byte).
const STATE: Gpr = asm::RDI;
const INPUTS: Gpr = asm::RSI;
const OUTPUTS: Gpr = asm::RDX;
const COUNT: Gpr = asm::RCX;
const SCRATCH: Gpr = asm::R8;
const TABLE: Gpr = asm::R9;

/// Vector registers: sums in `0..T·G`, then the source vectors; ymm14 holds a broadcast
/// weight, ymm15 a product. The sigmoid's temporaries are 13..15 (free by then).
const W: Xmm = Xmm(14);
const PROD: Xmm = Xmm(15);
const TEMPS: [Xmm; 3] = [Xmm(13), Xmm(14), Xmm(15)];

/// Whether the host runs this backend's code (x86-64 with AVX2, System V calls).
pub fn host_supported() -> bool {
    crate::linear::x86::host_supported()
}

/// The vector shape of the emitted code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// ymm vectors per value (1 or 2): `8·G` trials per iteration.
    pub g: usize,
}

impl Shape {
    pub fn lanes(self) -> usize {
        8 * self.g
    }

    /// Neurons per tile: `T·G` sums plus `G` source registers and ymm14-15.
    fn tile(self) -> usize {
        (14 - self.g) / self.g
    }
}

/// The splatted constants of the sanitiser and the sigmoid, in pool order.
const KONST: [f32; 14] = [
    0.5,
    U_MAX,
    -U_MAX,
    P[0],
    P[1],
    P[2],
    Q[0],
    Q[1],
    Q[2],
    Q[3],
    1.0,
    -1.0,
    INPUT_LIMIT,
    -INPUT_LIMIT,
];

fn k(c: f32) -> Rm {
    let i = KONST.iter().position(|&x| x.to_bits() == c.to_bits()).expect("a pooled constant");
    Rm::Mem(Mem::Const(i as u32))
}

/// `vcmpps` predicates: greater / less than (ordered, quiet), not equal (unordered, quiet).
const GT_OQ: u8 = 0x1E;
const LT_OQ: u8 = 0x11;
const NEQ_UQ: u8 = 0x04;

struct Emit<'a> {
    a: Asm,
    p: &'a NetParams,
    shape: Shape,
    /// The weight table, in the order the code reads it.
    table: Vec<f32>,
    /// Byte offset into `table` that `TABLE` points at.
    base: usize,
}

impl Emit<'_> {
    /// `dst = broadcast(value)`, the value appended to the table.
    fn broadcast(&mut self, dst: Xmm, value: f32) {
        let off = self.table.len() * 4;
        self.table.push(value);
        if off as i64 - self.base as i64 > 127 {
            // Point 128 bytes ahead: the next 64 values take disp8 forms.
            let step = off + 128 - self.base;
            self.a.add_imm(TABLE, step as i32);
            self.base += step;
        }
        let disp = off as i32 - self.base as i32;
        self.a.v2(VBROADCASTSS, dst, Rm::Mem(Mem::at(TABLE, disp)));
    }

    fn at(&self, base: Gpr, value: usize, g: usize) -> Mem {
        Mem::at(base, (VBYTES * (value * self.shape.g + g)) as i32)
    }

    /// `if a cc c { c } else { a }`, the reference's compare-and-select clamp.
    fn clamp(&mut self, a: Xmm, mask: Xmm, pred: u8, c: f32) {
        self.a.vcmpps(mask, a, k(c), pred);
        self.a.vblendvps(a, a, k(c), mask);
    }

    /// `acc = (…(lead·u2 + c₀)·u2 + c₁…)·u2 + cₙ`, the polynomial by Horner's rule in the
    /// reference's operation order. `lead: None` is a monic polynomial, whose first step is
    /// `u2 + c₀` (the reference never multiplies by the 1).
    fn horner(&mut self, acc: Xmm, u2: Xmm, lead: Option<f32>, coeffs: &[f32]) {
        let (first, rest) = coeffs.split_first().expect("a coefficient");
        match lead {
            Some(l) => {
                self.a.v3(VMULPS, acc, u2, k(l));
                self.a.v3(VADDPS, acc, acc, k(*first));
            }
            None => self.a.v3(VADDPS, acc, u2, k(*first)),
        }
        for &c in rest {
            self.a.v3(VMULPS, acc, acc, Rm::Reg(u2));
            self.a.v3(VADDPS, acc, acc, k(c));
        }
    }

    /// The engine's `sigmoid` of `x`, in place, operation for operation.
    fn sigmoid(&mut self, x: Xmm) {
        let [u2, n, m] = TEMPS;
        self.a.v3(VMULPS, x, x, k(0.5));
        self.clamp(x, m, GT_OQ, U_MAX);
        self.clamp(x, m, LT_OQ, -U_MAX);
        self.a.v3(VMULPS, u2, x, Rm::Reg(x));
        self.horner(n, u2, None, &P);
        self.a.v3(VMULPS, n, x, Rm::Reg(n));
        // u is dead: the denominator takes its register.
        self.horner(x, u2, Some(Q[0]), &Q[1..]);
        self.a.v3(VDIVPS, x, n, Rm::Reg(x));
        self.clamp(x, m, GT_OQ, 1.0);
        self.clamp(x, m, LT_OQ, -1.0);
        self.a.v3(VMULPS, x, x, k(0.5));
        self.a.v3(VADDPS, x, x, k(0.5));
    }

    /// Source value `s` of the sums (inputs, then neurons) in the scratch area.
    fn src(&self, s: usize, g: usize) -> Mem {
        self.at(SCRATCH, s, g)
    }

    /// NaN → 0, then ±INPUT_LIMIT: every input into the scratch area.
    fn sanitize_inputs(&mut self) {
        let (zero, mask) = (Xmm(13), Xmm(14));
        self.a.v3(VXORPS, zero, zero, Rm::Reg(zero));
        for i in 0..self.p.spec.num_inputs {
            for g in 0..self.shape.g {
                let x = Xmm(g as u8);
                let m = self.at(INPUTS, i, g);
                self.a.load(x, m);
                self.a.vcmpps(mask, x, Rm::Reg(x), NEQ_UQ);
                self.a.vblendvps(x, x, Rm::Reg(zero), mask);
                self.clamp(x, mask, GT_OQ, INPUT_LIMIT);
                self.clamp(x, mask, LT_OQ, -INPUT_LIMIT);
                let m = self.src(i, g);
                self.a.store(m, x);
            }
        }
    }

    /// Every firing rate `σ((y + θ)·g)` from the current states, into the scratch area.
    fn rates(&mut self) {
        let p = self.p;
        let ni = p.spec.num_inputs;
        for kk in 0..p.spec.num_neurons() {
            let g_n = self.shape.g;
            for g in 0..g_n {
                let m = self.at(STATE, kk, g);
                self.a.load(Xmm(g as u8), m);
            }
            self.broadcast(W, p.bias[kk]);
            for g in 0..g_n {
                self.a.v3(VADDPS, Xmm(g as u8), Xmm(g as u8), Rm::Reg(W));
            }
            self.broadcast(W, p.gain[kk]);
            for g in 0..g_n {
                self.a.v3(VMULPS, Xmm(g as u8), Xmm(g as u8), Rm::Reg(W));
            }
            for g in 0..g_n {
                self.sigmoid(Xmm(g as u8));
                let m = self.src(ni + kk, g);
                self.a.store(m, Xmm(g as u8));
            }
        }
    }

    /// The sums of neurons `first..first + t` of `layer` (indices within the layer) into
    /// registers `0..t·G`: source by source, every tile neuron's weight for that source.
    fn fold_tile(&mut self, layer: Layer, first: usize, t: usize) {
        let p = self.p;
        let spec = &p.spec;
        let (ni, nh) = (spec.num_inputs, spec.num_net_hidden);
        let gn = self.shape.g;
        let v0 = (14 - gn) as u8;
        let mut started = false;
        for (b, w) in spec.blocks().iter().zip(&p.weights).filter(|(b, _)| b.target == layer) {
            let (offset, len) = match b.source {
                Source::Input => (0, ni),
                Source::Hidden => (ni, nh),
                Source::Output => (ni + nh, spec.num_outputs),
            };
            for j in 0..len {
                for g in 0..gn {
                    let m = self.src(offset + j, g);
                    self.a.load(Xmm(v0 + g as u8), m);
                }
                for i in 0..t {
                    self.broadcast(W, w[(first + i) * len + j]);
                    for g in 0..gn {
                        let (acc, v) = (Xmm((i * gn + g) as u8), Xmm(v0 + g as u8));
                        if started {
                            self.a.v3(VMULPS, PROD, v, Rm::Reg(W));
                            self.a.v3(VADDPS, acc, PROD, Rm::Reg(acc));
                        } else {
                            // The first term is the sum so far (`s = w₀v₀`).
                            self.a.v3(VMULPS, acc, v, Rm::Reg(W));
                        }
                    }
                }
                started = true;
            }
        }
        assert!(started, "every layer with neurons has a non-empty source block");
    }

    /// The CTRNN Euler update of neuron `kk` (all neurons' index) whose sum is in `acc`:
    /// `y ← y + r·(net − y)`, stored; the new state stays in `acc`.
    fn euler(&mut self, kk: usize, acc: usize) {
        self.broadcast(W, self.p.rate[kk]);
        for g in 0..self.shape.g {
            let x = Xmm((acc * self.shape.g + g) as u8);
            let y = Rm::Mem(self.at(STATE, kk, g));
            self.a.v3(VSUBPS, PROD, x, y);
            self.a.v3(VMULPS, PROD, PROD, Rm::Reg(W));
            self.a.v3(VADDPS, x, PROD, y);
            let m = self.at(STATE, kk, g);
            self.a.store(m, x);
        }
    }

    /// `σ((y + θ)·g)` (CTRNN) or `σ(y + θ)` (perceptron) of tile neuron `acc`'s state, in
    /// place.
    fn activate(&mut self, kk: usize, acc: usize, gain: bool) {
        let gn = self.shape.g;
        self.broadcast(W, self.p.bias[kk]);
        for g in 0..gn {
            let x = Xmm((acc * gn + g) as u8);
            self.a.v3(VADDPS, x, x, Rm::Reg(W));
        }
        if gain {
            self.broadcast(W, self.p.gain[kk]);
            for g in 0..gn {
                let x = Xmm((acc * gn + g) as u8);
                self.a.v3(VMULPS, x, x, Rm::Reg(W));
            }
        }
        for g in 0..gn {
            self.sigmoid(Xmm((acc * gn + g) as u8));
        }
    }

    /// Stores tile neuron `acc`'s `G` vectors as value `value` of the buffer at `base`.
    fn store_tile(&mut self, base: Gpr, value: usize, acc: usize) {
        for g in 0..self.shape.g {
            let m = self.at(base, value, g);
            self.a.store(m, Xmm((acc * self.shape.g + g) as u8));
        }
    }

    /// Tiles of at most [`Shape::tile`] neurons covering `size`, as even as possible.
    fn tiles(&self, size: usize) -> Vec<(usize, usize)> {
        let n = size.div_ceil(self.shape.tile());
        (0..n).map(|i| (i * size / n, (i + 1) * size / n - i * size / n)).collect()
    }

    /// One group of trials (the loop body).
    fn group(&mut self) {
        let p = self.p;
        let spec = &p.spec;
        let (ni, nh) = (spec.num_inputs, spec.num_net_hidden);
        let ctrnn = spec.robot_controller_type.is_ctrnn();
        self.sanitize_inputs();
        if ctrnn {
            self.rates();
        }
        for (first, t) in self.tiles(nh) {
            self.fold_tile(Layer::Hidden, first, t);
            for i in 0..t {
                let kk = first + i;
                if ctrnn {
                    self.euler(kk, i);
                } else {
                    self.store_tile(STATE, kk, i);
                    // This step's hidden rates, read by the outputs' sums.
                    self.activate(kk, i, false);
                    self.store_tile(SCRATCH, ni + kk, i);
                }
            }
        }
        for (first, t) in self.tiles(spec.num_outputs) {
            self.fold_tile(Layer::Output, first, t);
            for i in 0..t {
                let kk = nh + first + i;
                if ctrnn {
                    self.euler(kk, i);
                } else {
                    self.store_tile(STATE, kk, i);
                }
            }
            for i in 0..t {
                let kk = nh + first + i;
                self.activate(kk, i, ctrnn);
                self.store_tile(OUTPUTS, first + i, i);
            }
        }
    }
}

/// The step function of `p` (checked by the caller: vector lengths match the shape).
pub fn emit(p: &NetParams, shape: Shape) -> CodeBytes {
    assert!((1..=2).contains(&shape.g), "1 or 2 vectors per value");
    let spec = &p.spec;
    let weights = spec.num_weights() + 3 * spec.num_neurons();
    let mut e = Emit {
        a: Asm::with_capacity(64 * weights + 4096, true),
        p,
        shape,
        table: Vec::with_capacity(weights),
        base: 0,
    };
    let table_entry = KONST.len() as u32;
    e.a.test(COUNT);
    let exit = e.a.jz_forward();
    let top = e.a.pos();
    e.a.lea(TABLE, Mem::Const(table_entry));
    e.base = 0;
    e.group();
    let bytes = |values: usize| (VBYTES * shape.g * values) as i32;
    e.a.add_imm(STATE, bytes(spec.num_neurons()));
    e.a.add_imm(INPUTS, bytes(spec.num_inputs));
    e.a.add_imm(OUTPUTS, bytes(spec.num_outputs));
    e.a.sub_imm(COUNT, 1);
    // `sub` leaves "above" (no borrow, not zero) while iterations remain.
    e.a.jcc_back(Cc::A, top);
    e.a.bind(exit);
    e.a.vzeroupper();
    e.a.ret();
    let mut pool: Vec<[u32; 8]> = KONST.iter().map(|c| [c.to_bits(); 8]).collect();
    pool.extend(e.table.chunks(8).map(|c| {
        let mut entry = [0u32; 8];
        for (d, v) in entry.iter_mut().zip(c) {
            *d = v.to_bits();
        }
        entry
    }));
    CodeBytes { bytes: e.a.finish(&pool), alignment: 32 }
}

#[cfg(test)]
mod tests {
    use evojit_engine::neural::{ControllerType, NetSpec};

    use crate::ctrnn::{CtrnnBackend, CtrnnCompiler};
    use crate::settings::JitSettings;

    /// Both vector shapes, a network large enough that the weight table pointer moves many
    /// times and tiles split unevenly, and trial counts that leave partial last groups: the
    /// reference's bits, state and outputs.
    #[test]
    fn both_shapes_match_the_reference() {
        if !super::host_supported() {
            println!("host without AVX2: the AVX2 backend is not tested");
            return;
        }
        for interleave in [1, 4] {
            let compiler = CtrnnCompiler::with(&JitSettings::default(), interleave).unwrap();
            assert_eq!(compiler.backend(), CtrnnBackend::Avx2);
            for t in ControllerType::NETWORKS {
                let spec = NetSpec::new(t, 9, 30, 3);
                crate::ctrnn::assert_matches_reference(&compiler, spec, 19, 10);
            }
        }
    }
}
