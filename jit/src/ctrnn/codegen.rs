//! Cranelift IR of one network's step over groups of four trials.
//!
//! `extern "C" fn(state: *mut f32, inputs: *const f32, outputs: *mut f32, blocks: u64)`:
//! each loop iteration steps `interleave` consecutive groups (a block), then advances the
//! three pointers. Every weight, bias, gain and Euler factor is a 128-bit constant (the value
//! in four lanes) used by exactly one instruction, so x86 lowering can take it as a
//! memory operand from the constant pool instead of keeping it in a register.

use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::types::{self, Type};
use cranelift_codegen::ir::{
    AbiParam, BlockArg, ConstantData, Endianness, Function, InstBuilder, MemFlagsData, Signature,
    StackSlot, StackSlotData, StackSlotKind, Value as V,
};
use cranelift_codegen::isa::CallConv;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use evojit_engine::neural::sigmoid::{INPUT_LIMIT, P, Q, U_MAX};
use evojit_engine::neural::{Layer, NetParams, Source};

use super::batch::LANES;

const F4: Type = types::F32X4;
const VBYTES: i32 = (LANES * 4) as i32;

/// The signature of every compiled step function.
pub fn signature(call_conv: CallConv) -> Signature {
    let mut sig = Signature::new(call_conv);
    for _ in 0..4 {
        sig.params.push(AbiParam::new(types::I64));
    }
    sig
}

fn mem() -> MemFlagsData {
    // Buffers are only 4-byte aligned: never claim alignment. In bounds by construction.
    MemFlagsData::new().with_notrap()
}

/// Above this many source values (inputs plus neurons) a group's sanitised inputs and firing
/// rates are kept in a stack slot and loaded at each use instead of held in registers: with
/// 16 vector registers, holding them all spills anyway, and the allocator's spills are worse
/// than one L1 load per weight.
pub const SPILL_ABOVE: usize = 12;

/// A source value of the weighted sums: in a register, or at a byte offset in the slot.
#[derive(Clone, Copy)]
enum Op {
    Reg(V),
    Slot(i32),
}

struct Gen<'a, 'b> {
    b: &'a mut FunctionBuilder<'b>,
    /// Scratch for the spilled source values (see [`SPILL_ABOVE`]).
    slot: Option<StackSlot>,
}

impl Gen<'_, '_> {
    /// A fresh constant vector (one per use, see the module documentation).
    fn k(&mut self, c: f32) -> V {
        let bytes: Vec<u8> = (0..LANES).flat_map(|_| c.to_bits().to_le_bytes()).collect();
        let h = self.b.func.dfg.constants.insert(ConstantData::from(bytes));
        self.b.ins().vconst(F4, h)
    }

    fn mul_k(&mut self, v: V, c: f32) -> V {
        let k = self.k(c);
        self.b.ins().fmul(v, k)
    }

    fn add_k(&mut self, v: V, c: f32) -> V {
        let k = self.k(c);
        self.b.ins().fadd(v, k)
    }

    /// `if a cc c { c } else { a }`: the reference's compare-and-select clamp.
    fn clamp_k(&mut self, a: V, cc: FloatCC, c: f32) -> V {
        let k = self.k(c);
        let m = self.b.ins().fcmp(cc, a, k);
        let m =
            self.b.ins().bitcast(F4, MemFlagsData::new().with_endianness(Endianness::Little), m);
        let k = self.k(c);
        self.b.ins().bitselect(m, k, a)
    }

    /// `sanitize_input`: NaN → 0, then clamp to ±INPUT_LIMIT.
    fn sanitize(&mut self, x: V) -> V {
        let m = self.b.ins().fcmp(FloatCC::NotEqual, x, x);
        let m =
            self.b.ins().bitcast(F4, MemFlagsData::new().with_endianness(Endianness::Little), m);
        let zero = self.k(0.0);
        let x = self.b.ins().bitselect(m, zero, x);
        let x = self.clamp_k(x, FloatCC::GreaterThan, INPUT_LIMIT);
        self.clamp_k(x, FloatCC::LessThan, -INPUT_LIMIT)
    }

    /// `(…(lead·u2 + c₀)·u2 + c₁…)·u2 + cₙ`, the polynomial by Horner's rule in the
    /// reference's operation order. `lead: None` is a monic polynomial, whose first step is
    /// `u2 + c₀` (the reference never multiplies by the 1).
    fn horner(&mut self, u2: V, lead: Option<f32>, coeffs: &[f32]) -> V {
        let (first, rest) = coeffs.split_first().expect("a coefficient");
        let mut acc = match lead {
            Some(l) => {
                let t = self.mul_k(u2, l);
                self.add_k(t, *first)
            }
            None => self.add_k(u2, *first),
        };
        for &c in rest {
            let t = self.b.ins().fmul(acc, u2);
            acc = self.add_k(t, c);
        }
        acc
    }

