/*
 * embree_trace.c: the SPD tracer of spdtrace.c on Debian's Embree 3
 * directly, without librsa, for side-by-side comparison in C: the same
 * parser, camera, shading and ray rules (spd/), another ray shooter.
 *
 * Triangles are Embree's own (NFF triangles, and larger polygons
 * ear-clipped into triangles: the gear faces are concave); spheres and
 * cones are Embree user geometry with this file's intersection tests.
 * Every Embree primitive maps back to its NFF object, so hits carry the
 * object id and the same geometric normal as librsa reports it.
 *
 *     embree_trace SCENE.nff [--size N] [--threads T] [-o IMAGE.ppm] [--json FILE]
 *
 * (--accel is accepted and ignored: the accelerator is Embree's BVH.)
 */
#define _POSIX_C_SOURCE 200809L

#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "spd/camera.h"
#include "spd/cli.h"
#include "spd/nff.h"
#include "spd/ppm.h"
#include "spd/prims.h"
#include "spd/render.h"
#include "spd/whitted.h"

static const char *program = "embree_trace";

typedef struct {
    const prim *prims;
    uint32_t *tri_object;    /* Embree triangle primID -> NFF object */
    uint32_t *sphere_object; /* user primID -> NFF object */
    uint32_t *cone_object;
    float (*normals)[3]; /* per NFF object: the geometric normal of a flat one */
    unsigned tri_geom, sphere_geom, cone_geom;
    RTCScene scene;
} world;

/* ------------------------------------------------------------------------
 * Spheres and cones: two-sided, in double precision, a hit only strictly
 * inside (tnear, tfar) as librsa's queries.
 */
static int sphere_t(const prim *p, const float org[3], const float dir[3], float tmin, float tmax, float *t_out,
                    float n[3])
{
    dvec3 c = v3f(p->a), o = v3f(org), d = v3f(dir), f = vsub(o, c), l;
    double a = vdot(d, d), b = -vdot(f, d), r = (double)p->r0, disc, q, roots[2];
    int k;
    l = vadd(f, vmul(d, b / a));
    disc = r * r - vdot(l, l);
    if (disc < 0.0)
        return 0;
    q = sqrt(disc / a);
    roots[0] = b / a - q;
    roots[1] = b / a + q;
    for (k = 0; k < 2; k++) {
        float t = (float)roots[k];
        if (t > tmin && t < tmax) {
            vstore(vsub(vadd(o, vmul(d, roots[k])), c), n);
            *t_out = t;
            return 1;
        }
    }
    return 0;
}

static int cone_t(const prim *p, const float org[3], const float dir[3], float tmin, float tmax, float *t_out,
                  float n[3])
{
    dvec3 b = v3f(p->a), axis = vsub(v3f(p->b), b), o = v3f(org), d = v3f(dir), f = vsub(o, b);
    double h = vlength(axis), rb = (double)p->r0, k, s0, sd, r0, r1, qa, qb, qc, disc, sq, roots[2];
    dvec3 u = vdiv(axis, h);
    int i;
    k = ((double)p->r1 - rb) / h;
    s0 = vdot(f, u);
    sd = vdot(d, u);
    r0 = rb + k * s0;
    r1 = k * sd;
    /* |w|^2 - s^2 = r(s)^2 with w = f + t d, s = s0 + t sd, r = r0 + r1 t */
    qa = vdot(d, d) - sd * sd - r1 * r1;
    qb = 2.0 * (vdot(f, d) - s0 * sd - r0 * r1);
    qc = vdot(f, f) - s0 * s0 - r0 * r0;
    if (fabs(qa) < 1e-300)
        return 0;
    disc = qb * qb - 4.0 * qa * qc;
    if (disc < 0.0)
        return 0;
    sq = sqrt(disc);
    roots[0] = (-qb - sq) / (2.0 * qa);
    roots[1] = (-qb + sq) / (2.0 * qa);
    if (roots[0] > roots[1]) {
        double x = roots[0];
        roots[0] = roots[1];
        roots[1] = x;
    }
    for (i = 0; i < 2; i++) {
        double t = roots[i], s = s0 + t * sd, r = rb + k * s;
        float tf = (float)t;
        if (tf > tmin && tf < tmax && s >= 0.0 && s <= h && r >= 0.0) {
            dvec3 w = vadd(f, vmul(d, t));
            vstore(vsub(vsub(w, vmul(u, s)), vmul(u, k * r)), n);
            *t_out = tf;
            return 1;
        }
    }
    return 0;
}

