/* QEMU mps2-an386 (Cortex-M4, AN386 FPGA image), verified with `info mtree -f`:
 *   0x0000_0000 .. 0x003f_ffff  ZBT SSRAM1, 4 MiB (code; mirrored at 0x0040_0000)
 *   0x2000_0000 .. 0x203f_ffff  ZBT SSRAM2/3, 4 MiB (data; mirrored at 0x2040_0000)
 * The real board loads SSRAM1 from its SD card; here QEMU's -kernel loads the ELF. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