    /// The engine's `sigmoid`, operation for operation.
    fn sigmoid(&mut self, x: V) -> V {
        let u = self.mul_k(x, 0.5);
        let u = self.clamp_k(u, FloatCC::GreaterThan, U_MAX);
        let u = self.clamp_k(u, FloatCC::LessThan, -U_MAX);
        let u2 = self.b.ins().fmul(u, u);
        let n = self.horner(u2, None, &P);
        let num = self.b.ins().fmul(u, n);
        let den = self.horner(u2, Some(Q[0]), &Q[1..]);
        let t = self.b.ins().fdiv(num, den);
        let t = self.clamp_k(t, FloatCC::GreaterThan, 1.0);
        let t = self.clamp_k(t, FloatCC::LessThan, -1.0);
        let t = self.mul_k(t, 0.5);
        self.add_k(t, 0.5)
    }

    /// Keeps `v` as source value number `k` of the group: spilled when the group spills.
    fn keep(&mut self, v: V, k: usize) -> Op {
        match self.slot {
            Some(slot) => {
                let off = VBYTES * k as i32;
                self.b.ins().stack_store(types::I64, v, slot, off);
                Op::Slot(off)
            }
            None => Op::Reg(v),
        }
    }

    fn get(&mut self, op: Op) -> V {
        match (op, self.slot) {
            (Op::Reg(v), _) => v,
            (Op::Slot(off), Some(slot)) => self.b.ins().stack_load(types::I64, F4, slot, off),
            (Op::Slot(_), None) => unreachable!("slot operands only exist with a slot"),
        }
    }

    /// `net` of neuron `i` of `target`: `s = w·v`, then `s = w·v + s`, block by block.
    fn fold(
        &mut self,
        p: &NetParams,
        target: Layer,
        i: usize,
        x: &[Op],
        z_hidden: &[Op],
        z_output: &[Op],
    ) -> V {
        let spec = &p.spec;
        let mut s: Option<V> = None;
        for (b, w) in spec.blocks().iter().zip(&p.weights).filter(|(b, _)| b.target == target) {
            let v = match b.source {
                Source::Input => x,
                Source::Hidden => z_hidden,
                Source::Output => z_output,
            };
            for (j, &op) in v.iter().enumerate() {
                let vj = self.get(op);
                let t = self.mul_k(vj, w[i * v.len() + j]);
                s = Some(match s {
                    None => t,
                    Some(s) => self.b.ins().fadd(t, s),
                });
            }
        }
        s.expect("every layer with neurons has a non-empty source block")
    }

    /// One group of four trials at byte offsets `(st, inp, out)` from the block pointers.
    /// Each neuron's sum and update are emitted together (its state loaded when needed), so
    /// only the source values live across the sums; the values computed are the same.
    fn group(&mut self, p: &NetParams, ptr: [V; 3], off: [i32; 3]) {
        let spec = &p.spec;
        let (ni, nh, n) = (spec.num_inputs, spec.num_net_hidden, spec.num_neurons());
        let x: Vec<Op> = (0..ni)
            .map(|k| {
                let v = self.b.ins().load(F4, mem(), ptr[1], off[1] + VBYTES * k as i32);
                let v = self.sanitize(v);
                self.keep(v, k)
            })
            .collect();
        let load_y = |g: &mut Self, k: usize| -> V {
            g.b.ins().load(F4, mem(), ptr[0], off[0] + VBYTES * k as i32)
        };
        let store_y = |g: &mut Self, k: usize, v: V| {
            g.b.ins().store(mem(), v, ptr[0], off[0] + VBYTES * k as i32);
        };
        let store_out = |g: &mut Self, o: usize, v: V| {
            g.b.ins().store(mem(), v, ptr[2], off[2] + VBYTES * o as i32);
        };
        if spec.robot_controller_type.is_ctrnn() {
            // Every firing rate from the current states first: all sums read these.
            let z: Vec<Op> = (0..n)
                .map(|k| {
                    let y = load_y(self, k);
                    let a = self.add_k(y, p.bias[k]);
                    let a = self.mul_k(a, p.gain[k]);
                    let zk = self.sigmoid(a);
                    self.keep(zk, ni + k)
                })
                .collect();
            for k in 0..n {
                let (layer, i) = if k < nh { (Layer::Hidden, k) } else { (Layer::Output, k - nh) };
                let net = self.fold(p, layer, i, &x, &z[..nh], &z[nh..]);
                let y = load_y(self, k);
                let d = self.b.ins().fsub(net, y);
                let d = self.mul_k(d, p.rate[k]);
                let yk = self.b.ins().fadd(y, d);
                store_y(self, k, yk);
                if k >= nh {
                    let a = self.add_k(yk, p.bias[k]);
                    let a = self.mul_k(a, p.gain[k]);
                    let o = self.sigmoid(a);
                    store_out(self, k - nh, o);
                }
            }
        } else {
            let z_h: Vec<Op> = (0..nh)
                .map(|k| {
                    let yk = self.fold(p, Layer::Hidden, k, &x, &[], &[]);
                    store_y(self, k, yk);
                    let a = self.add_k(yk, p.bias[k]);
                    let zk = self.sigmoid(a);
                    self.keep(zk, ni + k)
                })
                .collect();
            for o in 0..spec.num_outputs {
                let yk = self.fold(p, Layer::Output, o, &x, &z_h, &[]);
                store_y(self, nh + o, yk);
                let a = self.add_k(yk, p.bias[nh + o]);
                let out = self.sigmoid(a);
                store_out(self, o, out);
            }
        }
    }
}

