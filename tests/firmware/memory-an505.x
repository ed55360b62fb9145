/* QEMU mps2-an505 (Cortex-M33, secure state): SSRAM1 4 MiB at its secure
 * alias 0x1000_0000 (code; the reset vector table is read there), SSRAM2+3
 * 4 MiB at the secure alias 0x3800_0000 (data). */
MEMORY
{
  FLASH : ORIGIN = 0x10000000, LENGTH = 4M
  RAM   : ORIGIN = 0x38000000, LENGTH = 4M
}
