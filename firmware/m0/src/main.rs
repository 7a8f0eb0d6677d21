//! fixel S2 on a Cortex-M0 (QEMU `microbit`, nRF51822, 16 KB RAM in all): flat and Gouraud
//! (screen-linear).
#![no_std]
#![no_main]

use cortex_m_rt::{entry, exception, ExceptionFrame};
use fixel_fw_common::{Board, Variant};

static BOARD: Board = Board {
    name: "m0",
    machine: "microbit",
    // The frames measured on the Cortex-M0.
    variants: &[Variant::Flat, Variant::Gouraud],
    systick_hz: 16_000_000, // HCLK of QEMU's nRF51
};

#[entry]
fn main() -> ! {
    // 240x8 bands (7,680 bytes for both buffers) leave room in the 16 KB for the one-byte
    // triangle bins (1,984 bytes) and the 64-vertex cache (1,280 bytes); a small write buffer.
    // Bands of 240x12 overflow the stack; 240x10 bands take more instructions than 240x8
    // (their rows straddle the bins' 8-row buckets).
    fixel_fw_common::run::<64, false, { 240 * 8 }>(&BOARD)
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    fixel_fw_common::hard_fault(ef)
}
