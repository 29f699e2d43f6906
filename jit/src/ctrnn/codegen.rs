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
    Value as V,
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

struct Gen<'a, 'b> {
    b: &'a mut FunctionBuilder<'b>,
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

    /// The engine's `sigmoid`, operation for operation.
    fn sigmoid(&mut self, x: V) -> V {
        let u = self.mul_k(x, 0.5);
        let u = self.clamp_k(u, FloatCC::GreaterThan, U_MAX);
        let u = self.clamp_k(u, FloatCC::LessThan, -U_MAX);
        let u2 = self.b.ins().fmul(u, u);
        let n = self.add_k(u2, P[0]);
        let n = self.b.ins().fmul(n, u2);
        let n = self.add_k(n, P[1]);
        let n = self.b.ins().fmul(n, u2);
        let n = self.add_k(n, P[2]);
        let num = self.b.ins().fmul(u, n);
        let d = self.mul_k(u2, Q[0]);
        let d = self.add_k(d, Q[1]);
        let d = self.b.ins().fmul(d, u2);
        let d = self.add_k(d, Q[2]);
        let d = self.b.ins().fmul(d, u2);
        let den = self.add_k(d, Q[3]);
        let t = self.b.ins().fdiv(num, den);
        let t = self.clamp_k(t, FloatCC::GreaterThan, 1.0);
        let t = self.clamp_k(t, FloatCC::LessThan, -1.0);
        let t = self.mul_k(t, 0.5);
        self.add_k(t, 0.5)
    }

    /// `net` of every neuron of `target`: `s = w·v`, then `s = w·v + s`, block by block.
    fn fold(
        &mut self,
        p: &NetParams,
        target: Layer,
        x: &[V],
        z_hidden: &[V],
        z_output: &[V],
    ) -> Vec<V> {
        let spec = &p.spec;
        let blocks: Vec<(Source, &Vec<f32>)> = spec
            .blocks()
            .iter()
            .zip(&p.weights)
            .filter(|(b, _)| b.target == target)
            .map(|(b, w)| (b.source, w))
            .collect();
        (0..spec.layer_size(target))
            .map(|i| {
                let mut s: Option<V> = None;
                for &(source, w) in &blocks {
                    let v = match source {
                        Source::Input => x,
                        Source::Hidden => z_hidden,
                        Source::Output => z_output,
                    };
                    for (j, &vj) in v.iter().enumerate() {
                        let t = self.mul_k(vj, w[i * v.len() + j]);
                        s = Some(match s {
                            None => t,
                            Some(s) => self.b.ins().fadd(t, s),
                        });
                    }
                }
                s.expect("every layer with neurons has a non-empty source block")
            })
            .collect()
    }

    /// One group of four trials at byte offsets `(st, inp, out)` from the block pointers.
    fn group(&mut self, p: &NetParams, ptr: [V; 3], off: [i32; 3]) {
        let spec = &p.spec;
        let (nh, n) = (spec.num_net_hidden, spec.num_neurons());
        let x: Vec<V> = (0..spec.num_inputs)
            .map(|k| {
                let v = self.b.ins().load(F4, mem(), ptr[1], off[1] + VBYTES * k as i32);
                self.sanitize(v)
            })
            .collect();
        let y: Vec<V> = (0..n)
            .map(|k| self.b.ins().load(F4, mem(), ptr[0], off[0] + VBYTES * k as i32))
            .collect();
        let store_y = |g: &mut Self, k: usize, v: V| {
            g.b.ins().store(mem(), v, ptr[0], off[0] + VBYTES * k as i32);
        };
        let store_out = |g: &mut Self, o: usize, v: V| {
            g.b.ins().store(mem(), v, ptr[2], off[2] + VBYTES * o as i32);
        };
        if spec.robot_controller_type.is_ctrnn() {
            let z: Vec<V> = (0..n)
                .map(|k| {
                    let a = self.add_k(y[k], p.bias[k]);
                    let a = self.mul_k(a, p.gain[k]);
                    self.sigmoid(a)
                })
                .collect();
            let mut net = self.fold(p, Layer::Hidden, &x, &z[..nh], &z[nh..]);
            net.extend(self.fold(p, Layer::Output, &x, &z[..nh], &z[nh..]));
            for k in 0..n {
                let d = self.b.ins().fsub(net[k], y[k]);
                let d = self.mul_k(d, p.rate[k]);
                let yk = self.b.ins().fadd(y[k], d);
                store_y(self, k, yk);
                if k >= nh {
                    let a = self.add_k(yk, p.bias[k]);
                    let a = self.mul_k(a, p.gain[k]);
                    let o = self.sigmoid(a);
                    store_out(self, k - nh, o);
                }
            }
        } else {
            let net_h = self.fold(p, Layer::Hidden, &x, &[], &[]);
            let z_h: Vec<V> = net_h
                .iter()
                .enumerate()
                .map(|(k, &yk)| {
                    store_y(self, k, yk);
                    let a = self.add_k(yk, p.bias[k]);
                    self.sigmoid(a)
                })
                .collect();
            let net_o = self.fold(p, Layer::Output, &x, &z_h, &[]);
            for (o, &yk) in net_o.iter().enumerate() {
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
    let mut g = Gen { b: &mut b };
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
