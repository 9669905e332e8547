/*
 * ppm.c: the P6 writer of ppm.h.
 */
#include "ppm.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int ppm_write(const char *path, unsigned width, unsigned height, const unsigned char *rgb, char *err,
              size_t err_size)
{
    size_t len = strlen(path) + 16, bytes = (size_t)width * height * 3;
    char *tmp = malloc(len);
    FILE *f;
    int ok;
    if (!tmp) {
        snprintf(err, err_size, "%s: out of memory", path);
        return 0;
    }
    snprintf(tmp, len, "%s.part", path);
    f = fopen(tmp, "wb");
    if (!f) {
        snprintf(err, err_size, "cannot write '%s': %s", path, strerror(errno));
        free(tmp);
        return 0;
    }
    ok = fprintf(f, "P6\n%u %u\n255\n", width, height) > 0 && fwrite(rgb, 1, bytes, f) == bytes;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) {
        snprintf(err, err_size, "cannot write '%s': %s", path, strerror(errno));
        remove(tmp);
        free(tmp);
        return 0;
    }
    free(tmp);
    return 1;
}