static const prim *user_prim(const world *w, unsigned geom, unsigned prim_id)
{
    return &w->prims[geom == w->sphere_geom ? w->sphere_object[prim_id] : w->cone_object[prim_id]];
}

static void user_bounds(const struct RTCBoundsFunctionArguments *args)
{
    const world *w = (const world *)args->geometryUserPtr;
    /* sphere_object and cone_object differ, so the user pointer alone
       cannot say which set: each set has its own world pointer copy */
    const prim *p = &w->prims[w->sphere_object ? w->sphere_object[args->primID] : w->cone_object[args->primID]];
    args->bounds_o->lower_x = p->lo[0];
    args->bounds_o->lower_y = p->lo[1];
    args->bounds_o->lower_z = p->lo[2];
    args->bounds_o->upper_x = p->hi[0];
    args->bounds_o->upper_y = p->hi[1];
    args->bounds_o->upper_z = p->hi[2];
}

static int user_test(const world *w, unsigned geom, unsigned prim_id, const float org[3], const float dir[3],
                     float tmin, float tmax, float *t, float n[3])
{
    const prim *p = user_prim(w, geom, prim_id);
    return p->kind == PRIM_SPHERE ? sphere_t(p, org, dir, tmin, tmax, t, n) : cone_t(p, org, dir, tmin, tmax, t, n);
}

