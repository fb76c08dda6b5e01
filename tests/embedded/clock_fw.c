/* What can measure work on QEMU's mps2-an386: SysTick against a loop of a known number of
 * instructions (calibration: run.sh wants 40 instructions per tick under -icount shift=0),
 * and the DWT cycle counter (printed: QEMU 7.2 does not model it, it reads 0). */
#include <stdint.h>
#include "out.h"

#define DEMCR (*(volatile uint32_t *)0xE000EDFC)
#define DWT_CTRL (*(volatile uint32_t *)0xE0001000)
#define DWT_CYCCNT (*(volatile uint32_t *)0xE0001004)

/* 2 * n + 1 instructions: n times (subs, bne) and the mov. */
static void known_loop(uint32_t n) {
    __asm volatile("mov r0, %0\n1:\n\tsubs r0, r0, #1\n\tbne 1b" : : "r"(n) : "r0", "cc");
}

static uint32_t elapsed(uint32_t t0, uint32_t t1) { return (t1 - t0) & 0x00FFFFFFu; }

int main(void) {
    uint32_t t0, t1, c0, c1, n = 1000000, overhead;
    clock_start();
    t0 = clock_ticks();
    t1 = clock_ticks();
    overhead = elapsed(t0, t1);
    DEMCR |= 1u << 24;   /* TRCENA */
    DWT_CYCCNT = 0;
    DWT_CTRL |= 1u;      /* CYCCNTENA */
    c0 = DWT_CYCCNT;
    t0 = clock_ticks();
    known_loop(n);
    t1 = clock_ticks();
    c1 = DWT_CYCCNT;
    out_str("calibration instructions ");
    out_uint(2 * n + 1);
    out_str(" systick_ticks ");
    out_uint(elapsed(t0, t1) - overhead);
    out_str(" overhead_ticks ");
    out_uint(overhead);
    out_str(" dwt_cyccnt_delta ");
    out_uint(c1 - c0);
    out_str(" dwt_ctrl ");
    out_hex32(DWT_CTRL);
    out_str("\n");
    return 0;
}
