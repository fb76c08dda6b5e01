/* What the test programs need from their platform: text out, exit status, a clock. Two
 * implementations: semihost.c (the Cortex-M firmware under QEMU) and host_out.c (linux64). */
#ifndef OUT_H
#define OUT_H
#include <stdint.h>
void out_str(const char *s);
void out_hex32(uint32_t v);
/* The 64 bits of a double as 16 hex digits: exact, and no printf needed on the target. */
void out_bits(double v);
void out_uint(uint32_t v);
__attribute__((noreturn)) void out_exit(int status);
/* Ticks of a free-running clock and instructions per tick ("instructions" under QEMU -icount;
 * nanoseconds on the host). */
uint32_t clock_ticks(void);
void clock_start(void);
/* Stack high-water mark: stack_paint() fills the free stack below the caller with a pattern,
 * stack_used() tells how many bytes below the caller's frame were written since (0 on the
 * host, where it is not measured). */
void stack_paint(void);
uint32_t stack_used(void);
#endif
