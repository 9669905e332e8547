/*
 * prims.c: float primitives, their bounds and the hit refinement (see
 * prims.h). The float arithmetic here is librsa's, operation for
 * operation, because the scene diagonal it yields sets the offset of
 * every spawned ray.
 */
#include "prims.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>

static void box_empty(float lo[3], float hi[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        lo[k] = INFINITY;
        hi[k] = -INFINITY;
    }
}

static void box_grow(float lo[3], float hi[3], const float p[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        lo[k] = fminf(lo[k], p[k]);
        hi[k] = fmaxf(hi[k], p[k]);
    }
}

/* Widen a box computed in double and rounded to float by a few ulps, so
   that it stays conservative (librsa pads sphere and cone boxes so). */
static void box_pad(float lo[3], float hi[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        float e = fmaxf(fmaxf(fabsf(lo[k]), fabsf(hi[k])) * (4.0f * FLT_EPSILON), FLT_MIN);
        lo[k] = lo[k] - e;
        hi[k] = hi[k] + e;
    }
}

static void sphere_bounds(prim *p)
{
    int k;
    for (k = 0; k < 3; k++) {
        p->lo[k] = p->a[k] - p->r0;
        p->hi[k] = p->a[k] + p->r0;
    }
    box_pad(p->lo, p->hi);
}

/* A cone's box: the boxes of its two end discs. */
static void cone_bounds(prim *p)
{
    float ax[3], eb[3], ea[3];
    dvec3 axis;
    double e[3];
    int k;
    for (k = 0; k < 3; k++)
        ax[k] = p->b[k] - p->a[k];
    axis = vnormalize(v3f(ax));
    e[0] = 1.0 - axis.x * axis.x;
    e[1] = 1.0 - axis.y * axis.y;
    e[2] = 1.0 - axis.z * axis.z;
    for (k = 0; k < 3; k++) {
        double s = sqrt(fmax(e[k], 0.0));
        eb[k] = to_f32(s * (double)p->r0);
        ea[k] = to_f32(s * (double)p->r1);
    }
    for (k = 0; k < 3; k++) {
        p->lo[k] = fminf(p->a[k] - eb[k], p->b[k] - ea[k]);
        p->hi[k] = fmaxf(p->a[k] + eb[k], p->b[k] + ea[k]);
    }
    box_pad(p->lo, p->hi);
}

static void to_float3(const double in[3], float out[3])
{
    out[0] = to_f32(in[0]);
    out[1] = to_f32(in[1]);
    out[2] = to_f32(in[2]);
}

prim *prims_from_nff(const nff_scene *scene)
{
    prim *prims = calloc(scene->n_objects ? scene->n_objects : 1, sizeof *prims);
    size_t i, k;
    if (!prims)
        return NULL;
    for (i = 0; i < scene->n_objects; i++) {
        const nff_object *o = &scene->objects[i];
        prim *p = &prims[i];
        switch (o->kind) {
        case NFF_SPHERE:
            p->kind = PRIM_SPHERE;
            to_float3(o->p, p->a);
            p->r0 = to_f32(o->p[3]);
            sphere_bounds(p);
            break;
        case NFF_CONE:
            p->kind = PRIM_CONE;
            to_float3(o->p, p->a);
            p->r0 = to_f32(o->p[3]);
            to_float3(o->p + 4, p->b);
            p->r1 = to_f32(o->p[7]);
            cone_bounds(p);
            break;
        case NFF_POLYGON:
        case NFF_PATCH: {
            const double(*v)[3] = (const double(*)[3])scene->verts + o->first_vertex;
            size_t n = o->n_vertices;
            box_empty(p->lo, p->hi);
            for (k = 0; k < n; k++) {
                float f[3];
                to_float3(v[k], f);
                box_grow(p->lo, p->hi, f);
            }
            if (n == 3) {
                p->kind = PRIM_TRIANGLE;
                to_float3(v[0], p->a);
                to_float3(v[1], p->b);
                to_float3(v[2], p->c);
            } else {
                /* Newell's normal over the float vertices, in double */
                dvec3 nn = v3(0, 0, 0);
                p->kind = PRIM_POLYGON;
                to_float3(v[0], p->a);
                for (k = 0; k < n; k++) {
                    float fa[3], fb[3];
                    dvec3 a, b;
                    to_float3(v[k], fa);
                    to_float3(v[(k + 1) % n], fb);
                    a = v3f(fa);
                    b = v3f(fb);
                    nn = vadd(nn, v3((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y)));
                }
                vstore(nn, p->b);
            }
            break;
        }
        }
    }
    return prims;
}

double prims_diagonal(const prim *prims, size_t n)
{
    float lo[3], hi[3], ext[3];
    size_t i;
    int k;
    box_empty(lo, hi);
    for (i = 0; i < n; i++) {
        box_grow(lo, hi, prims[i].lo);
        box_grow(lo, hi, prims[i].hi);
    }
    for (k = 0; k < 3; k++) {
        if (!(lo[k] <= hi[k]))
            return 0.0;
    }
    for (k = 0; k < 3; k++)
        ext[k] = hi[k] - lo[k];
    return vlength(v3f(ext));
}

static int plane_t(dvec3 v0, dvec3 n, dvec3 o, dvec3 d, double *t)
{
    double nd = vdot(n, d);
    if (nd == 0.0)
        return 0;
    *t = vdot(n, vsub(v0, o)) / nd;
    return 1;
}

static int newton_t(double t, double f, dvec3 grad, dvec3 d, double *out)
{
    double g = vdot(grad, d);
    if (g == 0.0 || !isfinite(g))
        return 0;
    *out = t - f / g;
    return 1;
}

double prim_refine(const prim *p, dvec3 o, dvec3 d, double t)
{
    double r = t;
    int ok = 0;
    switch (p->kind) {
    case PRIM_TRIANGLE: {
        dvec3 a = v3f(p->a), b = v3f(p->b), c = v3f(p->c);
        ok = plane_t(a, vcross(vsub(b, a), vsub(c, a)), o, d, &r);
        break;
    }
    case PRIM_POLYGON:
        ok = plane_t(v3f(p->a), v3f(p->b), o, d, &r);
        break;
    case PRIM_SPHERE: {
        dvec3 q = vsub(vadd(o, vmul(d, t)), v3f(p->a));
        double rad = (double)p->r0;
        ok = newton_t(t, vdot(q, q) - rad * rad, vmul(q, 2.0), d, &r);
        break;
    }
    case PRIM_CONE: {
        dvec3 b = v3f(p->a);
        dvec3 axis = vsub(v3f(p->b), b);
        double h = vlength(axis);
        dvec3 n = vdiv(axis, h);
        double rb = (double)p->r0;
        double k = ((double)p->r1 - rb) / h;
        dvec3 w = vsub(vadd(o, vmul(d, t)), b);
        double s = vdot(w, n);
        double rr = rb + k * s;
        double f = vdot(w, w) - s * s - rr * rr;
        ok = newton_t(t, f, vmul(vsub(vsub(w, vmul(n, s)), vmul(n, k * rr)), 2.0), d, &r);
        break;
    }
    }
    if (ok && isfinite(r) && fabs(r - t) <= 1e-4 * fabs(t))
        return r;
    return t;
}