static void user_intersect(const struct RTCIntersectFunctionNArguments *args)
{
    const world *w = (const world *)args->geometryUserPtr;
    /* only rtcIntersect1 is used: N = 1, the SOA layout is the plain one */
    struct RTCRayHit *rh = (struct RTCRayHit *)args->rayhit;
    float org[3], dir[3], t, n[3];
    if (args->N != 1 || !args->valid[0])
        return;
    org[0] = rh->ray.org_x;
    org[1] = rh->ray.org_y;
    org[2] = rh->ray.org_z;
    dir[0] = rh->ray.dir_x;
    dir[1] = rh->ray.dir_y;
    dir[2] = rh->ray.dir_z;
    if (!user_test(w, args->geomID, args->primID, org, dir, rh->ray.tnear, rh->ray.tfar, &t, n))
        return;
    rh->ray.tfar = t;
    rh->hit.Ng_x = n[0];
    rh->hit.Ng_y = n[1];
    rh->hit.Ng_z = n[2];
    rh->hit.u = rh->hit.v = 0.0f;
    rh->hit.primID = args->primID;
    rh->hit.geomID = args->geomID;
    rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

static void user_occluded(const struct RTCOccludedFunctionNArguments *args)
{
    const world *w = (const world *)args->geometryUserPtr;
    struct RTCRay *r = (struct RTCRay *)args->ray;
    float org[3], dir[3], t, n[3];
    if (args->N != 1 || !args->valid[0])
        return;
    org[0] = r->org_x;
    org[1] = r->org_y;
    org[2] = r->org_z;
    dir[0] = r->dir_x;
    dir[1] = r->dir_y;
    dir[2] = r->dir_z;
    if (user_test(w, args->geomID, args->primID, org, dir, r->tnear, r->tfar, &t, n))
        r->tfar = -INFINITY;
}

/* ------------------------------------------------------------------------
 * Polygons to triangles: ear clipping in the plane of the polygon,
 * projected along the dominant axis of its normal.
 */
static double cross2(const double a[2], const double b[2], const double c[2])
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Writes n - 2 triangles (indices into the polygon) to tri; 0 if it could
   not (a polygon too degenerate to clip). */
static int ear_clip(const double (*v)[3], size_t n, const float normal[3], uint32_t *tri)
{
    double (*q)[2] = malloc(n * sizeof *q), area = 0;
    size_t *idx = malloc(n * sizeof *idx), m = n, i, k, out = 0, guard = 0;
    int ax = 0, a0, a1, ok = 1;
    if (!q || !idx) {
        free(q);
        free(idx);
        return 0;
    }
    if (fabsf(normal[1]) > fabsf(normal[ax]))
        ax = 1;
    if (fabsf(normal[2]) > fabsf(normal[ax]))
        ax = 2;
    a0 = (ax + 1) % 3;
    a1 = (ax + 2) % 3;
    for (i = 0; i < n; i++) {
        q[i][0] = v[i][a0];
        q[i][1] = v[i][a1];
        idx[i] = i;
    }
    for (i = 0; i < n; i++)
        area += q[i][0] * q[(i + 1) % n][1] - q[(i + 1) % n][0] * q[i][1];
    while (m > 3 && ok) {
        int found = 0;
        for (i = 0; i < m && !found; i++) {
            size_t ip = idx[(i + m - 1) % m], ic = idx[i], in = idx[(i + 1) % m];
            double c = cross2(q[ip], q[ic], q[in]);
            if ((area > 0 ? c : -c) <= 0)
                continue; /* a reflex corner, or a flat one */
            for (k = 0; k < m; k++) {
                size_t j = idx[k];
                double s0, s1, s2;
                if (j == ip || j == ic || j == in)
                    continue;
                s0 = cross2(q[ip], q[ic], q[j]);
                s1 = cross2(q[ic], q[in], q[j]);
                s2 = cross2(q[in], q[ip], q[j]);
                if (area > 0 ? (s0 >= 0 && s1 >= 0 && s2 >= 0) : (s0 <= 0 && s1 <= 0 && s2 <= 0))
                    break; /* another vertex inside: not an ear */
            }
            if (k < m)
                continue;
            tri[3 * out] = (uint32_t)ip;
            tri[3 * out + 1] = (uint32_t)ic;
            tri[3 * out + 2] = (uint32_t)in;
            out++;
            memmove(idx + i, idx + i + 1, (m - i - 1) * sizeof *idx);
            m--;
            found = 1;
        }
        ok = found && ++guard < 4 * n;
    }
    if (ok) {
        tri[3 * out] = (uint32_t)idx[0];
        tri[3 * out + 1] = (uint32_t)idx[1];
        tri[3 * out + 2] = (uint32_t)idx[2];
    }
    free(q);
    free(idx);
    return ok;
}

/* ------------------------------------------------------------------------
 * The Embree scene
 */
static void on_error(void *user, enum RTCError code, const char *message)
{
    (void)user;
    fprintf(stderr, "%s: Embree error %d: %s\n", program, (int)code, message ? message : "");
}

static unsigned add_user_set(RTCDevice dev, RTCScene scene, world *w, size_t count)
{
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
    unsigned id;
    rtcSetGeometryUserPrimitiveCount(g, (unsigned)count);
    rtcSetGeometryUserData(g, w);
    rtcSetGeometryBoundsFunction(g, user_bounds, NULL);
    rtcSetGeometryIntersectFunction(g, user_intersect);
    rtcSetGeometryOccludedFunction(g, user_occluded);
    rtcCommitGeometry(g);
    id = rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    return id;
}

static int build_world(RTCDevice dev, const nff_scene *s, const prim *prims, world *w, world *spheres, world *cones,
                       char *err, size_t err_size)
{
    size_t n_tris = 0, n_sph = 0, n_cone = 0, i, k, t = 0, vbase = 0;
    float *vb;
    uint32_t *ib, *clip = NULL;
    RTCGeometry g;
    memset(w, 0, sizeof *w);
    w->prims = prims;
    w->normals = calloc(s->n_objects + 1, sizeof *w->normals);
    for (i = 0; i < s->n_objects; i++) {
        const nff_object *o = &s->objects[i];
        if (o->kind == NFF_SPHERE)
            n_sph++;
        else if (o->kind == NFF_CONE)
            n_cone++;
        else
            n_tris += o->n_vertices - 2;
    }
    w->tri_object = malloc((n_tris + 1) * sizeof *w->tri_object);
    w->sphere_object = malloc((n_sph + 1) * sizeof *w->sphere_object);
    w->cone_object = malloc((n_cone + 1) * sizeof *w->cone_object);
    if (!w->normals || !w->tri_object || !w->sphere_object || !w->cone_object) {
        snprintf(err, err_size, "out of memory");
        return 0;
    }
    w->scene = rtcNewScene(dev);
    w->tri_geom = w->sphere_geom = w->cone_geom = RTC_INVALID_GEOMETRY_ID;
    if (n_tris) {
        g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
        vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                     n_tris + 2 * (s->n_verts / 1 + 1));
        ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), n_tris);
        if (!vb || !ib) {
            snprintf(err, err_size, "Embree could not allocate %lu triangles", (unsigned long)n_tris);
            rtcReleaseGeometry(g);
            return 0;
        }
        for (i = 0; i < s->n_objects; i++) {
            const nff_object *o = &s->objects[i];
            const prim *p = &prims[i];
            const double(*v)[3];
            size_t nv = o->n_vertices;
            if (o->kind == NFF_SPHERE || o->kind == NFF_CONE)
                continue;
            v = (const double(*)[3])s->verts + o->first_vertex;
            for (k = 0; k < nv; k++) {
                vb[3 * (vbase + k)] = to_f32(v[k][0]);
                vb[3 * (vbase + k) + 1] = to_f32(v[k][1]);
                vb[3 * (vbase + k) + 2] = to_f32(v[k][2]);
            }
            if (p->kind == PRIM_TRIANGLE) {
                /* librsa's triangle normal: (v1 - v0) x (v2 - v0) in float */
                float e1[3], e2[3];
                for (k = 0; k < 3; k++) {
                    e1[k] = p->b[k] - p->a[k];
                    e2[k] = p->c[k] - p->a[k];
                }
                w->normals[i][0] = e1[1] * e2[2] - e2[1] * e1[2];
                w->normals[i][1] = e1[2] * e2[0] - e2[2] * e1[0];
                w->normals[i][2] = e1[0] * e2[1] - e2[0] * e1[1];
                ib[3 * t] = (uint32_t)vbase;
                ib[3 * t + 1] = (uint32_t)vbase + 1;
                ib[3 * t + 2] = (uint32_t)vbase + 2;
                w->tri_object[t++] = (uint32_t)i;
            } else {
                uint32_t *q = realloc(clip, 3 * (nv - 2) * sizeof *clip);
                if (!q) {
                    snprintf(err, err_size, "out of memory");
                    free(clip);
                    rtcReleaseGeometry(g);
                    return 0;
                }
                clip = q;
                memcpy(w->normals[i], p->b, sizeof p->b);
                if (!ear_clip(v, nv, p->b, clip)) {
                    snprintf(err, err_size, "NFF object %lu: the polygon cannot be cut into triangles",
                             (unsigned long)i);
                    free(clip);
                    rtcReleaseGeometry(g);
                    return 0;
                }
                for (k = 0; k < nv - 2; k++) {
                    ib[3 * t] = (uint32_t)vbase + clip[3 * k];
                    ib[3 * t + 1] = (uint32_t)vbase + clip[3 * k + 1];
                    ib[3 * t + 2] = (uint32_t)vbase + clip[3 * k + 2];
                    w->tri_object[t++] = (uint32_t)i;
                }
            }
            vbase += nv;
        }
        free(clip);
        rtcCommitGeometry(g);
        w->tri_geom = rtcAttachGeometry(w->scene, g);
        rtcReleaseGeometry(g);
    }
    n_sph = n_cone = 0;
    for (i = 0; i < s->n_objects; i++) {
        if (s->objects[i].kind == NFF_SPHERE)
            w->sphere_object[n_sph++] = (uint32_t)i;
        else if (s->objects[i].kind == NFF_CONE)
            w->cone_object[n_cone++] = (uint32_t)i;
    }
    /* one world copy per user set, so that the bounds callback knows it */
    *spheres = *w;
    spheres->cone_object = NULL;
    *cones = *w;
    cones->sphere_object = NULL;
    if (n_sph)
        w->sphere_geom = add_user_set(dev, w->scene, spheres, n_sph);
    if (n_cone)
        w->cone_geom = add_user_set(dev, w->scene, cones, n_cone);
    spheres->sphere_geom = cones->sphere_geom = w->sphere_geom;
    spheres->cone_geom = cones->cone_geom = w->cone_geom;
    rtcCommitScene(w->scene);
    return 1;
}

