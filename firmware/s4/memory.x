/* mps2-an386 (AN386, Cortex-M4F) as QEMU 7.2 models it:
 *   0x00000000 ZBT SSRAM1, 4 MB: the code memory the vector table is fetched from ("flash");
 *   0x20000000 ZBT SSRAM2/3, 4 MB.
 * The image is given 1 MB of code memory and only 64 KB of RAM, an STM32F4-class budget
 * (QEMU does not enforce it: the stack painting reports the real use). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 1M
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
