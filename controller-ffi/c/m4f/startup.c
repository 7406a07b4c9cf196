/*
 * Start-up of the Cortex-M4F program on QEMU mps2-an386: vector table, reset handler
 * (copy .data, zero .bss, enable the FPU before any floating-point instruction), fault
 * handlers and ARM semihosting (console output and exit status). No C library.
 */
#include <stddef.h>
#include <stdint.h>

#include "semihost.h"

extern uint32_t _stack_top, _data_load, _data_start, _data_end, _bss_start, _bss_end;
int main(void);
void Reset_Handler(void);
void Fault_Handler(void);

typedef void (*vector)(void);

/* Initial stack pointer, reset, NMI, HardFault, MemManage, BusFault, UsageFault. */
__attribute__((section(".vectors"), used)) static const vector vectors[7] = {
    (vector)(uintptr_t)&_stack_top, Reset_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler};

int semihost_call(int op, const void *arg) {
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_write0(const char *s) { semihost_call(0x04, s); }

void semihost_exit(int code) {
    /* SYS_EXIT_EXTENDED: ADP_Stopped_ApplicationExit with the status. */
    uint32_t args[2];
    args[0] = 0x20026u;
    args[1] = (uint32_t)code;
    semihost_call(0x20, args);
    for (;;) {
    }
}

void Fault_Handler(void) {
    semihost_write0("FAULT: hard fault in the M4F program\n");
    semihost_exit(2);
}

void Reset_Handler(void) {
    uint32_t *src = &_data_load, *dst;
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    for (dst = &_data_start; dst < &_data_end;) *dst++ = *src++;
    for (dst = &_bss_start; dst < &_bss_end;) *dst++ = 0;
    /* CP10 and CP11 full access: the hard-float ABI uses the FPU from the first call. */
    *cpacr |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    semihost_exit(main());
}
