/* The fault path: a deliberate out-of-bounds index inside a test build of the library
 * (fsmc_fault_probe, feature fault-probe) panics;
 * the library records the fault and calls this firmware's hook, which resets the MCU
 * (SCB AIRCR SYSRESETREQ). After the reset, the record is still there (fsmc_last_fault):
 * exit 0 only if the second boot sees the first boot's fault. */
#include <stddef.h>
#include <stdint.h>
#include "out.h"
#include "fsmc_embedded.h"
double fsmc_fault_probe(size_t index); /* the test build only */

/* Counts boots across resets (in .uninit, like the library's record). */
__attribute__((section(".uninit.boots"))) static uint32_t boots;

void fsmc_fault_hook(const char *message) {
    out_str("fault hook: ");
    out_str(message);
#ifdef HOOK_RETURNS
    /* A hook that returns: the library then executes `udf`, and the HardFault handler of
     * startup.c reports it (exit status 4). */
    out_str("\nfault hook: returning\n");
    return;
#endif
    out_str("\nfault hook: system reset\n");
    *(volatile uint32_t *)0xE000ED0C = 0x05FA0004u; /* AIRCR: VECTKEY | SYSRESETREQ */
    __asm volatile("dsb");
    for (;;) {}
}

int main(void) {
    const char *fault = fsmc_last_fault();
    if (fault == NULL) {
        boots = 1;
        out_str("boot 1: no fault recorded; calling fsmc_fault_probe(5)\n");
        fsmc_fault_probe(5);
        out_str("boot 1: fsmc_fault_probe returned\n");
        return 1;
    }
    out_str("boot ");
    out_uint(++boots);
    out_str(": recorded fault: ");
    out_str(fault);
    out_str("\n");
    return boots == 2 ? 0 : 1;
}
