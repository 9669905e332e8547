/*
 * spdtrace.c: a POV-Ray-style Whitted ray tracer of SPD scenes, written in
 * C against librsa, as a renderer author would write one.
 *
 * The program owns everything a renderer owns: its NFF parser
 * (spd/nff.c), its camera (spd/camera.h), its Phong shading, shadows,
 * reflection and refraction (spd/whitted.c), its threads (spd/render.c)
 * and its image (spd/ppm.c). librsa answers every ray query: rsa_shoot
 * for eye, reflection and refraction rays, rsa_occluded for shadow rays.
 * Rendering is bracketed by rsa_tp_begin / rsa_tp_end, so T_R is the
 * testing procedure and everything the program does outside the library
 * in that time (camera, shading, image) is T_app = T_R - T_inside.
 *
 * It follows the SPD testing procedure exactly as `rayshoot trace` does
 * (../shared/spd/README.md sections 2 and 3): the same scene gives the
 * same image and the same counts (N_rays, r_SI, Havran's invariants).
 *
 *     spdtrace SCENE.nff [--accel NAME] [--size N] [--threads T] [-o IMAGE.ppm]
 *     RSA_ACCEL=grid spdtrace balls4.nff         (another accelerator, no relinking)
 *     rayshoot profile -- ./spdtrace balls4.nff  (the profiling driver)
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rsa.h"
#include "spd/camera.h"
#include "spd/cli.h"
#include "spd/nff.h"
#include "spd/ppm.h"
#include "spd/prims.h"
#include "spd/render.h"
#include "spd/whitted.h"

static const char *program = "spdtrace";

/* ------------------------------------------------------------------------
 * librsa as the tracer's shooter
 */

/* What API.md calls an invalid query; the tracer never makes one, so
   meeting one is an error, not a miss. */
static int ray_is_valid(const rsa_ray *r)
{
    int k, nonzero = 0;
    for (k = 0; k < 3; k++) {
        if (!isfinite(r->org[k]) || !isfinite(r->dir[k]))
            return 0;
        nonzero |= r->dir[k] != 0.0f;
    }
    return nonzero && !isnan(r->tmin) && !isnan(r->tmax) && r->tmin <= r->tmax;
}

static rsa_ray to_rsa(const spd_ray *in)
{
    rsa_ray r;
    memcpy(r.org, in->org, sizeof r.org);
    memcpy(r.dir, in->dir, sizeof r.dir);
    r.tmin = in->tmin;
    r.tmax = in->tmax;
    return r;
}

static int rsa_closest(void *ctx, const spd_ray *ray, spd_hit *hit)
{
    rsa_ray r = to_rsa(ray);
    rsa_hit h;
    if (!rsa_shoot((rsa_accel *)ctx, &r, &h))
        return ray_is_valid(&r) ? 0 : -1;
    hit->t = h.t;
    hit->id = h.id;
    memcpy(hit->normal, h.normal, sizeof hit->normal);
    return 1;
}

static int rsa_any(void *ctx, const spd_ray *ray)
{
    rsa_ray r = to_rsa(ray);
    if (rsa_occluded((rsa_accel *)ctx, &r))
        return 1;
    return ray_is_valid(&r) ? 0 : -1;
}

/* ------------------------------------------------------------------------
 * The scene, object i becoming primitive i
 */
static int add_objects(rsa_scene *rs, const nff_scene *s, char *err, size_t err_size)
{
    float *xyz = NULL;
    size_t cap = 0, i, k;
    for (i = 0; i < s->n_objects; i++) {
        const nff_object *o = &s->objects[i];
        rsa_status st = RSA_OK;
        float f[8];
        for (k = 0; k < 8; k++)
            f[k] = (float)o->p[k];
        switch (o->kind) {
        case NFF_SPHERE:
            st = rsa_scene_add_spheres(rs, f, 1, NULL);
            break;
        case NFF_CONE:
            st = rsa_scene_add_cones(rs, f, 1, NULL);
            break;
        case NFF_POLYGON:
        case NFF_PATCH:
            if (o->n_vertices > cap) {
                float *q = realloc(xyz, 3 * o->n_vertices * sizeof *xyz);
                if (!q) {
                    snprintf(err, err_size, "out of memory");
                    free(xyz);
                    return 0;
                }
                xyz = q;
                cap = o->n_vertices;
            }
            for (k = 0; k < 3 * o->n_vertices; k++)
                xyz[k] = (float)s->verts[o->first_vertex + k / 3][k % 3];
            st = rsa_scene_add_polygon(rs, xyz, o->n_vertices, NULL);
            break;
        }
        if (st != RSA_OK) {
            snprintf(err, err_size, "NFF object %lu: %s", (unsigned long)i, rsa_last_error());
            free(xyz);
            return 0;
        }
    }
    free(xyz);
    return 1;
}

