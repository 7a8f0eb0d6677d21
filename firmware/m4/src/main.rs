//! fixel S2 on a Cortex-M4F (QEMU `mps2-an386`, 64 KB RAM budget): flat, and Gouraud with
//! screen-linear, every-16-pixels, exact and adaptive perspective-correct colour (the perspective
//! knob).
#![no_std]
#![no_main]

use cortex_m_rt::{entry, exception, ExceptionFrame};
use fixel_fw_common::{Board, Variant};

static BOARD: Board = Board {
    name: "m4",
    machine: "mps2-an386",
    variants: &[
        Variant::Flat,
        Variant::Gouraud,
        Variant::GouraudEvery16,
        Variant::GouraudExact,
        Variant::GouraudAdaptive,
    ],
    systick_hz: 25_000_000, // SYSCLK_FRQ of QEMU's mps2 boards
};

#[entry]
fn main() -> ! {
    // One 240-pixel row per semihosting write.
    fixel_fw_common::run::<480, true, { fixel_fw_common::BAND_PIXELS }>(&BOARD)
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    fixel_fw_common::hard_fault(ef)
}
