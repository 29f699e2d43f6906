//! Executable memory recycled across batches (x86-64 only).
//!
//! GP compiles a batch of programs every generation and frees an older one. With
//! cranelift-jit's `ArenaMemoryProvider` each batch is an `mmap`, two `mprotect`s and a
//! `munmap`, and every page written first takes a page fault (≈1 µs each on these VMs, ≈20 %
//! of the whole batch path at 1024 instructions; `--example compile_cost`). This provider
//! takes its mapping from a process-wide pool of mappings that freed batches gave back,
//! whose pages stay faulted in: a recycled batch costs two `mprotect`s. The pool is bounded,
//! so resident memory stays flat however many generations run.
//!
//! Only functions are placed here (the linear backend defines no data objects), and only on
//! x86-64, whose instruction fetch is coherent with data writes: reusing a mapping for new
//! code needs no cache maintenance there, unlike the architectures cranelift-jit's own
//! providers also serve.

use std::io;
use std::sync::Mutex;

use cranelift_jit::{BranchProtection, JITMemoryKind, JITMemoryProvider};
use cranelift_module::{ModuleError, ModuleResult};
use region::Protection;

/// Mappings are at least this large (and powers of two), so that one fits many batch sizes.
const MIN_MAPPING: usize = 64 << 10;
/// The pool keeps at most this many bytes of free mappings; larger surpluses are unmapped.
const POOL_BYTES: usize = 64 << 20;

/// One mapping, read-write whenever it is in the pool.
struct Mapping(region::Allocation);

// SAFETY: a mapping is plain memory owned by whoever holds this value (the pool or one
// provider); the raw pointer inside `region::Allocation` is what makes it `!Send`.
unsafe impl Send for Mapping {}

impl Mapping {
    fn ptr(&self) -> *mut u8 {
        self.0.as_ptr::<u8>().cast_mut()
    }

    fn len(&self) -> usize {
        self.0.len()
    }
}

static POOL: Mutex<Vec<Mapping>> = Mutex::new(Vec::new());

/// Free mappings in the pool (for tests and statistics).
pub fn pooled_mappings() -> usize {
    POOL.lock().map_or(0, |p| p.len())
}

/// A bump allocator over one recycled mapping: all of a batch's code, made executable at
/// once by `finalize`, and returned to the pool by `free_memory`.
pub struct RecyclingProvider {
    mapping: Option<Mapping>,
    used: usize,
    finalized: bool,
}

impl RecyclingProvider {
    /// A provider with room for at least `reserve` bytes of code.
    pub fn new(reserve: usize) -> io::Result<RecyclingProvider> {
        let size = reserve.max(MIN_MAPPING).next_power_of_two();
        let pooled = POOL.lock().ok().and_then(|mut pool| {
            // The smallest free mapping that fits.
            let best = (0..pool.len())
                .filter(|&k| pool[k].len() >= size)
                .min_by_key(|&k| pool[k].len())?;
            Some(pool.swap_remove(best))
        });
        let mapping = match pooled {
            Some(m) => m,
            None => Mapping(region::alloc(size, Protection::READ_WRITE).map_err(io::Error::other)?),
        };
        Ok(RecyclingProvider { mapping: Some(mapping), used: 0, finalized: false })
    }

    /// Gives the mapping back to the pool (read-write again), or unmaps it if the pool is
    /// full or the protection cannot be changed.
    fn release(&mut self) {
        let Some(m) = self.mapping.take() else { return };
        // SAFETY: the mapping is ours; nothing runs from it any more (see `free_memory`).
        if unsafe { region::protect(m.ptr(), m.len(), Protection::READ_WRITE) }.is_err() {
            return;
        }
        if let Ok(mut pool) = POOL.lock()
            && pool.iter().map(Mapping::len).sum::<usize>() + m.len() <= POOL_BYTES
        {
            pool.push(m);
        }
    }
}

impl JITMemoryProvider for RecyclingProvider {
    fn allocate(&mut self, size: usize, align: u64, kind: JITMemoryKind) -> io::Result<*mut u8> {
        if !matches!(kind, JITMemoryKind::Executable) {
            return Err(io::Error::new(
                io::ErrorKind::Unsupported,
                "the recycling code memory holds functions only",
            ));
        }
        let mapping = match &self.mapping {
            Some(m) if !self.finalized => m,
            _ => return Err(io::Error::other("code memory already finalized or freed")),
        };
        let align = usize::try_from(align).map_err(io::Error::other)?.max(1);
        let start = self.used.next_multiple_of(align);
        if start + size > mapping.len() {
            return Err(io::Error::new(io::ErrorKind::OutOfMemory, "code memory exhausted"));
        }
        self.used = start + size;
        // SAFETY: `start + size` is within the mapping.
        Ok(unsafe { mapping.ptr().add(start) })
    }

    /// # Safety
    /// No function in this memory may run any more (the caller's contract with
    /// `JITModule::free_memory`).
    unsafe fn free_memory(&mut self) {
        self.release();
    }

    fn finalize(&mut self, _: BranchProtection) -> ModuleResult<()> {
        if let (Some(m), false) = (&self.mapping, self.finalized) {
            let len = self.used.next_multiple_of(region::page::size()).max(region::page::size());
            // SAFETY: the first `len` bytes are ours and hold the batch's finished code.
            unsafe { region::protect(m.ptr(), len.min(m.len()), Protection::READ_EXECUTE) }
                .map_err(|e| {
                    ModuleError::Backend(anyhow::anyhow!("making code executable: {e}"))
                })?;
        }
        self.finalized = true;
        Ok(())
    }
}

impl Drop for RecyclingProvider {
    fn drop(&mut self) {
        // A finalized mapping may still hold live functions if the module was dropped without
        // `free_memory`: leak it, as cranelift-jit does, rather than reuse it.
        if self.finalized {
            if let Some(m) = self.mapping.take() {
                std::mem::forget(m);
            }
        } else {
            self.release();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_freed_mapping_is_reused_writable() {
        let mut a = RecyclingProvider::new(1000).expect("maps");
        let p = a.allocate(100, 16, JITMemoryKind::Executable).expect("room");
        // SAFETY: 100 writable bytes at p.
        unsafe { p.write_bytes(0xC3, 100) };
        a.finalize(BranchProtection::None).expect("protects");
        assert!(a.allocate(1, 1, JITMemoryKind::Executable).is_err(), "finalized");
        // SAFETY: nothing runs from this memory.
        unsafe { a.free_memory() };
        // Another provider of the same size gets a pooled mapping, writable again (another
        // thread's test may have taken this very one, so only writability is certain).
        let mut b = RecyclingProvider::new(1000).expect("maps");
        let q = b.allocate(4096, 64, JITMemoryKind::Executable).expect("room");
        assert_eq!(q as usize % 64, 0);
        // SAFETY: 4096 writable bytes at q.
        unsafe { q.write_bytes(0x90, 4096) };
        let len = b.mapping.as_ref().map_or(0, Mapping::len);
        assert!(len >= MIN_MAPPING && len.is_power_of_two());
        assert!(b.allocate(len, 1, JITMemoryKind::Executable).is_err(), "bounded");
        assert!(b.allocate(1, 1, JITMemoryKind::Writable).is_err(), "functions only");
    }
}
