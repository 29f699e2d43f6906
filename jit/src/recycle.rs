//! Executable memory recycled across batches (x86-64 Linux only).
//!
//! GP compiles a batch of programs every generation and frees an older one. With
//! cranelift-jit's `ArenaMemoryProvider` each batch is an `mmap`, two `mprotect`s and a
//! `munmap`, and every page written first takes a page fault (a fifth of the whole batch path
//! at 1024 instructions when measured: `docs/performance.md`). This provider
//! takes its mapping from a process-wide pool of mappings that freed batches gave back,
//! whose pages stay faulted in. The pool is bounded, so resident memory stays flat however
//! many generations run.
//!
//! A mapping is two views of one `memfd`: code is written through a read-write view and
//! runs from a read-execute one, so neither finalizing nor recycling a batch changes a
//! protection. (An `mprotect` pair per batch, with the TLB shootdowns it takes on a
//! multi-threaded process, was a large part of the batch path for short programs.) Where the host
//! refuses the second view, a mapping is one view whose protection `finalize` and `release`
//! flip, as before. The price is W^X: a writable alias of executable code exists while a
//! batch lives (as in other dual-mapping JITs); both views are excluded from forked children
//! (`MADV_DONTFORK`), so a child cannot write into its parent's code.
//!
//! Freed code does not stay runnable: a mapping going back to the pool has every byte its
//! batch wrote overwritten with `int3` traps (and a single-view mapping is no longer
//! executable at all), so a stale function pointer traps rather than running old code. That
//! costs one `memset` of the batch's code per batch, next to the copy that wrote it.
//!
//! Only functions are placed here (the linear backend defines no data objects), and only on
//! x86-64, whose instruction fetch is coherent with data writes, also through another
//! virtual address of the same page: reusing a mapping for new code needs no cache
//! maintenance there, unlike the architectures cranelift-jit's own providers also serve. A
//! recycled mapping only returns to the pool once no function in it can run
//! ([`JITMemoryProvider::free_memory`]), and its new code reaches the threads that run it
//! through the batch's `Arc`, so no thread can be executing the old bytes being replaced.
//! No core-serialising instruction separates writing and running (the shootdowns of
//! `mprotect` used to provide one implicitly); like Cranelift's and Wasmtime's x86 code
//! memory, this relies on x86's coherent instruction fetch for code no thread is running.

use std::io;
use std::ptr::NonNull;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU8, Ordering};

use cranelift_jit::{BranchProtection, JITMemoryKind, JITMemoryProvider};
use cranelift_module::{ModuleError, ModuleResult};
use region::Protection;

/// Mappings are at least this large (and powers of two), so that one fits many batch sizes.
const MIN_MAPPING: usize = 64 << 10;
/// The pool keeps at most this many bytes of free mappings; larger surpluses are unmapped.
const POOL_BYTES: usize = 64 << 20;
/// The x86 breakpoint instruction: what freed code memory is filled with.
const INT3: u8 = 0xCC;

/// One mapping, writable (through `rw`) whenever it is in the pool.
enum Mapping {
    /// Two views of one `memfd`.
    Dual(DualView),
    /// One view, read-write in the pool and read-execute while its batch lives.
    Single(region::Allocation),
}

/// A `memfd` mapped twice, read-write and read-execute, unmapped on drop.
struct DualView {
    rw: NonNull<u8>,
    rx: NonNull<u8>,
    len: usize,
}

// SAFETY: a mapping is plain memory owned by whoever holds this value (the pool or one
// provider); only its raw pointers make it `!Send`.
unsafe impl Send for Mapping {}

