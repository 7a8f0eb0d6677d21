/* Raspberry Pi Pico: RP2040 with 2 MB of QSPI flash (W25Q16JV) at 0x10000000, whose first 256
 * bytes are the second-stage bootloader (rp2040-boot2's W25Q080 loader, the Pico's), and
 * 264 KB of SRAM (banks 0-3 striped, then the 4 KB banks 4 and 5). */
MEMORY {
    BOOT2 : ORIGIN = 0x10000000, LENGTH = 0x100
    FLASH : ORIGIN = 0x10000100, LENGTH = 2048K - 0x100
    RAM   : ORIGIN = 0x20000000, LENGTH = 264K
}

SECTIONS {
    /* The second-stage bootloader, first in flash. */
    .boot2 ORIGIN(BOOT2) :
    {
        KEEP(*(.boot2));
    } > BOOT2
} INSERT BEFORE .text;