/// Builds the step function of `p` into `func`, `interleave` groups per loop iteration.
pub fn build(
    func: &mut Function,
    fctx: &mut FunctionBuilderContext,
    p: &NetParams,
    interleave: usize,
    call_conv: CallConv,
    frontend: cranelift_codegen::isa::TargetFrontendConfig,
) {
    func.signature = signature(call_conv);
    let spec = &p.spec;
    let mut b = FunctionBuilder::new(func, fctx);
    let start = b.create_block();
    let body = b.create_block();
    let exit = b.create_block();
    b.append_block_params_for_function_params(start);
    for _ in 0..4 {
        b.append_block_param(body, types::I64);
    }
    b.switch_to_block(start);
    b.seal_block(start);
    let params = b.block_params(start).to_vec();
    let args: Vec<BlockArg> = params.iter().map(|&v| BlockArg::Value(v)).collect();
    b.ins().brif(params[3], body, &args, exit, &[]);

    b.switch_to_block(body);
    let bp = b.block_params(body).to_vec();
    let ptr = [bp[0], bp[1], bp[2]];
    let sizes = [spec.num_neurons(), spec.num_inputs, spec.num_outputs];
    let sources = spec.num_inputs + spec.num_neurons();
    let slot = (sources > SPILL_ABOVE).then(|| {
        let size = (VBYTES as usize * sources) as u32;
        b.create_sized_stack_slot(StackSlotData::new(StackSlotKind::ExplicitSlot, size, 4))
    });
    let mut g = Gen { b: &mut b, slot };
    for i in 0..interleave {
        let off = sizes.map(|s| VBYTES * (i * s) as i32);
        g.group(p, ptr, off);
    }
    let mut next: Vec<BlockArg> = Vec::with_capacity(4);
    for k in 0..3 {
        let step = VBYTES as i64 * (interleave * sizes[k]) as i64;
        next.push(BlockArg::Value(b.ins().iadd_imm_s(ptr[k], step)));
    }
    let remaining = b.ins().iadd_imm_s(bp[3], -1);
    next.push(BlockArg::Value(remaining));
    let more = b.ins().icmp_imm_s(IntCC::NotEqual, remaining, 0);
    b.ins().brif(more, body, &next, exit, &[]);
    b.seal_block(body);

    b.switch_to_block(exit);
    b.seal_block(exit);
    b.ins().return_(&[]);
    b.finalize(frontend);
}

#[cfg(test)]
mod tests {
    use evojit_engine::neural::{ControllerType, NetSpec};

    use crate::ctrnn::CtrnnCompiler;
    use crate::settings::JitSettings;

    /// The spilling path (more than `SPILL_ABOVE` sources) passes Cranelift's IR verifier
    /// (which release builds skip) and computes the reference's bits.
    #[test]
    fn spilled_sources_verify_and_match_the_reference() {
        let settings = JitSettings {
            verifier: true,
            single_pass: false,
            x86: false,
            ..JitSettings::default()
        };
        let compiler = CtrnnCompiler::with(&settings, 2).unwrap();
        assert_eq!(compiler.backend(), crate::ctrnn::CtrnnBackend::Cranelift);
        for t in ControllerType::NETWORKS {
            let spec = NetSpec::new(t, 9, 12, 3);
            assert!(spec.num_inputs + spec.num_neurons() > super::SPILL_ABOVE);
            crate::ctrnn::assert_matches_reference(&compiler, spec, 5, 20);
        }
    }
}
