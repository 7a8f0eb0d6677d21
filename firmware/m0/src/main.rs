//! fixel S2 on a Cortex-M0 (QEMU `microbit`, nRF51822, 16 KB RAM in all): flat.
#![no_std]
#![no_main]

use cortex_m_rt::{entry, exception, ExceptionFrame};
use fixel_fw_common::{Board, Variant};

static BOARD: Board = Board {
    name: "m0",
    machine: "microbit",
    // Flat only: the Gouraud variant's deeper setup frame does not fit beside the 15 KB of
    // band buffers in the 16 KB of RAM (measured with FIXEL_FW_M0_RAM_KB=32 firmware/run.sh).
    variants: &[Variant::Flat],
    systick_hz: 16_000_000, // HCLK of QEMU's nRF51
};

#[entry]
fn main() -> ! {
    // A small write buffer: the two band buffers already take 15 KB of the 16 KB.
    fixel_fw_common::run::<64, false>(&BOARD)
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    fixel_fw_common::hard_fault(ef)
}
