//! Stack high-water mark by painting.
//!
//! [`paint`] fills the free RAM between the end of the statics (`__sheap`, cortex-m-rt's symbol
//! for the first address after .bss/.uninit) and just below the current stack pointer with
//! [`PATTERN`]; [`high_water`] later finds the lowest word that no longer holds it. The distance
//! from the top of the stack (`_stack_start`) to that word is the deepest the stack has been since
//! `paint`, plus whatever was already on it (the caller's frames, including the band buffers).

use core::ptr::{addr_of, read_volatile, write_volatile};

/// The paint. Not a plausible pointer, colour or depth pair.
pub const PATTERN: u32 = 0xC5AC_CE55;

/// Bytes left unpainted below the stack pointer of `paint` (its own frame and red zone).
const MARGIN: usize = 64;

extern "C" {
    static _ram_start: u32;
    static __sheap: u32;
    static _stack_start: u32;
}

fn bounds() -> (usize, usize) {
    (addr_of!(__sheap) as usize, addr_of!(_stack_start) as usize)
}

/// RAM the image was linked for (`memory.x`), in bytes.
pub fn ram_bytes() -> usize {
    addr_of!(_stack_start) as usize - ram_start()
}

fn ram_start() -> usize {
    addr_of!(_ram_start) as usize
}

/// Paints the free stack; returns the number of bytes painted.
#[inline(never)]
pub fn paint() -> usize {
    let sp: usize;
    // SAFETY: reads the stack pointer.
    unsafe { core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack)) };
    let (low, _) = bounds();
    let end = (sp - MARGIN) & !3;
    let mut p = low;
    while p < end {
        // SAFETY: [low, end) is RAM below the live stack and above every static.
        unsafe { write_volatile(p as *mut u32, PATTERN) };
        p += 4;
    }
    end.saturating_sub(low)
}

/// The measurement.
pub struct HighWater {
    /// Deepest stack use in bytes, measured from the top of the stack.
    pub used: usize,
    /// RAM below the stack: .data + .bss + .uninit, in bytes.
    pub static_bytes: usize,
    /// The lowest painted word was overwritten: the stack ran into the statics.
    pub overflowed: bool,
}

/// Scans for the lowest overwritten word (see the module docs).
pub fn high_water() -> HighWater {
    let (low, top) = bounds();
    let mut p = low;
    // SAFETY: [low, top) is RAM.
    while p < top && unsafe { read_volatile(p as *const u32) } == PATTERN {
        p += 4;
    }
    // SAFETY: as above; low < top always.
    let overflowed = unsafe { read_volatile(low as *const u32) } != PATTERN;
    HighWater {
        used: top - p,
        static_bytes: low - ram_start(),
        overflowed,
    }
}
