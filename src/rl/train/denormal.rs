//! Subnormal floats flushed to zero on a training thread, for as long as a guard lives.

/// Flush-to-zero and denormals-are-zero for this thread's vector arithmetic while it lives, as
/// torch's `set_flush_denormal(True)`. Adam's moments decay geometrically where gradients vanish and
/// sink into the subnormal range, where every operation on them takes a slow path: a 300k-step run
/// of `chase_cow` took 34.1 s without this and 24.9 s with it, and gave the same policy byte for byte.
/// Values below 1.2e-38 count as 0 (against Adam's eps of 1e-5 and weights of order 0.1 they weigh
/// nothing).
pub(super) struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    pub(super) fn on_this_thread() -> FlushDenormals {
        #[cfg(target_arch = "x86_64")]
        {
            let saved = mxcsr::get();
            // FTZ (bit 15) and DAZ (bit 6).
            mxcsr::set(saved | 0x8040);
            FlushDenormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushDenormals {}
    }
}

impl Drop for FlushDenormals {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        mxcsr::set(self.saved);
    }
}

#[cfg(target_arch = "x86_64")]
mod mxcsr {
    use std::arch::asm;

    pub fn get() -> u32 {
        let mut v: u32 = 0;
        // SAFETY: stmxcsr stores the 4-byte control register to the address given, a live u32.
        unsafe { asm!("stmxcsr [{}]", in(reg) &mut v, options(nostack, preserves_flags)) };
        v
    }

    pub fn set(v: u32) {
        // SAFETY: ldmxcsr loads the control register from a live u32; the values set here only
        // change rounding of subnormals and keep all exceptions masked as they were.
        unsafe { asm!("ldmxcsr [{}]", in(reg) &v, options(nostack, readonly, preserves_flags)) };
    }
}
