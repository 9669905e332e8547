/*
 * whitted.c: the tracer of whitted.h: which rays are cast, from where,
 * what they count, and the plain Phong colour they bring back.
 */
#include "whitted.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

typedef enum { RAY_EYE, RAY_REFLECTION, RAY_REFRACTION } ray_kind;

int spd_tracer_init(spd_tracer *tr, const nff_scene *scene, const prim *prims, spd_shooter shooter,
                    unsigned max_depth, double eps_rel, char *err, size_t err_size)
{
    double l = scene->n_lights > 0 ? (double)scene->n_lights : 1.0;
    if (!(eps_rel >= 0.0 && isfinite(eps_rel))) {
        snprintf(err, err_size, "epsilon %g is not a finite number >= 0", eps_rel);
        return 0;
    }
    if (max_depth == 0) {
        snprintf(err, err_size, "maximum depth must be at least 1 (the eye ray)");
        return 0;
    }
    tr->scene = scene;
    tr->prims = prims;
    tr->shooter = shooter;
    tr->intensity = sqrt(l) / (2.0 * l);
    tr->eps = eps_rel * prims_diagonal(prims, scene->n_objects);
    tr->max_depth = max_depth;
    return 1;
}

void spd_stats_add(spd_stats *sum, const spd_stats *s)
{
    sum->primary_ray += s->primary_ray;
    sum->used_int_prim_ray += s->used_int_prim_ray;
    sum->shadow_ray += s->shadow_ray;
    sum->used_int_shad_ray += s->used_int_shad_ray;
    sum->reflection_ray += s->reflection_ray;
    sum->used_int_refl_ray += s->used_int_refl_ray;
    sum->refraction_ray += s->refraction_ray;
    sum->used_int_refr_ray += s->used_int_refr_ray;
    sum->total_internal_reflections += s->total_internal_reflections;
}

/* ------------------------------------------------------------------------
 * Optics
 */

/* The mirror direction of unit d about unit n (either orientation). */
static dvec3 reflect(dvec3 d, dvec3 n) { return vnormalize(vsub(d, vmul(n, 2.0 * vdot(d, n)))); }

/* Snell's law through a surface with unit outward normal n, from outside
   (1) into ior against the normal, from ior into 1 along it; 0 at total
   internal reflection. An ior that is not positive counts as 1. */
static int refract(dvec3 d, dvec3 n, double ior, dvec3 *out)
{
    double eta, cos_i, k;
    dvec3 nn;
    if (!(ior > 0.0 && isfinite(ior)))
        ior = 1.0;
    if (vdot(d, n) < 0.0) {
        eta = 1.0 / ior;
        nn = n;
    } else {
        eta = ior;
        nn = vneg(n);
    }
    cos_i = -vdot(d, nn);
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if (k < 0.0)
        return 0;
    *out = vnormalize(vadd(vmul(d, eta), vmul(nn, eta * cos_i - sqrt(k))));
    return 1;
}

/* eps off the surface at p along unit n, on the side dir goes to. */
static dvec3 offset(dvec3 p, dvec3 n, dvec3 dir, double eps)
{
    return vdot(dir, n) >= 0.0 ? vadd(p, vmul(n, eps)) : vsub(p, vmul(n, eps));
}

/* ------------------------------------------------------------------------
 * Shading: the SPD's suggestion, an ambient term on every object and an
 * intensity of sqrt(L) / (2L) for each light and for the ambient.
 */

/* The interpolated vertex normal of a patch at p (barycentric over its
   first three vertices), oriented like `geometric`; `geometric` itself
   for every other object or a degenerate patch. */
static dvec3 shading_normal(const nff_scene *s, const nff_object *o, dvec3 p, dvec3 geometric)
{
    const double(*v)[3], (*nv)[3];
    dvec3 a, e1, e2, ep, n;
    double d11, d12, d22, dp1, dp2, den, bv, bw, bu, len;
    if (o->kind != NFF_PATCH || o->n_vertices < 3)
        return geometric;
    v = (const double(*)[3])s->verts + o->first_vertex;
    nv = (const double(*)[3])s->normals + o->first_vertex;
    a = v3d(v[0]);
    e1 = vsub(v3d(v[1]), a);
    e2 = vsub(v3d(v[2]), a);
    ep = vsub(p, a);
    d11 = vdot(e1, e1);
    d12 = vdot(e1, e2);
    d22 = vdot(e2, e2);
    dp1 = vdot(ep, e1);
    dp2 = vdot(ep, e2);
    den = d11 * d22 - d12 * d12;
    if (isnan(den) || den <= 0.0)
        return geometric;
    bv = (d22 * dp1 - d12 * dp2) / den;
    bw = (d11 * dp2 - d12 * dp1) / den;
    bu = 1.0 - bv - bw;
    n = vadd(vadd(vmul(v3d(nv[0]), bu), vmul(v3d(nv[1]), bv)), vmul(v3d(nv[2]), bw));
    len = vlength(n);
    if (!(len > 0.0 && isfinite(len)))
        return geometric;
    n = vdiv(n, len);
    return vdot(n, geometric) < 0.0 ? vneg(n) : n;
}

/* Diffuse and highlight of one unblocked light: n the shading normal
   towards the viewer, to_light and to_eye unit vectors. */
