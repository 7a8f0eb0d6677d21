/* BBC micro:bit (nRF51822, Cortex-M0) as QEMU 7.2 models it: 256 KB flash at 0, 16 KB SRAM at
 * 0x20000000 (accesses past it fault). Everything, stack included, has to fit in these 16 KB. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 16K
}
