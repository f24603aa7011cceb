/*
 * Minimal Cortex-M startup for the emulated boards (mps2-an386 Cortex-M4F,
 * microbit Cortex-M0): vector table, .data copy, .bss zeroing, FPU enable
 * on M4F, newlib semihosting (rdimon) set-up, main(), exit(main's value).
 * Every fault exits through semihosting with a message, so a crash is a
 * non-zero QEMU exit status instead of a hang.
 */
#include <stdint.h>
#include <stdlib.h>

extern int main(void);
extern void initialise_monitor_handles(void);

/* Linker-script symbols (mps2_an386.ld, microbit.ld). */
extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _estack[];

void Reset_Handler(void);
void Fault_Handler(void);

/* Semihosting call (ARM semihosting spec: BKPT 0xAB on M profile). */
static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

#define SYS_WRITE0 0x04
#define SYS_EXIT 0x18
#define ADP_STOPPED_RUNTIME_ERROR_UNKNOWN 0x20023

void Fault_Handler(void)
{
    uint32_t ipsr;
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    static char msg[] = "FAULT: exception 00 (2 NMI, 3 HardFault, 4 MemManage, 5 BusFault, 6 UsageFault)\n";
    msg[17] = (char)('0' + (ipsr / 10u) % 10u);
    msg[18] = (char)('0' + ipsr % 10u);
    semihost(SYS_WRITE0, msg);
    for (;;) {
        semihost(SYS_EXIT, (const void *)ADP_STOPPED_RUNTIME_ERROR_UNKNOWN);
    }
}

void Reset_Handler(void)
{
    /* Sizes from the linker symbols' addresses (integers: to C the symbols
     * are distinct objects, so their pointers are not compared). */
    const uintptr_t data_words = ((uintptr_t)_edata - (uintptr_t)_sdata) / sizeof(uint32_t);
    const uintptr_t bss_words = ((uintptr_t)_ebss - (uintptr_t)_sbss) / sizeof(uint32_t);
    for (uintptr_t i = 0; i < data_words; ++i) {
        _sdata[i] = _sidata[i];
    }
    for (uintptr_t i = 0; i < bss_words; ++i) {
        _sbss[i] = 0u;
    }
#if defined(__ARM_FP)
    /* Full access to CP10 and CP11 (the FPU) in CPACR, else the first
     * floating-point instruction faults (UsageFault / NOCP). */
    volatile uint32_t *const cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= (0xFu << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    initialise_monitor_handles();
    exit(main());
}

/* newlib's exit() runs the atexit list only; nothing here uses C++ or
 * constructors, so the init/fini hooks of crti/crtn are empty. */
void _init(void);
void _fini(void);
void _init(void) {}
void _fini(void) {}

typedef void (*vector_t)(void);

/* Initial stack pointer, then the 15 core exceptions and a few device
 * interrupts (none enabled).  A struct, because ISO C has no conversion
 * from the stack's object pointer to a function pointer. */
typedef struct {
    uint32_t *initial_sp;
    vector_t handlers[15 + 8];
} vector_table_t;

__attribute__((section(".isr_vector"), used))
const vector_table_t vector_table = {
    _estack,
    {
        Reset_Handler,
        Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, /* NMI..UsageFault */
        0, 0, 0, 0,
        Fault_Handler, Fault_Handler, 0, Fault_Handler, Fault_Handler,             /* SVC, DebugMon, PendSV, SysTick */
        Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
        Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    },
};
