/* STM32H743 (Cortex-M7, 480 MHz; built and sized only): 2 MiB flash at
 * 0x0800_0000; the 512 KiB AXI SRAM at 0x2400_0000 holds .data, .bss (the
 * arena) and the stack. (The 128 KiB DTCM at 0x2000_0000 would be the
 * faster home of the arena, which fits it; DMA does not reach DTCM, which
 * only the CPU needs here.) */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 2M
  RAM   : ORIGIN = 0x24000000, LENGTH = 512K
}
