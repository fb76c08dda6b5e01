/* The test firmware's fault hook: print the library's fault record and exit with status 3
 * (a real product would log it and reset, as fault_fw.c shows). */
#include "out.h"
#include "fsmc_embedded.h"

void fsmc_fault_hook(const char *message) {
    out_str("fault hook: ");
    out_str(message);
    out_str("\n");
    out_exit(3);
}
