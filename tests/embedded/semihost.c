/* Output and exit through ARM semihosting (QEMU -semihosting), SysTick as the clock. */
#include <stdint.h>
#include "out.h"

static int semihost(int op, const void *arg) {
    register int r0 __asm("r0") = op;
    register const void *r1 __asm("r1") = arg;
    __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void out_str(const char *s) { semihost(0x04 /* SYS_WRITE0 */, s); }

static const char HEX[] = "0123456789abcdef";

void out_hex32(uint32_t v) {
    char buf[11] = "0x";
    for (int i = 0; i < 8; i++) buf[2 + i] = HEX[(v >> (28 - 4 * i)) & 0xf];
    buf[10] = 0;
    out_str(buf);
}

void out_bits(double v) {
    union { double d; uint64_t u; } x = {v};
    char buf[17];
    for (int i = 0; i < 16; i++) buf[i] = HEX[(x.u >> (60 - 4 * i)) & 0xf];
    buf[16] = 0;
    out_str(buf);
}

void out_uint(uint32_t v) {
    char buf[11];
    int i = 10;
    buf[i] = 0;
    do { buf[--i] = (char)('0' + v % 10); v /= 10; } while (v != 0);
    out_str(buf + i);
}

void out_exit(int status) {
    /* SYS_EXIT_EXTENDED: QEMU exits with `status` (plain SYS_EXIT on AArch32 only knows 0/1). */
    uint32_t block[2] = {0x20026 /* ADP_Stopped_ApplicationExit */, (uint32_t)status};
    semihost(0x20, block);
    for (;;) {}
}

#define SYST_CSR (*(volatile uint32_t *)0xE000E010)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018)

void clock_start(void) {
    SYST_RVR = 0x00FFFFFF;
    SYST_CVR = 0;
    SYST_CSR = 5; /* enable, processor clock, no interrupt */
}

/* SysTick counts down from 2^24-1: return an up-counting 24-bit value. */
uint32_t clock_ticks(void) { return 0x00FFFFFFu - (SYST_CVR & 0x00FFFFFFu); }

#define STACK_PATTERN 0x5AC35AC3u
extern uint32_t _ram_used_end;
static uint32_t *painted_top;

__attribute__((noinline)) void stack_paint(void) {
    uint32_t *p, here;
    painted_top = (uint32_t *)((uintptr_t)&here & ~(uintptr_t)7) - 16; /* below this frame */
    for (p = &_ram_used_end; p < painted_top; p++) *p = STACK_PATTERN;
}

__attribute__((noinline)) uint32_t stack_used(void) {
    uint32_t *p = &_ram_used_end;
    while (p < painted_top && *p == STACK_PATTERN) p++;
    return (uint32_t)((uintptr_t)painted_top - (uintptr_t)p);
}