/* ------------------------------------------------------------------------
 * The report
 */

/* The library's JSON report, malloc'ed, or NULL. */
static char *report_json(rsa_accel *accel)
{
    size_t cap = 4096, written = 0;
    char *buf = NULL;
    for (;;) {
        char *q = realloc(buf, cap);
        rsa_status st;
        if (!q) {
            free(buf);
            return NULL;
        }
        buf = q;
        st = rsa_report_json(accel, buf, cap, &written);
        if (st == RSA_OK)
            return buf;
        if (st != RSA_ERR_INVALID_ARGUMENT || written <= cap) {
            free(buf);
            return NULL;
        }
        cap = written;
    }
}

/* A number of the library's JSON report by its top-level key, or NaN.
   (Keys are unique strings; a tiny lookup is all this program needs.) */
static double json_number(const char *json, const char *key)
{
    char pattern[64];
    const char *p;
    snprintf(pattern, sizeof pattern, "\"%s\":", key);
    p = json ? strstr(json, pattern) : NULL;
    return p ? strtod(p + strlen(pattern), NULL) : NAN;
}

static const char *stem(const char *path, char *out, size_t size)
{
    const char *base = strrchr(path, '/'), *dot;
    size_t n;
    base = base ? base + 1 : path;
    dot = strrchr(base, '.');
    n = dot && dot != base ? (size_t)(dot - base) : strlen(base);
    if (n >= size)
        n = size - 1;
    memcpy(out, base, n);
    out[n] = '\0';
    return out;
}

static void fmt4(char *out, size_t size, double x)
{
    if (isnan(x))
        snprintf(out, size, "n/a");
    else
        snprintf(out, size, "%.4f", x);
}

static void print_stats(FILE *f, const spd_stats *s)
{
    uint64_t sec = s->reflection_ray + s->refraction_ray;
    uint64_t used_sec = s->used_int_refl_ray + s->used_int_refr_ray;
    fprintf(f, "ray statistics (Havran's invariants)\n");
    fprintf(f, "  %-16s%12llu\n", "PrimaryRay", (unsigned long long)s->primary_ray);
    fprintf(f, "  %-16s%12llu  ScnCoverage %.4f\n", "UsedIntPrimRay", (unsigned long long)s->used_int_prim_ray,
            s->primary_ray ? (double)s->used_int_prim_ray / (double)s->primary_ray : NAN);
    fprintf(f, "  %-16s%12llu\n", "ShadowRay", (unsigned long long)s->shadow_ray);
    fprintf(f, "  %-16s%12llu\n", "UsedIntShadRay", (unsigned long long)s->used_int_shad_ray);
    fprintf(f, "  %-16s%12llu  reflection %llu, refraction %llu\n", "SecondaryRay", (unsigned long long)sec,
            (unsigned long long)s->reflection_ray, (unsigned long long)s->refraction_ray);
    fprintf(f, "  %-16s%12llu  reflection %llu, refraction %llu\n", "UsedIntSecRay", (unsigned long long)used_sec,
            (unsigned long long)s->used_int_refl_ray, (unsigned long long)s->used_int_refr_ray);
    fprintf(f, "  %-16s%12llu\n", "TotalIntRefl", (unsigned long long)s->total_internal_reflections);
    fprintf(f, "  %-16s%12llu\n", "AllRays", (unsigned long long)(s->primary_ray + s->shadow_ray + sec));
    fprintf(f, "  %-16s%12llu\n", "IntersRequired",
            (unsigned long long)(s->used_int_prim_ray + s->used_int_shad_ray + used_sec));
}

/* s as a JSON string. */
static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            fprintf(f, "\\%c", ch);
        else if (ch < 0x20)
            fprintf(f, "\\u%04x", ch);
        else
            fputc(ch, f);
    }
    fputc('"', f);
}

/* The library's report with the run's own keys added, like rayshoot
   trace --json writes it. */
