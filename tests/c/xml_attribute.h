/*
 * xml_attribute.h: one attribute of an element in a modelDescription.xml, for the C hosts of tests/c
 * and benches/c_anchor
 * (a test's parser, not a general one: the files are the exporter's own).
 */
#ifndef FSMC_TESTS_XML_ATTRIBUTE_H
#define FSMC_TESTS_XML_ATTRIBUTE_H

#include <stdio.h>
#include <string.h>

/* Copies the value of attribute `attr` found at or after `from` (before the next '>'). */
static inline int attribute(const char *from, const char *attr, char *out, size_t len) {
    char key[64];
    const char *p, *end, *close = strchr(from, '>');
    size_t n;
    snprintf(key, sizeof key, " %s=\"", attr);
    p = strstr(from, key);
    if (p == NULL || (close != NULL && p > close)) return 0;
    p += strlen(key);
    end = strchr(p, '"');
    if (end == NULL || (n = (size_t)(end - p)) >= len) return 0;
    memcpy(out, p, n);
    out[n] = '\0';
    return 1;
}

#endif
