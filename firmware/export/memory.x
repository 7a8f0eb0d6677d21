/* mps2-an386 (AN386, Cortex-M4F) as QEMU 7.2 models it:
 *   0x00000000 ZBT SSRAM1, 4 MB: the code memory the vector table is fetched from ("flash");
 *   0x20000000 ZBT SSRAM2/3, 4 MB.
 * An exported scene brings its own meshes, textures and buffer sizes: the image is given 2 MB
 * of code memory and 1 MB of RAM, room for scenes well beyond a small microcontroller's. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 2M
  RAM   : ORIGIN = 0x20000000, LENGTH = 1M
}
