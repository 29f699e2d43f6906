//! Control programs compiled to a native step function: a resumable state machine that runs
//! from where the program stopped to its next action and returns it, so a trial of 100 steps
//! is 100 calls into native code with no tree walking.
//!
//! Every action leaf has one static successor (what runs after it: the next argument of the
//! nearest enclosing sequence that has one, or the head again when the tree has run to its
//! end), so the whole execution state between two actions is one integer: which action ran
//! last (`0`: none yet, start at the head). The function is
//! `step(state: u32, sensors: *const u32) -> u32`: a `br_table` on `state` jumps to the
//! successor of that action; a branch node loads its sensor's outcome and `br_table`s to
//! the argument (an outcome beyond the last argument runs the last, as in the interpreter);
//! an action leaf returns its own number. Sensing does not change the world, so the outcomes
//! of the sensors the program reads are read once before each step and passed in.
//!
//! Code memory: a batch of programs shares one module of [`crate::arena`], freed (with
//! `JITModule::free_memory`) when the last program of the batch is dropped.

use std::sync::Arc;

use cranelift_codegen::Context;
use cranelift_codegen::control::ControlPlane;
use cranelift_codegen::ir::types;
use cranelift_codegen::ir::{
    AbiParam, Block, InstBuilder, JumpTableData, MemFlagsData, Signature, Value,
};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use evojit_engine::tree::control::{self as reference, ControlError, World};
use evojit_engine::tree::genome::{Node, Tree};
use evojit_engine::tree::primitives::{FunctionKind, PrimitiveSet};
use rayon::prelude::*;

use crate::arena::{self, CodeBatch, CodeBytes};
use crate::linear::JitError;
use crate::settings::{Isa, IsaError, JitSettings};

/// Why a batch of control programs could not be compiled.
#[derive(Debug, thiserror::Error)]
pub enum ControlJitError {
    #[error(transparent)]
    Control(#[from] ControlError),
    #[error(transparent)]
    Jit(#[from] JitError),
}

/// Compiles control programs for the host.
pub struct ControlCompiler {
    isa: Isa,
    sig: Signature,
}

impl ControlCompiler {
    pub fn new() -> Result<ControlCompiler, IsaError> {
        let isa: Isa = JitSettings::default().isa()?;
        let mut sig = Signature::new(isa.default_call_conv());
        sig.params.push(AbiParam::new(types::I32));
        sig.params.push(AbiParam::new(types::I64));
        sig.returns.push(AbiParam::new(types::I32));
        Ok(ControlCompiler { isa, sig })
    }

    /// Compiles a batch (in parallel) into one code module.
    pub fn compile_batch(
        &self,
        set: &PrimitiveSet,
        trees: &[&Tree],
    ) -> Result<Vec<CompiledControl>, ControlJitError> {
        for t in trees {
            reference::check(t, set)?;
        }
        let built: Vec<(CodeBytes, Meta)> = trees
            .par_iter()
            .map_init(
                || (Context::new(), FunctionBuilderContext::new()),
                |(ctx, fctx), t| self.build(ctx, fctx, set, t),
            )
            .collect::<Result<_, JitError>>()?;
        let (bytes, metas): (Vec<CodeBytes>, Vec<Meta>) = built.into_iter().unzip();
        let (batch, addrs) =
            arena::load_batch(&self.isa, &self.sig, &bytes).map_err(JitError::from)?;
        let batch = Arc::new(batch);
        let n_sensors = set.sensors();
        Ok(addrs
            .into_iter()
            .zip(metas)
            .map(|(addr, m)| CompiledControl {
                addr,
                _batch: batch.clone(),
                actions: m.actions,
                used: m.used,
                n_sensors,
            })
            .collect())
    }

    /// Compiles one program.
    pub fn compile(
        &self,
        set: &PrimitiveSet,
        tree: &Tree,
    ) -> Result<CompiledControl, ControlJitError> {
        Ok(self.compile_batch(set, &[tree])?.remove(0))
    }

    fn build(
        &self,
        ctx: &mut Context,
        fctx: &mut FunctionBuilderContext,
        set: &PrimitiveSet,
        tree: &Tree,
    ) -> Result<(CodeBytes, Meta), JitError> {
        ctx.clear();
        ctx.func.signature = self.sig.clone();
        let mut b = FunctionBuilder::new(&mut ctx.func, fctx);
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        // The first block in the layout is the function's entry. The frontend wants every block
        // filled before it switches to the next, so the entry only jumps to `dispatch`, whose
        // table (which needs every action's successor) is filled last.
        let dispatch = b.create_block();
        b.switch_to_block(entry);
        b.ins().jump(dispatch, &[]);
        let restart = b.create_block();
        let sensors_of: Vec<Option<usize>> =
            (0..set.functions.len()).map(|f| set.sensor_of(f)).collect();
        let mut g = Emit {
            tree,
            set,
            sensors_of: &sensors_of,
            ptr: None,
            actions: Vec::new(),
            conts: Vec::new(),
            used: vec![false; set.sensors()],
        };
        // The sensor pointer is an entry parameter, passed on to every block via SSA (the
        // frontend's variable machinery is not needed: it is defined once, in `entry`).
        let params = b.block_params(entry).to_vec();
        g.ptr = Some(params[1]);
        let head = g.emit(&mut b, 0, restart);
        b.switch_to_block(restart);
        b.ins().jump(head, &[]);
        b.switch_to_block(dispatch);
        let default = b.func.dfg.block_call(head, &[]);
        let mut table = vec![default];
        for &c in &g.conts {
            table.push(b.func.dfg.block_call(c, &[]));
        }
        let jt = b.create_jump_table(JumpTableData::new(default, &table));
        b.ins().br_table(params[0], jt);
        b.seal_all_blocks();
        b.finalize(self.isa.frontend_config());
        let compiled = ctx
            .compile(&*self.isa, &mut ControlPlane::default())
            .map_err(|e| JitError::Codegen(format!("{:?}", e.inner)))?;
        if !compiled.buffer.relocs().is_empty() {
            return Err(JitError::Relocations);
        }
        let code = CodeBytes {
            bytes: compiled.code_buffer().to_vec(),
            alignment: compiled.buffer.alignment as u64,
        };
        let used = g.used.iter().enumerate().filter_map(|(s, &u)| u.then_some(s)).collect();
        Ok((code, Meta { actions: g.actions, used }))
    }
}

struct Meta {
    actions: Vec<(usize, usize)>,
    used: Vec<usize>,
}

struct Emit<'a> {
    tree: &'a Tree,
    set: &'a PrimitiveSet,
    sensors_of: &'a [Option<usize>],
    ptr: Option<Value>,
    /// `(action, node)` of action number `k + 1`.
    actions: Vec<(usize, usize)>,
    /// The successor block of action number `k + 1`.
    conts: Vec<Block>,
    used: Vec<bool>,
}

impl Emit<'_> {
    /// Emits the subtree at `i`, which continues at `cont` when it has run to its end;
    /// returns its first block. Children are emitted before the node that jumps to them, so
    /// every block is filled as soon as it is created.
    fn emit(&mut self, b: &mut FunctionBuilder, i: usize, cont: Block) -> Block {
        match self.tree.nodes[i] {
            Node::Term(a) => {
                self.actions.push((a as usize, i));
                self.conts.push(cont);
                let blk = b.create_block();
                b.switch_to_block(blk);
                let k = b.ins().iconst(types::I32, self.actions.len() as i64);
                b.ins().return_(&[k]);
                blk
            }
            Node::Const(_) | Node::Coef(_) => unreachable!("checked control tree"),
            Node::Func(f) => {
                let children = self.tree.children(i, self.set);
                match self.set.functions[f as usize].kind {
                    FunctionKind::Branch => {
                        let blocks: Vec<Block> =
                            children.iter().map(|&c| self.emit(b, c, cont)).collect();
                        let sensor = self.sensors_of[f as usize].expect("branch has a sensor");
                        self.used[sensor] = true;
                        let blk = b.create_block();
                        b.switch_to_block(blk);
                        let ptr = self.ptr.expect("set before emitting");
                        let flags = MemFlagsData::new().with_notrap();
                        let v = b.ins().load(types::I32, flags, ptr, 4 * sensor as i32);
                        let last = b.func.dfg.block_call(*blocks.last().expect("arity >= 1"), &[]);
                        let calls: Vec<_> =
                            blocks.iter().map(|&c| b.func.dfg.block_call(c, &[])).collect();
                        let jt = b.create_jump_table(JumpTableData::new(last, &calls));
                        b.ins().br_table(v, jt);
                        blk
                    }
                    _ => {
                        // A sequence: each argument continues with the next one.
                        let mut next = cont;
                        for &c in children.iter().rev() {
                            next = self.emit(b, c, next);
                        }
                        next
                    }
                }
            }
        }
    }
}

