/* Minimal Cortex-M4F startup for the test firmware: vector table, .data copy, .bss clear,
 * FPU on, main(), exit through semihosting. A HardFault prints its registers and exits 4. */
#include <stdint.h>
#include "out.h"

extern uint32_t _stack_top, _data_load, _data_start, _data_end, _bss_start, _bss_end;
int main(void);
void reset_handler(void);
void fault_handler(void);

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))&_stack_top, reset_handler, fault_handler /* NMI */, fault_handler /* HardFault */,
    fault_handler, fault_handler, fault_handler, 0, 0, 0, 0, fault_handler, fault_handler, 0,
    fault_handler, fault_handler};

void reset_handler(void) {
    uint32_t *src = &_data_load, *dst = &_data_start;
    while (dst < &_data_end) *dst++ = *src++;
    for (dst = &_bss_start; dst < &_bss_end; dst++) *dst = 0;
    /* CPACR: full access to CP10/CP11 (the FPU), before any floating-point instruction; the
     * hard-float ABI passes doubles in FPU registers even though arithmetic is soft-float. */
    *(volatile uint32_t *)0xE000ED88 |= 0xFu << 20;
    __asm volatile("dsb\n\tisb" ::: "memory");
    out_exit(main());
}

void fault_handler(void) {
    uint32_t ipsr, cfsr = *(volatile uint32_t *)0xE000ED28;
    __asm volatile("mrs %0, ipsr" : "=r"(ipsr));
    out_str("FAULT: exception ");
    out_hex32(ipsr);
    out_str(" CFSR ");
    out_hex32(cfsr);
    out_str("\n");
    out_exit(4);
}
