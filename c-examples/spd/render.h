/*
 * render.h: the testing procedure as a whole: every corner eye ray traced,
 * rows shared out to pthreads, four corners averaged per pixel. Each
 * corner's colour depends on its own rays only and counts are sums, so
 * the image and every count are the same whatever the number of threads.
 */
#ifndef SPD_RENDER_H
#define SPD_RENDER_H

#include "camera.h"
#include "whitted.h"

/*
 * Renders cam->size x cam->size pixels with `threads` threads into *rgb
 * (3 bytes a pixel, rows from the top, malloc'ed; the caller frees it)
 * and adds the ray counts to *stats. 0 and a message on failure.
 */
int spd_render(const spd_tracer *tr, const camera *cam, unsigned threads, unsigned char **rgb, spd_stats *stats,
               char *err, size_t err_size);

#endif