static int write_json(const char *path, const char *lib_json, const char *name, const spd_options *o,
                      const spd_tracer *tr, size_t n_lights, const spd_stats *s, double t_app)
{
    FILE *f;
    size_t len = strlen(lib_json);
    uint64_t sec = s->reflection_ray + s->refraction_ray;
    uint64_t used_sec = s->used_int_refl_ray + s->used_int_refr_ray;
    int ok;
    while (len > 0 && lib_json[len - 1] != '}')
        len--;
    if (len == 0)
        return 0;
    f = fopen(path, "w");
    if (!f)
        return 0;
    fwrite(lib_json, 1, len - 1, f);
    fprintf(f, ",\n  \"scene\": ");
    json_string(f, name);
    fprintf(f, ",\n");
    if (isnan(t_app))
        fprintf(f, "  \"t_app\": null,\n");
    else
        fprintf(f, "  \"t_app\": %.17g,\n", t_app);
    fprintf(f,
            "  \"procedure\": {\"size\": %u, \"eye_rays_per_side\": %u, \"max_depth\": %u, "
            "\"epsilon_relative\": %.17g, \"epsilon\": %.17g, \"threads\": %u, \"lights\": %lu},\n",
            o->size, o->size + 1, o->depth, o->epsilon, tr->eps, o->threads, (unsigned long)n_lights);
    fprintf(f,
            "  \"ray_stats\": {\"PrimaryRay\": %llu, \"UsedIntPrimRay\": %llu, \"ShadowRay\": %llu, "
            "\"UsedIntShadRay\": %llu, \"SecondaryRay\": %llu, \"UsedIntSecRay\": %llu, "
            "\"ReflectionRay\": %llu, \"UsedIntReflRay\": %llu, \"RefractionRay\": %llu, "
            "\"UsedIntRefrRay\": %llu, \"TotalInternalReflections\": %llu, \"AllRays\": %llu, "
            "\"IntersRequired\": %llu}\n}\n",
            (unsigned long long)s->primary_ray, (unsigned long long)s->used_int_prim_ray,
            (unsigned long long)s->shadow_ray, (unsigned long long)s->used_int_shad_ray, (unsigned long long)sec,
            (unsigned long long)used_sec, (unsigned long long)s->reflection_ray,
            (unsigned long long)s->used_int_refl_ray, (unsigned long long)s->refraction_ray,
            (unsigned long long)s->used_int_refr_ray, (unsigned long long)s->total_internal_reflections,
            (unsigned long long)(s->primary_ray + s->shadow_ray + sec),
            (unsigned long long)(s->used_int_prim_ray + s->used_int_shad_ray + used_sec));
    ok = !ferror(f);
    return (fclose(f) == 0) && ok;
}

