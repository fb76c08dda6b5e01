/* out.h on linux64: stdio, exit(), CLOCK_MONOTONIC in ns (masked to 24 bits like SysTick). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "out.h"

void out_str(const char *s) { fputs(s, stdout); }
void out_hex32(uint32_t v) { printf("0x%08x", (unsigned)v); }
void out_bits(double v) {
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    printf("%016llx", (unsigned long long)u);
}
void out_uint(uint32_t v) { printf("%u", (unsigned)v); }
void out_exit(int status) {
    fflush(stdout);
    exit(status);
}
void clock_start(void) {}
uint32_t clock_ticks(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (uint32_t)((uint64_t)t.tv_sec * 1000000000u + (uint64_t)t.tv_nsec) & 0x00FFFFFFu;
}
void stack_paint(void) {}
uint32_t stack_used(void) { return 0; }
