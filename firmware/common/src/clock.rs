//! A monotonic 64-bit tick counter built on the 24-bit SysTick, and its conversion to
//! instructions under `-icount shift=0`.
//!
//! SysTick counts down from its reload value (0xFF_FFFF: a period of 2^24 ticks) and wraps.
//! [`Clock::now`] adds the distance travelled since the previous read, modulo 2^24, so it is
//! exact as long as two reads are less than 2^24 ticks apart: 671 M instructions at 25 MHz,
//! 1 G at 16 MHz. The harness reads it at every tile flush and around every frame, far more often.
//!
//! QEMU clocks SysTick (CLKSOURCE = core) from the board's core clock and, with `-icount
//! shift=0`, advances virtual time by exactly 1 ns per instruction, so an interval of `t` ticks
//! is `t * 1e9 / hz` instructions (±1 tick of quantisation per read).

use core::cell::Cell;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_semihosting::hprintln;

const MASK: u32 = 0x00FF_FFFF;

/// Monotonic tick counter (see the module docs).
pub struct Clock {
    last: Cell<u32>,
    ticks: Cell<u64>,
    hz: u32,
}

impl Clock {
    /// Starts SysTick on the core clock with the largest reload value.
    pub fn start(mut syst: SYST, hz: u32) -> Self {
        syst.disable_interrupt();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(MASK);
        syst.clear_current();
        syst.enable_counter();
        Clock {
            last: Cell::new(SYST::get_current()),
            ticks: Cell::new(0),
            hz,
        }
    }

    /// Ticks since [`Clock::start`].
    #[inline(always)]
    pub fn now(&self) -> u64 {
        let current = SYST::get_current();
        let elapsed = self.last.get().wrapping_sub(current) & MASK;
        self.last.set(current);
        let t = self.ticks.get() + elapsed as u64;
        self.ticks.set(t);
        t
    }

    /// Converts a tick interval to instructions (exact for icount shift=0 up to quantisation).
    pub fn insns(&self, ticks: u64) -> u64 {
        ticks * 1_000_000_000 / self.hz as u64
    }

    /// Times a loop of known length and checks that the tick-to-instruction ratio is what
    /// [`Clock::insns`] assumes (within 0.5 %). Prints the result; `false` if it is off, which
    /// means QEMU was not started with `-icount shift=0` or models another clock.
    #[inline(never)]
    pub fn calibrate(&self) -> bool {
        const ITERATIONS: u32 = 1_000_000;
        let t0 = self.now();
        spin(ITERATIONS);
        let t1 = self.now();
        let expected = 2 * ITERATIONS as u64; // `subs` + `bne` per iteration
        let measured = self.insns(t1 - t0);
        let ok = measured.abs_diff(expected) * 200 <= expected;
        hprintln!(
            "calibration: {} instructions took {} ticks = {} instructions by the {} Hz clock: {}",
            expected,
            t1 - t0,
            measured,
            self.hz,
            if ok {
                "ok"
            } else {
                "FAIL (is QEMU running with -icount shift=0?)"
            }
        );
        ok
    }
}

/// Exactly `2 * n` instructions (n >= 1).
#[inline(always)]
fn spin(n: u32) {
    // SAFETY: touches only r0 and the flags.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs r0, #1",
            "bne 2b",
            inout("r0") n => _,
            options(nomem, nostack),
        );
    }
}
