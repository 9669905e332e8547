/*
 * render.c: rows of corner rays shared out to threads (render.h).
 */
#include "render.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const spd_tracer *tr;
    const camera *cam;
    dvec3 *corners; /* (N + 1) x (N + 1); each row written by one thread */
    pthread_mutex_t lock; /* guards next_row and the failure */
    unsigned next_row;
    int failed;
    char err[512];
} job;

typedef struct {
    job *job;
    spd_stats stats;
} worker;

static int take_row(job *jb, unsigned *row)
{
    int ok;
    pthread_mutex_lock(&jb->lock);
    ok = !jb->failed && jb->next_row < jb->cam->size + 1;
    if (ok)
        *row = jb->next_row++;
    pthread_mutex_unlock(&jb->lock);
    return ok;
}

static void *trace_rows(void *arg)
{
    worker *w = (worker *)arg;
    job *jb = w->job;
    unsigned n = jb->cam->size + 1, i, j;
    char err[256];
    while (take_row(jb, &j)) {
        for (i = 0; i < n; i++) {
            spd_ray ray;
            vstore(jb->cam->eye, ray.org);
            vstore(camera_direction(jb->cam, i, j), ray.dir);
            ray.tmin = 0.0f;
            ray.tmax = INFINITY;
            if (!spd_trace_eye(jb->tr, &ray, &w->stats, &jb->corners[(size_t)j * n + i], err, sizeof err)) {
                pthread_mutex_lock(&jb->lock);
                if (!jb->failed) {
                    jb->failed = 1;
                    snprintf(jb->err, sizeof jb->err, "eye ray (%u, %u): %s", i, j, err);
                }
                pthread_mutex_unlock(&jb->lock);
                return NULL;
            }
        }
    }
    return NULL;
}

/* A colour channel as a byte: clamped to [0, 1], rounded. */
static unsigned char to_byte(double x)
{
    if (isnan(x))
        return 0;
    return (unsigned char)floor(fmin(fmax(x, 0.0), 1.0) * 255.0 + 0.5);
}

int spd_render(const spd_tracer *tr, const camera *cam, unsigned threads, unsigned char **rgb, spd_stats *stats,
               char *err, size_t err_size)
{
    size_t n = (size_t)cam->size + 1, x, y;
    unsigned t, started = 0;
    job jb;
    worker *workers;
    pthread_t *ids;
    unsigned char *img;
    int ok = 1;

    if (threads == 0) {
        snprintf(err, err_size, "thread count must be at least 1");
        return 0;
    }
    if (threads > n)
        threads = (unsigned)n;
    memset(&jb, 0, sizeof jb);
    jb.tr = tr;
    jb.cam = cam;
    jb.corners = malloc(n * n * sizeof *jb.corners);
    img = malloc((size_t)cam->size * cam->size * 3);
    workers = calloc(threads, sizeof *workers);
    ids = calloc(threads, sizeof *ids);
    if (!jb.corners || !img || !workers || !ids) {
        snprintf(err, err_size, "out of memory for a %u x %u image", cam->size, cam->size);
        free(jb.corners);
        free(img);
        free(workers);
        free(ids);
        return 0;
    }
    pthread_mutex_init(&jb.lock, NULL);
    for (t = 0; t < threads; t++)
        workers[t].job = &jb;
    /* the calling thread is worker 0; the others are started */
    for (t = 1; t < threads; t++) {
        if (pthread_create(&ids[t], NULL, trace_rows, &workers[t]) != 0)
            break;
        started++;
    }
    trace_rows(&workers[0]);
    for (t = 1; t <= started; t++)
        pthread_join(ids[t], NULL);
    pthread_mutex_destroy(&jb.lock);

    if (jb.failed) {
        snprintf(err, err_size, "%s", jb.err);
        ok = 0;
    } else {
        for (t = 0; t < threads; t++)
            spd_stats_add(stats, &workers[t].stats);
        for (y = 0; y < cam->size; y++) {
            for (x = 0; x < cam->size; x++) {
                const dvec3 *c = jb.corners;
                dvec3 sum = vmul(vadd(vadd(vadd(c[y * n + x], c[y * n + x + 1]), c[(y + 1) * n + x]),
                                      c[(y + 1) * n + x + 1]),
                                 0.25);
                unsigned char *px = img + 3 * (y * cam->size + x);
                px[0] = to_byte(sum.x);
                px[1] = to_byte(sum.y);
                px[2] = to_byte(sum.z);
            }
        }
    }
    free(jb.corners);
    free(workers);
    free(ids);
    if (!ok) {
        free(img);
        return 0;
    }
    *rgb = img;
    return 1;
}
