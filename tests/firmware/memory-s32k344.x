/* NXP S32K344 (automotive Cortex-M7, 160 MHz, lockstep; built and sized
 * only): 4 MiB program flash at 0x0040_0000, 512 KiB SRAM (SRAM0-2) at
 * 0x2040_0000. The part boots through its image vector table (IVT) at the
 * start of flash, which NXP's start-up code provides: not part of this
 * map, so the build proves fit and size, not boot. */
MEMORY
{
  FLASH : ORIGIN = 0x00400000, LENGTH = 4M
  RAM   : ORIGIN = 0x20400000, LENGTH = 512K
}
