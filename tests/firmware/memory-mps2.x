/* QEMU mps2-an386 / mps2-an500: 4 MiB at 0x0 (code), 4 MiB at 0x2000_0000 (data). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
