/*
 * text_file.h: reading a small text file whole, for the C test programs that look into an
 * unzipped FMU's modelDescription.xml (closed_loop.c, fmi_host.c).
 */
#ifndef FSMC_TESTS_TEXT_FILE_H
#define FSMC_TESTS_TEXT_FILE_H

#include <stdio.h>
#include <stdlib.h>

/* The whole of a small text file, NUL-terminated (free it), or NULL. */
static inline char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    char *text;
    long size;
    if (f == NULL) return NULL;
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    text = malloc((size_t)size + 1);
    if (text != NULL && fread(text, 1, (size_t)size, f) != (size_t)size) {
        free(text);
        text = NULL;
    }
    if (text != NULL) text[size] = '\0';
    fclose(f);
    return text;
}

#endif