/// One compiled control program. Keeps its batch's code memory alive.
pub struct CompiledControl {
    addr: usize,
    _batch: Arc<CodeBatch>,
    actions: Vec<(usize, usize)>,
    used: Vec<usize>,
    n_sensors: usize,
}

impl CompiledControl {
    /// Runs from `state` (`0`: the start, else the number of the last action) to the next
    /// action; returns its number (≥ 1). `sensors[s]` is sensor `s`'s outcome now.
    #[inline]
    pub fn step(&self, state: u32, sensors: &[u32]) -> u32 {
        assert!(sensors.len() >= self.n_sensors, "one outcome per sensor of the set");
        // An unknown state would restart at the head (the table's default), never misjump.
        // SAFETY: `addr` is the entry of a finalised function with this signature, alive
        // while `_batch` is; it reads `sensors[..n_sensors]` only.
        let f: extern "C" fn(u32, *const u32) -> u32 = unsafe { std::mem::transmute(self.addr) };
        f(state, sensors.as_ptr())
    }

    /// `(action, node)` of action number `state`.
    pub fn action(&self, state: u32) -> (usize, usize) {
        self.actions[state as usize - 1]
    }

    /// The sensors the program reads.
    pub fn used_sensors(&self) -> &[usize] {
        &self.used
    }

    /// One trial, with the semantics of [`reference::run_trial`]; returns the actions taken.
    pub fn run_trial<W: World + ?Sized>(&self, world: &mut W, max_steps: usize) -> usize {
        let mut sensors = vec![0u32; self.n_sensors];
        let mut state = 0;
        let mut steps = 0;
        if max_steps == 0 || world.done() {
            return 0;
        }
        loop {
            for &s in &self.used {
                sensors[s] = world.sense(s).min(u32::MAX as usize) as u32;
            }
            state = self.step(state, &sensors);
            let (a, node) = self.action(state);
            world.act(a, node);
            steps += 1;
            if steps >= max_steps || world.done() {
                return steps;
            }
        }
    }
}
