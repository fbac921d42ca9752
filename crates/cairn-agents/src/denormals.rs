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
/// Returns whether the mode could be set: `false` on processors without such a mode, where nothing changes.
pub fn flush_denormals() -> bool {
    imp::flush()
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code, deprecated)]
mod imp {
    /// FTZ (bit 15) and DAZ (bit 6) of MXCSR.
    const FLUSH: u32 = 0x8040;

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
    pub fn flush() -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
