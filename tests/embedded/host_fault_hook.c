/* The firmware's fault hook on linux64: print and exit 3. */
#include <stdio.h>
#include <stdlib.h>
void fsmc_fault_hook(const char *message);
void fsmc_fault_hook(const char *message) {
    printf("fault hook: %s\n", message);
    fflush(stdout);
    exit(3);
}
