//! The constant pool: splatted constants and other vector entries, each stored once.

use super::Compiler;
use super::asm::Mem;
use crate::linear::codegen::JitValue;

/// The index of `entry` in `pool`, added if missing.
pub(super) fn constant_index(pool: &mut Vec<[u32; 8]>, entry: [u32; 8]) -> usize {
    match pool.iter().position(|e| *e == entry) {
        Some(k) => k,
        None => {
            pool.push(entry);
            pool.len() - 1
        }
    }
}

pub(super) fn splat(bits: u32) -> [u32; 8] {
    [bits; 8]
}

/// The slot of `bits` in an open-addressed splat table (power-of-two size, never full):
/// where it is, or the empty slot where it goes.
pub(super) fn splat_slot(table: &[(u32, u32)], bits: u32) -> usize {
    let mask = table.len() - 1;
    // Fibonacci hashing keeps the product's top bits, which every bit of `bits` reaches (the
    // low ones are zero for the small integers and round floats programs use most).
    let mut h = (bits.wrapping_mul(0x9E37_79B1) >> (32 - table.len().trailing_zeros())) as usize;
    while table[h].1 != 0 && table[h].0 != bits {
        h = (h + 1) & mask;
    }
    h
}

impl<T: JitValue> Compiler<'_, T> {
    /// The pool entry holding `bits` in every lane.
    #[inline(always)]
    pub(super) fn splat(&mut self, bits: u32) -> Mem {
        let h = splat_slot(&self.splats, bits);
        if self.splats[h].1 != 0 {
            return Mem::Const(self.splats[h].1 - 1);
        }
        self.pool.push(splat(bits));
        let k = self.pool.len() as u32;
        self.splats[h] = (bits, k);
        // Keep the table at most half full (it is sized for that; this is the safety net).
        if 2 * self.pool.len() > self.splats.len() {
            self.grow_splats();
        }
        Mem::Const(k - 1)
    }

    #[cold]
    pub(super) fn grow_splats(&mut self) {
        let size = 2 * self.splats.len();
        let old = std::mem::replace(&mut self.splats, vec![(0, 0); size]);
        for (bits, k) in old.into_iter().filter(|&(_, k)| k != 0) {
            let h = splat_slot(&self.splats, bits);
            self.splats[h] = (bits, k);
        }
    }

    /// A pool entry holding `entry` (repeated in both halves of a 32-byte entry).
    pub(super) fn constant(&mut self, entry: [u32; 4]) -> Mem {
        self.constant_words([entry, entry].concat().try_into().expect("8 words"))
    }

    /// A pool entry holding `entry` (its first 4 words in xmm code).
    pub(super) fn constant_words(&mut self, entry: [u32; 8]) -> Mem {
        Mem::Const(constant_index(&mut self.pool, entry) as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::super::*;
    use super::*;

    #[test]
    fn splat_table_finds_every_constant_again_and_grows() {
        let columns = [None; 1];
        let mut c = Compiler::<i32> {
            a: Asm::with_capacity(16, true),
            groups: 1,
            vbytes: 32,
            locs: [Loc::Dyn; REGS],
            vals: [[Val::default(); MAX_GROUPS]; REGS],
            owner: [None; 16],
            taken: 0,
            pool: Vec::new(),
            // Far too small: the table must grow instead of filling up.
            splats: vec![(0, 0); 4],
            columns: &columns,
            frame_slots: 0,
            evex: false,
            high: false,
        };
        let values: Vec<u32> = (0..500u32).map(|i| i.wrapping_mul(2_654_435_761) ^ 7).collect();
        let first: Vec<Mem> = values.iter().map(|&v| c.splat(v)).collect();
        assert_eq!(c.pool.len(), 500);
        assert!(c.splats.len() >= 1000, "table of {} for 500 entries", c.splats.len());
        for (&v, &m) in values.iter().zip(&first) {
            assert_eq!(c.splat(v), m, "{v:#x} found again at the same entry");
            let Mem::Const(k) = m else { panic!("a pool operand") };
            assert_eq!(c.pool[k as usize], [v; 8]);
        }
        assert_eq!(c.pool.len(), 500, "no duplicates added");
    }
}
