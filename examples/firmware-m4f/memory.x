/* STM32F405RG, the MCU of QEMU's netduinoplus2 board (and of many flight controllers):
   1 MiB of flash at 0x0800_0000 (QEMU aliases it at 0 for the vector fetch), and
   112 + 16 KiB of contiguous SRAM at 0x2000_0000. The 64 KiB CCM at 0x1000_0000 is left
   unused. cortex-m-rt's link.x puts the stack at the top of RAM, growing down. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