/* ------------------------------------------------------------------------
 * Embree as the tracer's shooter
 */
static int embree_closest(void *ctx, const spd_ray *ray, spd_hit *hit)
{
    const world *w = (const world *)ctx;
    struct RTCIntersectContext ic;
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = ray->org[0];
    rh.ray.org_y = ray->org[1];
    rh.ray.org_z = ray->org[2];
    rh.ray.dir_x = ray->dir[0];
    rh.ray.dir_y = ray->dir[1];
    rh.ray.dir_z = ray->dir[2];
    rh.ray.tnear = ray->tmin;
    rh.ray.tfar = ray->tmax;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcInitIntersectContext(&ic);
    rtcIntersect1(w->scene, &ic, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return 0;
    hit->t = rh.ray.tfar;
    if (rh.hit.geomID == w->tri_geom) {
        hit->id = w->tri_object[rh.hit.primID];
        memcpy(hit->normal, w->normals[hit->id], sizeof hit->normal);
    } else {
        hit->id = rh.hit.geomID == w->sphere_geom ? w->sphere_object[rh.hit.primID] : w->cone_object[rh.hit.primID];
        hit->normal[0] = rh.hit.Ng_x;
        hit->normal[1] = rh.hit.Ng_y;
        hit->normal[2] = rh.hit.Ng_z;
    }
    return 1;
}

static int embree_any(void *ctx, const spd_ray *ray)
{
    const world *w = (const world *)ctx;
    struct RTCIntersectContext ic;
    struct RTCRay r;
    memset(&r, 0, sizeof r);
    r.org_x = ray->org[0];
    r.org_y = ray->org[1];
    r.org_z = ray->org[2];
    r.dir_x = ray->dir[0];
    r.dir_y = ray->dir[1];
    r.dir_z = ray->dir[2];
    r.tnear = ray->tmin;
    r.tfar = ray->tmax;
    r.mask = 0xFFFFFFFFu;
    rtcInitIntersectContext(&ic);
    rtcOccluded1(w->scene, &ic, &r);
    return r.tfar == -INFINITY;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    spd_options opts;
    nff_scene scene;
    camera cam;
    spd_tracer tracer;
    spd_shooter shooter;
    spd_stats st;
    world w, w_spheres, w_cones;
    RTCDevice dev;
    prim *prims;
    unsigned char *rgb = NULL;
    char err[512];
    double t0, t_b, t_r;
    int code;

    code = spd_parse_args(argc, argv, program, "embree_trace: the SPD testing procedure in C on Embree 3", &opts);
    if (code)
        return code < 0 ? 0 : code;
    if (!nff_read(opts.scene, &scene, err, sizeof err)) {
        fprintf(stderr, "%s: %s%s%s\n", program, strncmp(err, opts.scene, strlen(opts.scene)) ? opts.scene : "",
                strncmp(err, opts.scene, strlen(opts.scene)) ? ": " : "", err);
        return 1;
    }
    if (!scene.has_view || !camera_init(&cam, &scene.view, opts.size, err, sizeof err)) {
        fprintf(stderr, "%s: %s: %s\n", program, opts.scene,
                scene.has_view ? err : "the scene has no view ('v' entity), nothing to trace");
        nff_free(&scene);
        return 1;
    }
    prims = prims_from_nff(&scene);
    dev = rtcNewDevice(NULL);
    if (!prims || !dev) {
        fprintf(stderr, "%s: %s\n", program, prims ? "Embree: no device" : "out of memory");
        free(prims);
        nff_free(&scene);
        return 1;
    }
    rtcSetDeviceErrorFunction(dev, on_error, NULL);
    t0 = now();
    code = build_world(dev, &scene, prims, &w, &w_spheres, &w_cones, err, sizeof err);
    t_b = now() - t0;
    memset(&st, 0, sizeof st);
    if (code) {
        shooter.closest = embree_closest;
        shooter.occluded = embree_any;
        shooter.ctx = &w;
        code = spd_tracer_init(&tracer, &scene, prims, shooter, opts.depth, opts.epsilon, err, sizeof err);
    }
    if (code) {
        t0 = now();
        code = spd_render(&tracer, &cam, opts.threads, &rgb, &st, err, sizeof err);
        t_r = now() - t0;
    }
    if (code && opts.output)
        code = ppm_write(opts.output, opts.size, opts.size, rgb, err, sizeof err);
    if (code) {
        uint64_t sec = st.reflection_ray + st.refraction_ray;
        uint64_t all = st.primary_ray + st.shadow_ray + sec;
        if (opts.json) {
            FILE *f = fopen(opts.json, "w");
            if (!f || fprintf(f,
                              "{\"accel\": \"embree3\", \"t_b\": %.9g, \"t_r\": %.9g, \"n_rays\": %llu,\n"
                              " \"ray_stats\": {\"PrimaryRay\": %llu, \"UsedIntPrimRay\": %llu, \"ShadowRay\": %llu, "
                              "\"UsedIntShadRay\": %llu, \"ReflectionRay\": %llu, \"UsedIntReflRay\": %llu, "
                              "\"RefractionRay\": %llu, \"UsedIntRefrRay\": %llu, \"TotalInternalReflections\": %llu}}\n",
                              t_b, t_r, (unsigned long long)all, (unsigned long long)st.primary_ray,
                              (unsigned long long)st.used_int_prim_ray, (unsigned long long)st.shadow_ray,
                              (unsigned long long)st.used_int_shad_ray, (unsigned long long)st.reflection_ray,
                              (unsigned long long)st.used_int_refl_ray, (unsigned long long)st.refraction_ray,
                              (unsigned long long)st.used_int_refr_ray,
                              (unsigned long long)st.total_internal_reflections) < 0) {
                snprintf(err, sizeof err, "cannot write the JSON report '%s'", opts.json);
                code = 0;
            }
            if (f && fclose(f) != 0 && code) {
                snprintf(err, sizeof err, "cannot write the JSON report '%s'", opts.json);
                code = 0;
            }
        }
        if (code) {
            printf("%-16s %s\n", "scene", opts.scene);
            printf("%-16s Embree %d.%d.%d, triangles native, spheres and cones as user geometry\n", "accel",
                   RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH);
            printf("%-16s %u x %u pixels, depth %u, offset %.3e, %u threads\n", "procedure", opts.size, opts.size,
                   opts.depth, tracer.eps, opts.threads);
            printf("%-16s %.6f s\n%-16s %.6f s\n", "T_B", t_b, "T_R", t_r);
            printf("%-16s %llu\n", "AllRays", (unsigned long long)all);
            printf("%-16s %llu\n%-16s %llu\n%-16s %llu\n%-16s %llu\n", "PrimaryRay",
                   (unsigned long long)st.primary_ray, "UsedIntPrimRay", (unsigned long long)st.used_int_prim_ray,
                   "ShadowRay", (unsigned long long)st.shadow_ray, "UsedIntShadRay",
                   (unsigned long long)st.used_int_shad_ray);
            printf("%-16s %llu (reflection %llu, refraction %llu)\n", "SecondaryRay", (unsigned long long)sec,
                   (unsigned long long)st.reflection_ray, (unsigned long long)st.refraction_ray);
        }
    }
    if (!code)
        fprintf(stderr, "%s: %s\n", program, err);
    free(rgb);
    if (w.scene)
        rtcReleaseScene(w.scene);
    rtcReleaseDevice(dev);
    free(w.tri_object);
    free(w.sphere_object);
    free(w.cone_object);
    free(w.normals);
    free(prims);
    nff_free(&scene);
    return code ? 0 : 1;
}
