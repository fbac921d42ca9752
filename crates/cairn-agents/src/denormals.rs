//! Flushing subnormal floats to zero on the threads that train.
//!
//! Adam's second-moment estimate of a weight whose gradient is zero (a weight from an input that never varies, or
//! into a unit that never fires) decays by `beta2` every update, and after some thousands of updates it is a
//! subnormal number. x86 cores handle subnormal operands through a microcode assist that costs about a hundred
//! cycles an element, so the element-wise passes of the optimiser slow down by an order of magnitude. On a ChestPush
//! DDPG run of 6,400 updates this made the whole run 1.5x slower (`docs/performance.md`).
//!
//! Setting the processor's flush-to-zero and denormals-are-zero modes (FTZ / DAZ on x86-64, FZ on aarch64) makes
//! subnormal results and operands zero instead, as PyTorch's `torch.set_flush_denormal(True)` does. Values below
//! 1.2e-38 are far below anything that changes a network's output, so learning is unaffected.

/// Sets flush-to-zero and denormals-are-zero on the calling thread (threads it starts afterwards inherit the mode).
///
/// Returns whether the mode could be set: `false` on processors without such a mode, where nothing changes. The
/// mode stays after the call: a host that shares the thread with other code (an interpreter: NumPy and PyTorch
/// compute on it) keeps it with [`FloatMode`], as the trainer does.
pub fn flush_denormals() -> bool {
    imp::flush()
}

/// A thread's floating-point control state (MXCSR on x86-64, FPCR on aarch64), to put back later: what a host's
/// thread had before training flushed its subnormals.
///
/// ```
/// let before = cairn_agents::FloatMode::current();
/// cairn_agents::flush_denormals();
/// before.restore();
/// assert_eq!(cairn_agents::FloatMode::current(), before);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FloatMode(imp::State);

impl FloatMode {
    /// The calling thread's mode.
    #[must_use]
    pub fn current() -> Self {
        Self(imp::state())
    }

    /// Puts the calling thread's mode back to this.
    pub fn restore(self) {
        imp::set_state(self.0);
    }
}

/// Flushes subnormals on the calling thread until dropped, then restores the mode it found (on every exit path,
/// a panic's unwinding included): [`Trainer::run`](https://docs.rs/cairn-train) holds one.
#[derive(Debug)]
#[must_use = "the mode is restored when the guard is dropped"]
pub struct FlushGuard {
    saved: FloatMode,
}

impl Drop for FlushGuard {
    fn drop(&mut self) {
        self.saved.restore();
    }
}

/// [`flush_denormals`] until the returned guard is dropped.
pub fn flush_denormals_scoped() -> FlushGuard {
    let saved = FloatMode::current();
    flush_denormals();
    FlushGuard { saved }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code, deprecated)]
mod imp {
    /// FTZ (bit 15) and DAZ (bit 6) of MXCSR.
    const FLUSH: u32 = 0x8040;

    /// MXCSR's control bits (its low six bits are sticky status flags that any arithmetic sets: not a mode).
    pub type State = u32;

    /// The status flags of MXCSR.
    const FLAGS: u32 = 0x3f;

    pub fn state() -> State {
        // SAFETY: reading MXCSR has no effect.
        unsafe { std::arch::x86_64::_mm_getcsr() & !FLAGS }
    }

    pub fn set_state(state: State) {
        // SAFETY: writes back control bits read from this register, keeping the current status flags (see
        // `flush` for what the control bits change).
        unsafe { std::arch::x86_64::_mm_setcsr((std::arch::x86_64::_mm_getcsr() & FLAGS) | (state & !FLAGS)) };
    }

    pub fn flush() -> bool {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        // SAFETY: the SSE control register always exists on x86-64 and only the two flush bits change. They alter
        // arithmetic on subnormal values only (which become zero); no memory is touched. Rust's documentation calls
        // any change of MXCSR undefined behaviour because constant folding at compile time keeps IEEE subnormals
        // while the run time flushes them: results may differ by values below 1.2e-38, never more.
        unsafe { _mm_setcsr(_mm_getcsr() | FLUSH) };
        true
    }
}

#[cfg(target_arch = "aarch64")]
#[allow(unsafe_code)]
mod imp {
    /// FZ (bit 24) of FPCR.
    const FLUSH: u64 = 1 << 24;

    /// FPCR.
    pub type State = u64;

    pub fn state() -> State {
        let fpcr: u64;
        // SAFETY: reading FPCR has no effect.
        unsafe { std::arch::asm!("mrs {}, fpcr", out(reg) fpcr) };
        fpcr
    }

    pub fn set_state(state: State) {
        // SAFETY: writes back a value read from this register.
        unsafe { std::arch::asm!("msr fpcr, {}", in(reg) state) };
    }

    pub fn flush() -> bool {
        let mut fpcr: u64;
        // SAFETY: FPCR always exists on aarch64 and only the flush bit changes (see the x86-64 case).
        unsafe {
            std::arch::asm!("mrs {}, fpcr", out(reg) fpcr);
            std::arch::asm!("msr fpcr, {}", in(reg) fpcr | FLUSH);
        }
        true
    }
}

#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
mod imp {
    /// No mode to keep.
    pub type State = ();

    pub fn state() -> State {}

    pub fn set_state(_: State) {}

    pub fn flush() -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scoped_flush_gives_the_thread_its_mode_back() {
        std::thread::spawn(|| {
            let before = FloatMode::current();
            let tiny = std::hint::black_box(f32::MIN_POSITIVE);
            {
                let _guard = flush_denormals_scoped();
                if cfg!(any(target_arch = "x86_64", target_arch = "aarch64")) {
                    assert_eq!(std::hint::black_box(tiny) * std::hint::black_box(0.5), 0.0);
                }
            }
            assert_eq!(FloatMode::current(), before);
            assert!(std::hint::black_box(tiny) * std::hint::black_box(0.5) > 0.0, "subnormals are back");
            // A panic inside the scope restores it too.
            let caught = std::panic::catch_unwind(|| {
                let _guard = flush_denormals_scoped();
                panic!("inside the scope");
            });
            assert!(caught.is_err());
            assert_eq!(FloatMode::current(), before);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn subnormal_results_become_zero_on_a_flushed_thread() {
        let flushed = std::thread::spawn(|| {
            let supported = flush_denormals();
            let tiny = std::hint::black_box(f32::MIN_POSITIVE);
            let inherited =
                std::thread::spawn(move || std::hint::black_box(tiny) * std::hint::black_box(0.5)).join().unwrap();
            (supported, std::hint::black_box(tiny) * std::hint::black_box(0.5), inherited)
        })
        .join()
        .unwrap();
        let (supported, own, inherited) = flushed;
        if supported {
            assert_eq!(own, 0.0, "the flushed thread still makes subnormals");
            assert_eq!(inherited, 0.0, "a thread started by a flushed thread makes subnormals");
        }
        // This thread was never flushed: IEEE arithmetic as usual.
        let tiny = std::hint::black_box(f32::MIN_POSITIVE);
        assert!(std::hint::black_box(tiny) * 0.5 > 0.0);
    }
}