static dvec3 direct(const nff_material *m, double intensity, dvec3 n, dvec3 to_light, dvec3 to_eye)
{
    double cos = vdot(n, to_light);
    dvec3 c;
    if (cos <= 0.0)
        return v3(0, 0, 0);
    c = vmul(v3d(m->color), m->kd * cos);
    if (m->ks > 0.0) {
        dvec3 r = vsub(vmul(n, 2.0 * cos), to_light);
        double rv = vdot(r, to_eye);
        if (rv > 0.0) {
            double h = m->ks * pow(rv, fmax(m->shine, 0.0));
            c = vadd(c, v3(h, h, h));
        }
    }
    return vmul(c, intensity);
}

/* ------------------------------------------------------------------------
 * The tracer
 */

static spd_ray make_ray(dvec3 o, dvec3 d, float tmax)
{
    spd_ray r;
    vstore(o, r.org);
    vstore(d, r.dir);
    r.tmin = 0.0f;
    r.tmax = tmax;
    return r;
}

static int trace(const spd_tracer *tr, const spd_ray *ray, ray_kind kind, unsigned depth, spd_stats *st,
                 dvec3 *colour, char *err, size_t err_size)
{
    const nff_scene *s = tr->scene;
    const nff_object *obj;
    const nff_material *m;
    spd_hit h;
    dvec3 d, o, dir, p, ng, ns, c;
    double t, len, eps, amax;
    size_t l;
    int hit = tr->shooter.closest(tr->shooter.ctx, ray, &h);

    if (hit < 0) {
        snprintf(err, err_size, "a closest-hit query failed");
        return 0;
    }
    switch (kind) {
    case RAY_EYE:
        st->primary_ray++;
        st->used_int_prim_ray += (uint64_t)hit;
        break;
    case RAY_REFLECTION:
        st->reflection_ray++;
        st->used_int_refl_ray += (uint64_t)hit;
        break;
    case RAY_REFRACTION:
        st->refraction_ray++;
        st->used_int_refr_ray += (uint64_t)hit;
        break;
    }
    if (!hit) {
        *colour = v3d(s->background);
        return 1;
    }
    if (h.id >= s->n_objects) {
        snprintf(err, err_size, "the shooter returned object %lu, beyond the scene's %lu", (unsigned long)h.id,
                 (unsigned long)s->n_objects);
        return 0;
    }
    obj = &s->objects[h.id];
    m = &s->materials[obj->material];
    d = vnormalize(v3f(ray->dir));
    o = v3f(ray->org);
    dir = v3f(ray->dir);
    t = prim_refine(&tr->prims[h.id], o, dir, (double)h.t);
    p = vadd(o, vmul(dir, t));
    ng = v3f(h.normal);
    len = vlength(ng);
    ng = len > 0.0 && isfinite(len) ? vdiv(ng, len) : vneg(d);

    /* shading: the shading normal turned towards the viewer */
    ns = shading_normal(s, obj, p, ng);
    if (vdot(ng, d) > 0.0)
        ns = vneg(ns);
    /* never below one float ulp of the point's largest coordinate, so that
       rounding the start point to float cannot put it back on the surface */
    amax = fmax(fabs(p.x), fmax(fabs(p.y), fabs(p.z)));
    eps = fmax(tr->eps, (double)FLT_EPSILON * amax);
    c = vmul(v3d(m->color), m->kd * tr->intensity);

    for (l = 0; l < s->n_lights; l++) {
        dvec3 light = v3d(s->lights[l]), so, to, ldir;
        double dist;
        spd_ray shadow;
        int blocked;
        /* rule 10 with the outward normal as stored */
        if (vdot(ng, vsub(light, p)) <= 0.0)
            continue;
        so = vadd(p, vmul(ng, eps));
        to = vsub(light, so);
        dist = vlength(to);
        if (isnan(dist) || dist <= 0.0)
            continue; /* a light on the surface itself lights nothing */
        ldir = vdiv(to, dist);
        shadow = make_ray(so, ldir, (float)dist);
        blocked = tr->shooter.occluded(tr->shooter.ctx, &shadow);
        if (blocked < 0) {
            snprintf(err, err_size, "a shadow-ray query failed");
            return 0;
        }
        st->shadow_ray++;
        st->used_int_shad_ray += (uint64_t)blocked;
        if (!blocked)
            c = vadd(c, direct(m, tr->intensity, ns, ldir, vneg(d)));
    }

    if (depth < tr->max_depth && (m->ks > 0.0 || m->t > 0.0)) {
        dvec3 r = reflect(d, ng), sub, tdir;
        spd_ray next = make_ray(offset(p, ng, r, eps), r, INFINITY);
        if (!trace(tr, &next, RAY_REFLECTION, depth + 1, st, &sub, err, err_size))
            return 0;
        c = vadd(c, vmul(sub, m->ks));
        if (m->t > 0.0) {
            if (refract(d, ng, m->ior, &tdir)) {
                next = make_ray(offset(p, ng, tdir, eps), tdir, INFINITY);
                if (!trace(tr, &next, RAY_REFRACTION, depth + 1, st, &sub, err, err_size))
                    return 0;
                c = vadd(c, vmul(sub, m->t));
            } else {
                st->total_internal_reflections++;
            }
        }
    }
    *colour = c;
    return 1;
}

int spd_trace_eye(const spd_tracer *tr, const spd_ray *ray, spd_stats *stats, dvec3 *colour, char *err,
                  size_t err_size)
{
    return trace(tr, ray, RAY_EYE, 1, stats, colour, err, err_size);
}
