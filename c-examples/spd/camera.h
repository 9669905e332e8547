/*
 * camera.h: the eye rays of the SPD testing procedure. One ray through
 * every pixel corner of an N x N image, (N + 1) x (N + 1) in all, with
 * the reading s = 1 of NFF's `angle` (../shared/spd/README.md section 2):
 * the outermost corner rays lie exactly at +-angle/2, the reading that
 * reproduces Havran's eye-ray hit counts.
 */
#ifndef SPD_CAMERA_H
#define SPD_CAMERA_H

#include <stdio.h>

#include "nff.h"
#include "vec.h"

typedef struct {
    dvec3 eye, dir, right, up; /* right-handed: R = D x up, U = R x D */
    double half_width;         /* tan(angle / 2) */
    unsigned size;             /* N pixels per side, N + 1 corner rays */
} camera;

/* The camera of `view` for an N x N image; 0 and a message if there is none. */
static inline int camera_init(camera *c, const nff_view *view, unsigned size, char *err, size_t err_size)
{
    dvec3 d, r;
    if (size == 0) {
        snprintf(err, err_size, "image size must be at least 1 pixel");
        return 0;
    }
    c->eye = v3d(view->from);
    d = vsub(v3d(view->at), c->eye);
    if (!(vlength(d) > 0.0 && vfinite(d))) {
        snprintf(err, err_size, "view: 'from' and 'at' coincide");
        return 0;
    }
    c->dir = vnormalize(d);
    r = vcross(c->dir, v3d(view->up));
    if (!(vlength(r) > 0.0 && vfinite(r))) {
        snprintf(err, err_size, "view: 'up' (%g, %g, %g) is parallel to the viewing direction", view->up[0],
                 view->up[1], view->up[2]);
        return 0;
    }
    c->right = vnormalize(r);
    c->up = vcross(c->right, c->dir);
    if (!(view->angle > 0.0 && view->angle < 180.0)) {
        snprintf(err, err_size, "view: angle %g is not between 0 and 180 degrees", view->angle);
        return 0;
    }
    c->half_width = tan(view->angle * (3.14159265358979323846 / 180.0) / 2.0);
    c->size = size;
    return 1;
}

/* The unit direction through corner (i, j), j = 0 at the top. */
static inline dvec3 camera_direction(const camera *c, unsigned i, unsigned j)
{
    double n = (double)c->size;
    double x = c->half_width * (2.0 * (double)i / n - 1.0);
    double y = c->half_width * (1.0 - 2.0 * (double)j / n);
    return vnormalize(vadd(vadd(c->dir, vmul(c->right, x)), vmul(c->up, y)));
}

#endif