impl DualView {
    #[cfg(target_os = "linux")]
    fn new(len: usize) -> io::Result<DualView> {
        use std::os::fd::{FromRawFd, OwnedFd};
        // SAFETY: plain system calls on a file descriptor this function owns; every pointer
        // passed is null or one `mmap` returned.
        unsafe {
            let fd = libc::memfd_create(c"evojit-code".as_ptr(), libc::MFD_CLOEXEC);
            if fd < 0 {
                return Err(io::Error::last_os_error());
            }
            // Closed on return: the mappings keep the memory.
            let _owned = OwnedFd::from_raw_fd(fd);
            let size = libc::off_t::try_from(len).map_err(io::Error::other)?;
            if libc::ftruncate(fd, size) != 0 {
                return Err(io::Error::last_os_error());
            }
            // Populated up front: a mapping lives in the pool for the whole run.
            let map = |prot| {
                let p = libc::mmap(
                    std::ptr::null_mut(),
                    len,
                    prot,
                    libc::MAP_SHARED | libc::MAP_POPULATE,
                    fd,
                    0,
                );
                if p == libc::MAP_FAILED { Err(io::Error::last_os_error()) } else { Ok(p) }
            };
            let rw = map(libc::PROT_READ | libc::PROT_WRITE)?;
            let rx = match map(libc::PROT_READ | libc::PROT_EXEC) {
                Ok(p) => p,
                Err(e) => {
                    libc::munmap(rw, len);
                    return Err(e);
                }
            };
            // Shared pages would stay shared with a forked child: keep them out of it.
            libc::madvise(rw, len, libc::MADV_DONTFORK);
            libc::madvise(rx, len, libc::MADV_DONTFORK);
            Ok(DualView {
                rw: NonNull::new(rw.cast()).expect("mmap never returns null"),
                rx: NonNull::new(rx.cast()).expect("mmap never returns null"),
                len,
            })
        }
    }

    #[cfg(not(target_os = "linux"))]
    fn new(_: usize) -> io::Result<DualView> {
        Err(io::Error::new(io::ErrorKind::Unsupported, "memfd is Linux only"))
    }
}

impl Drop for DualView {
    fn drop(&mut self) {
        #[cfg(target_os = "linux")]
        // SAFETY: both views are this value's own mappings of `len` bytes, unused from now on.
        unsafe {
            libc::munmap(self.rw.as_ptr().cast(), self.len);
            libc::munmap(self.rx.as_ptr().cast(), self.len);
        }
    }
}

/// Whether dual views work on this host: 0 untried, 1 yes, 2 no (then never tried again).
static DUAL: AtomicU8 = AtomicU8::new(0);

impl Mapping {
    fn new(size: usize) -> io::Result<Mapping> {
        if DUAL.load(Ordering::Relaxed) != 2 {
            match DualView::new(size) {
                Ok(v) => {
                    DUAL.store(1, Ordering::Relaxed);
                    return Ok(Mapping::Dual(v));
                }
                Err(_) => DUAL.store(2, Ordering::Relaxed),
            }
        }
        Ok(Mapping::Single(region::alloc(size, Protection::READ_WRITE).map_err(io::Error::other)?))
    }

    /// Where code is written.
    fn ptr(&self) -> *mut u8 {
        match self {
            Mapping::Dual(v) => v.rw.as_ptr(),
            Mapping::Single(a) => a.as_ptr::<u8>().cast_mut(),
        }
    }

    /// Where code written at [`Self::ptr`] runs from, relative to it.
    fn exec_offset(&self) -> isize {
        match self {
            Mapping::Dual(v) => (v.rx.as_ptr() as isize).wrapping_sub(v.rw.as_ptr() as isize),
            Mapping::Single(_) => 0,
        }
    }

    fn len(&self) -> usize {
        match self {
            Mapping::Dual(v) => v.len,
            Mapping::Single(a) => a.len(),
        }
    }
}

static POOL: Mutex<Vec<Mapping>> = Mutex::new(Vec::new());

/// Free mappings in the pool (for tests and statistics).
pub fn pooled_mappings() -> usize {
    POOL.lock().map_or(0, |p| p.len())
}

