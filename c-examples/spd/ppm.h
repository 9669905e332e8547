/*
 * ppm.h: an 8-bit RGB image as a binary PPM (P6) file, written whole or
 * not at all (to a temporary name, renamed when complete), so that a
 * failed run never leaves half an image where a good one was.
 */
#ifndef SPD_PPM_H
#define SPD_PPM_H

#include <stddef.h>

/* 1 on success; 0 and a message naming the file and the reason. */
int ppm_write(const char *path, unsigned width, unsigned height, const unsigned char *rgb, char *err,
              size_t err_size);

#endif
