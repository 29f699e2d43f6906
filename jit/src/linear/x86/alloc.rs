//! Register allocation: Belady's furthest-next-use rule over xmm0..13, for programs whose
//! registers do not all fit.

use evojit_engine::machine::MachineSpec;

use super::asm::{Rm, Xmm};
use super::{ALLOCATABLE, Compiler, Dec, Loc, NEVER, REGS, Sources, Val};
use crate::linear::codegen::{JitValue, MAX_GROUPS};

impl<T: JitValue> Compiler<'_, T> {
    /// A free allocatable register not in `keep`, evicting the value read furthest ahead.
    pub(super) fn alloc(&mut self, keep: &[Option<Xmm>; 2]) -> Xmm {
        let kept = keep.iter().flatten().fold(0u16, |m, x| m | 1 << x.0);
        let free = !(self.taken | kept) & ((1 << ALLOCATABLE) - 1);
        if free != 0 {
            return Xmm(free.trailing_zeros() as u8);
        }
        let victim = (0..ALLOCATABLE)
            .filter(|&x| kept & 1 << x == 0)
            .max_by_key(|&x| {
                let (r, g) = self.owner[x as usize].expect("all registers are taken");
                self.vals[r as usize][g as usize].next_use
            })
            .expect("at most two registers are kept");
        let (r, g) = self.owner[victim as usize].take().expect("taken");
        self.taken &= !(1 << victim);
        let v = &mut self.vals[r as usize][g as usize];
        v.reg = None;
        if !v.spilled {
            v.spilled = true;
            let slot = self.slot(r, g as usize);
            self.a.store(slot, Xmm(victim));
        }
        Xmm(victim)
    }

    /// Forgets every group's value of machine register `r`.
    pub(super) fn kill(&mut self, r: u8) {
        if self.loc(r).is_dyn() {
            for g in 0..self.groups {
                if let Some(x) = self.val(r, g).reg {
                    self.free(Xmm(x));
                }
                *self.val(r, g) = Val::default();
            }
        }
    }

    #[inline(always)]
    pub(super) fn free(&mut self, x: Xmm) {
        if let Some((r, g)) = self.owner[x.0 as usize & 15].take() {
            self.taken &= !(1 << x.0);
            self.val(r, g as usize).reg = None;
        }
    }

    /// Gives allocatable `x` to group `g` of machine register `r`.
    #[inline(always)]
    pub(super) fn own(&mut self, x: Xmm, r: u8, g: usize) {
        self.owner[x.0 as usize & 15] = Some((r, g as u8));
        self.taken |= 1 << x.0;
    }

    /// [`Self::iteration`] with Belady register allocation over all groups' values.
    pub(super) fn iteration_allocated(&mut self, code: &[Dec<T>], machine: &MachineSpec) {
        let c = self;
        let groups = c.groups;
        c.reset_locs(machine);
        let registers = machine.register_count();
        c.vals[..registers].iter_mut().for_each(|v| *v = [Val::default(); MAX_GROUPS]);
        c.owner = [None; 16];
        c.taken = 0;

        // Body: instruction-major, so the groups' independent chains interleave.
        for ins in code {
            let link = &ins.link;
            let Sources { a_loc, b_loc, b_reg, b_const, folded } = c.sources(ins);
            let dst = ins.dst;
            if let Some(v) = folded {
                c.kill(dst);
                c.locs[dst as usize & (REGS - 1)] = Loc::Const(v);
                continue;
            }
            let (a_dyn, b_dyn) = (a_loc.is_dyn(), b_loc.is_dyn());
            for g in 0..groups {
                let a = c.operand(ins.a, g);
                let b = match b_reg {
                    Some(r) => c.operand(r, g),
                    None => Rm::Mem(c.splat(ins.b_const.bits())),
                };
                // Sources whose value dies here give their register up after the op.
                let mut dying: [Option<Xmm>; 2] = [None; 2];
                if a_dyn {
                    c.val(ins.a, g).next_use = link[1];
                    if link[1] == NEVER
                        && let Rm::Reg(x) = a
                    {
                        dying[0] = Some(x);
                    }
                }
                if b_dyn && let Some(r) = b_reg {
                    c.val(r, g).next_use = link[2];
                    if link[2] == NEVER
                        && let Rm::Reg(x) = b
                    {
                        dying[1] = Some(x);
                    }
                }
                let reg_of = |rm: Rm| match rm {
                    Rm::Reg(x) => Some(x),
                    Rm::Mem(_) => None,
                };
                let keep = [reg_of(a), reg_of(b)];
                let d = match (dying, a) {
                    ([Some(x), _], _) => x,
                    // `d` may alias `b` only if `a` needs no load into it first.
                    ([None, Some(y)], Rm::Reg(_)) => y,
                    _ => c.alloc(&keep),
                };
                c.emit(ins.op, d, a, b, b_const);
                if let Some(x) = dying[0] {
                    c.free(x);
                }
                if let Some(x) = dying[1] {
                    c.free(x);
                }
                // The destination's old value (this group's) is dead now: its reads came first.
                if c.loc(dst).is_dyn()
                    && let Some(x) = c.val(dst, g).reg
                {
                    c.free(Xmm(x));
                }
                c.free(d);
                c.own(d, dst, g);
                // `locs[dst]` changes only after all groups, which may still read the old value.
                *c.val(dst, g) = Val { reg: Some(d.0), spilled: false, next_use: link[0] };
            }
            c.locs[dst as usize & (REGS - 1)] = Loc::Dyn;
        }
    }
}
