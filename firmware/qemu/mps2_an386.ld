/* QEMU mps2-an386 (Cortex-M4F, AN386): code in ZBT SSRAM1 at 0, data in SSRAM2/3. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
STACK_SIZE = 0x100000;   /* 1 MiB: the BIPED program keeps two biped_comp_t on the stack */
INCLUDE common.ld