/// Whether mappings are dual views ([`None`] before the first one is made).
pub fn dual_views() -> Option<bool> {
    match DUAL.load(Ordering::Relaxed) {
        1 => Some(true),
        2 => Some(false),
        _ => None,
    }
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
            None => Mapping::new(size)?,
        };
        Ok(RecyclingProvider { mapping: Some(mapping), used: 0, finalized: false })
    }

    /// The address code written at `p` (a pointer `allocate` returned) runs from is
    /// `p + exec_offset()`: 0 unless the mapping has dual views.
    pub fn exec_offset(&self) -> isize {
        self.mapping.as_ref().map_or(0, Mapping::exec_offset)
    }

    /// The mapping, made harmless for the pool: writable again (single view), and every byte
    /// code was written to overwritten with `int3`, so that a stale pointer into freed code
    /// traps instead of running whatever the bytes were (with dual views the read-execute
    /// view stays mapped while pooled, and now holds only traps). `None` (unmapped) if the
    /// protection cannot be changed.
    fn retire(&mut self) -> Option<Mapping> {
        let m = self.mapping.take()?;
        if let Mapping::Single(a) = &m {
            let p = a.as_ptr::<u8>().cast_mut();
            // SAFETY: the mapping is ours; nothing runs from it any more (see `free_memory`).
            if unsafe { region::protect(p, a.len(), Protection::READ_WRITE) }.is_err() {
                return None;
            }
        }
        // SAFETY: the first `used` bytes (at most the mapping's length, see `allocate`) are
        // writable through `ptr()`, and no function in them can run any more.
        unsafe { m.ptr().write_bytes(INT3, self.used.min(m.len())) };
        self.used = 0;
        Some(m)
    }

    /// Gives the mapping back to the pool ([`Self::retire`]d), or unmaps it if the pool is
    /// full or the protection cannot be changed.
    fn release(&mut self) {
        let Some(m) = self.retire() else { return };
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
        if let (Some(m @ Mapping::Single(_)), false) = (&self.mapping, self.finalized) {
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

    /// A retired mapping reads back as traps wherever code was, through the view code runs
    /// from; a single-view mapping is also no longer executable (its protection, per
    /// /proc/self/maps).
    #[test]
    fn freed_code_is_overwritten_with_traps() {
        let mut p = RecyclingProvider::new(1000).expect("maps");
        let w = p.allocate(300, 16, JITMemoryKind::Executable).expect("room");
        // SAFETY: 300 writable bytes at w.
        unsafe { w.write_bytes(0xC3, 300) };
        p.finalize(BranchProtection::None).expect("finalizes");
        let run = (w as usize).wrapping_add_signed(p.exec_offset()) as *const u8;
        let m = p.retire().expect("retires");
        let base = m.ptr().wrapping_offset(m.exec_offset()) as *const u8;
        assert_eq!(run, base, "the first allocation starts the mapping");
        // SAFETY: the whole mapping stays readable through the run view while `m` lives.
        let bytes = unsafe { std::slice::from_raw_parts(base, 300) };
        assert!(bytes.iter().all(|&b| b == INT3), "code overwritten with int3");
        if let Mapping::Single(a) = &m {
            let perms = protection_of(a.as_ptr::<u8>() as usize).expect("mapped");
            assert!(!perms.contains('x'), "pooled single view is not executable: {perms}");
        }
        drop(m);
    }

    /// The permissions (`rwxp`) of the mapping holding `addr`, from /proc/self/maps.
    fn protection_of(addr: usize) -> Option<String> {
        let maps = std::fs::read_to_string("/proc/self/maps").ok()?;
        maps.lines().find_map(|l| {
            let mut f = l.split_whitespace();
            let (lo, hi) = f.next()?.split_once('-')?;
            let (lo, hi) =
                (usize::from_str_radix(lo, 16).ok()?, usize::from_str_radix(hi, 16).ok()?);
            (lo..hi).contains(&addr).then(|| f.next().map(str::to_owned))?
        })
    }

    /// Code written where `allocate` points runs at `exec_offset` from there, also after its
    /// mapping was recycled and rewritten (dual views, or the single-view fallback).
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    #[test]
    fn code_written_through_one_view_runs_from_the_other() {
        for value in [7u8, 42, 99] {
            let mut p = RecyclingProvider::new(1000).expect("maps");
            let w = p.allocate(16, 16, JITMemoryKind::Executable).expect("room");
            // mov eax, imm32; ret
            let code = [0xB8, value, 0, 0, 0, 0xC3];
            // SAFETY: 16 writable bytes at w.
            unsafe { std::ptr::copy_nonoverlapping(code.as_ptr(), w, code.len()) };
            p.finalize(BranchProtection::None).expect("finalizes");
            let at = (w as usize).wrapping_add_signed(p.exec_offset());
            // SAFETY: `at` is the executable address of the function just written.
            let f: extern "C" fn() -> u32 = unsafe { std::mem::transmute(at) };
            assert_eq!(f(), value as u32);
            // SAFETY: f is not called again.
            unsafe { p.free_memory() };
        }
        // Either way the code ran; which memory did it is worth knowing when reading a log.
        if dual_views() != Some(true) {
            eprintln!("this host refused dual views: the single-view fallback was tested");
        }
    }
}