int main(int argc, char **argv)
{
    spd_options opts;
    nff_scene scene;
    camera cam;
    spd_tracer tracer;
    spd_shooter shooter;
    spd_stats stats;
    rsa_scene *rs;
    rsa_accel *accel = NULL;
    rsa_output out;
    prim *prims;
    unsigned char *rgb = NULL;
    char err[512], name[256], a[32], b[32], c[32], d[32], *json;
    double t_inside, t_app;
    rsa_status st;
    int code = 1;

    code = spd_parse_args(argc, argv, program, "spdtrace: the SPD testing procedure in C, every ray through librsa",
                          &opts);
    if (code)
        return code < 0 ? 0 : code;
    code = 1;
    if (!nff_read(opts.scene, &scene, err, sizeof err)) {
        fprintf(stderr, "%s: %s%s%s\n", program, strncmp(err, opts.scene, strlen(opts.scene)) ? opts.scene : "",
                strncmp(err, opts.scene, strlen(opts.scene)) ? ": " : "", err);
        return 1;
    }
    if (!scene.has_view) {
        fprintf(stderr, "%s: %s: the scene has no view ('v' entity), nothing to trace\n", program, opts.scene);
        nff_free(&scene);
        return 1;
    }
    if (!camera_init(&cam, &scene.view, opts.size, err, sizeof err)) {
        fprintf(stderr, "%s: %s: %s\n", program, opts.scene, err);
        nff_free(&scene);
        return 1;
    }

    rs = rsa_scene_new();
    prims = prims_from_nff(&scene);
    if (!rs || !prims || !add_objects(rs, &scene, err, sizeof err)) {
        fprintf(stderr, "%s: %s: %s\n", program, opts.scene, rs && prims ? err : "out of memory");
        rsa_scene_free(rs);
        free(prims);
        nff_free(&scene);
        return 1;
    }
    st = rsa_build(rs, opts.accel, &accel);
    rsa_scene_free(rs); /* the accel keeps what it needs */
    if (st != RSA_OK) {
        fprintf(stderr, "%s: %s\n", program, rsa_last_error());
        free(prims);
        nff_free(&scene);
        return st == RSA_ERR_UNKNOWN_ACCEL || st == RSA_ERR_INVALID_ARGUMENT ? 2 : 1;
    }

    shooter.closest = rsa_closest;
    shooter.occluded = rsa_any;
    shooter.ctx = accel;
    memset(&stats, 0, sizeof stats);
    if (!spd_tracer_init(&tracer, &scene, prims, shooter, opts.depth, opts.epsilon, err, sizeof err))
        goto fail;

    rsa_tp_begin(accel);
    if (!spd_render(&tracer, &cam, opts.threads, &rgb, &stats, err, sizeof err)) {
        rsa_tp_end(accel);
        goto fail;
    }
    rsa_tp_end(accel);

    memset(&out, 0, sizeof out);
    out.size = sizeof out;
    if (rsa_report(accel, &out) != RSA_OK) {
        snprintf(err, sizeof err, "%s", rsa_last_error());
        goto fail;
    }
    json = report_json(accel);
    t_inside = json_number(json, "t_inside");
    /* T_inside sums the threads' time in the library, T_R is wall time:
       their difference is this program's own time only on one thread */
    t_app = opts.threads == 1 ? out.t_r - t_inside : NAN;

    if (opts.output && !ppm_write(opts.output, opts.size, opts.size, rgb, err, sizeof err)) {
        free(json);
        goto fail;
    }
    if (opts.json && (!json || !write_json(opts.json, json, stem(opts.scene, name, sizeof name), &opts, &tracer,
                                           scene.n_lights, &stats, t_app))) {
        snprintf(err, sizeof err, "cannot write the JSON report '%s'", opts.json);
        free(json);
        goto fail;
    }
    free(json);

    printf("%-12s %s\n", "scene", stem(opts.scene, name, sizeof name));
    printf("%-12s %llu  (%lu s, %lu c, %lu p, %lu pp; %lu lights)\n", "N_OBJ", (unsigned long long)out.n_obj,
           (unsigned long)scene.counts[NFF_SPHERE], (unsigned long)scene.counts[NFF_CONE],
           (unsigned long)scene.counts[NFF_POLYGON], (unsigned long)scene.counts[NFF_PATCH],
           (unsigned long)scene.n_lights);
    printf("%-12s %s\n", "accel", out.accel);
    printf("%-12s %u x %u pixels, %u x %u eye rays, depth %u, offset %.3e, %u threads\n", "procedure", opts.size,
           opts.size, opts.size + 1, opts.size + 1, opts.depth, tracer.eps, opts.threads);
    printf("%-12s N_G %llu  N_E %llu  N_EE %llu  N_ER %llu\n", "Sigma", (unsigned long long)out.n_g,
           (unsigned long long)out.n_e, (unsigned long long)out.n_ee, (unsigned long long)out.n_er);
    fmt4(a, sizeof a, out.r_itm);
    fmt4(b, sizeof b, out.n_ts);
    fmt4(c, sizeof c, out.n_ets);
    fmt4(d, sizeof d, out.n_eets);
    printf("%-12s r_ITM %s  N_TS %s  N_ETS %s  N_EETS %s\n", "Delta", a, b, c, d);
    printf("%-12s %.6f s\n", "T_B", out.t_b);
    printf("%-12s %.6f s\n", "T_R", out.t_r);
    printf("%-12s %.6f s (in the library answering queries, summed over threads)\n", "T_inside", t_inside);
    if (opts.threads == 1)
        printf("%-12s %.6f s (T_R - T_inside: this program's camera, shading and image)\n", "T_app", t_app);
    else
        printf("%-12s n/a with %u threads (T_inside sums them; --threads 1 measures it)\n", "T_app", opts.threads);
    printf("%-12s %llu  (invalid %llu)\n", "N_rays", (unsigned long long)out.n_rays,
           (unsigned long long)out.n_invalid);
    fmt4(a, sizeof a, out.r_si);
    printf("%-12s %s\n", "r_SI", a);
    printf("%-12s succ %llu  fail %llu\n", "tests", (unsigned long long)out.n_it_succ,
           (unsigned long long)out.n_it_fail);
    print_stats(stdout, &stats);
    code = 0;
    goto done;

fail:
    fprintf(stderr, "%s: %s\n", program, err);
    code = 1;
done:
    free(rgb);
    rsa_free(accel);
    free(prims);
    nff_free(&scene);
    return code;
}
