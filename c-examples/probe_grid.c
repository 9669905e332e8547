/*
 * probe_grid.c: an application with its own accelerator, measured through
 * librsa's probes (API.md, "An application's own RSA: probes").
 *
 * A small ray tracer of NFF scenes (spheres and polygons; cones are
 * skipped) with its own uniform grid (3D-DDA, Amanatides & Woo), eye rays
 * and shadow rays, and a reflection bounce. It does not use librsa to
 * shoot rays: it only reports to a probe what its own grid does. Run it
 * under `rayshoot profile -- probe_grid SCENE.nff` and the profiling
 * driver measures it as it measures a built-in RSA: a record run, then
 * the timed runs (T_R, T_R(K), T_R_MIN, T_R_MIN(K)), all chosen by the
 * environment, the program unchanged.
 *
 *     probe_grid SCENE.nff [SIZE] [-o IMAGE.ppm]
 *
 * In the terms of the computation model: the grid is one generic node,
 * every cell an elementary node (an empty one holds no object); a query
 * visits the grid node, then each cell the ray crosses until it finds the
 * closest hit inside the cell; every object test is an intersection test.
 * In replay mode the query tests only the object the trace names.
 */

#define _POSIX_C_SOURCE 200112L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rsa.h"

/* ------------------------------------------------------------------------
 * The scene
 */
typedef struct {
    float v[3];
} vec3;

static vec3 v3(float x, float y, float z)
{
    vec3 r;
    r.v[0] = x;
    r.v[1] = y;
    r.v[2] = z;
    return r;
}
static vec3 add(vec3 a, vec3 b) { return v3(a.v[0] + b.v[0], a.v[1] + b.v[1], a.v[2] + b.v[2]); }
static vec3 sub(vec3 a, vec3 b) { return v3(a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2]); }
static vec3 mul(vec3 a, float s) { return v3(a.v[0] * s, a.v[1] * s, a.v[2] * s); }
static float dot(vec3 a, vec3 b) { return a.v[0] * b.v[0] + a.v[1] * b.v[1] + a.v[2] * b.v[2]; }
static vec3 cross(vec3 a, vec3 b)
{
    return v3(a.v[1] * b.v[2] - a.v[2] * b.v[1], a.v[2] * b.v[0] - a.v[0] * b.v[2],
              a.v[0] * b.v[1] - a.v[1] * b.v[0]);
}
static vec3 normalize(vec3 a)
{
    float l = sqrtf(dot(a, a));
    return l > 0 ? mul(a, 1.0f / l) : a;
}

enum { SPHERE, TRIANGLE };

typedef struct {
    int kind;
    int material;
    vec3 a, b, c; /* sphere: centre a, radius b.v[0]; triangle: a b c */
} object;

typedef struct {
    float colour[3];
    float kd, ks;
} material;

typedef struct {
    object *obj;
    size_t n, cap;
    material *mat;
    size_t nmat, capmat;
    vec3 lights[16];
    int nlights;
    vec3 from, at, up;
    float angle;
    float background[3];
    int skipped_cones;
} scene;

static void push(scene *s, object o)
{
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 1024;
        s->obj = realloc(s->obj, s->cap * sizeof *s->obj);
        if (!s->obj) {
            fprintf(stderr, "probe_grid: out of memory\n");
            exit(1);
        }
    }
    s->obj[s->n++] = o;
}

/* Reads the entities this example knows; returns 0 on success. */
static int load_nff(const char *path, scene *s)
{
    char line[1024];
    FILE *f = fopen(path, "r");
    memset(s, 0, sizeof *s);
    s->up = v3(0, 0, 1);
    s->angle = 45;
    if (!f) {
        perror(path);
        return 1;
    }
    while (fgets(line, sizeof line, f)) {
        float x, y, z, r, g, b, kd, ks, shine, t, ior;
        int n, i;
        if (sscanf(line, "from %f %f %f", &x, &y, &z) == 3)
            s->from = v3(x, y, z);
        else if (sscanf(line, "at %f %f %f", &x, &y, &z) == 3)
            s->at = v3(x, y, z);
        else if (sscanf(line, "up %f %f %f", &x, &y, &z) == 3)
            s->up = v3(x, y, z);
        else if (sscanf(line, "angle %f", &x) == 1)
            s->angle = x;
        else if (sscanf(line, "b %f %f %f", &r, &g, &b) == 3) {
            s->background[0] = r;
            s->background[1] = g;
            s->background[2] = b;
        } else if (line[0] == 'l' && sscanf(line + 1, "%f %f %f", &x, &y, &z) == 3) {
            if (s->nlights < 16)
                s->lights[s->nlights++] = v3(x, y, z);
        } else if (sscanf(line, "f %f %f %f %f %f %f %f %f", &r, &g, &b, &kd, &ks, &shine, &t,
                          &ior) == 8) {
            material m;
            m.colour[0] = r;
            m.colour[1] = g;
            m.colour[2] = b;
            m.kd = kd;
            m.ks = ks;
            if (s->nmat == s->capmat) {
                s->capmat = s->capmat ? 2 * s->capmat : 16;
                s->mat = realloc(s->mat, s->capmat * sizeof *s->mat);
                if (!s->mat)
                    return 1;
            }
            s->mat[s->nmat++] = m;
        } else if (sscanf(line, "s %f %f %f %f", &x, &y, &z, &r) == 4) {
            object o;
            o.kind = SPHERE;
            o.material = (int)s->nmat - 1;
            o.a = v3(x, y, z);
            o.b = v3(r, 0, 0);
            o.c = v3(0, 0, 0);
            push(s, o);
        } else if (sscanf(line, "pp %d", &n) == 1 || sscanf(line, "p %d", &n) == 1) {
            vec3 *v = malloc((size_t)(n > 0 ? n : 1) * sizeof *v);
            if (!v)
                return 1;
            for (i = 0; i < n; i++) {
                if (!fgets(line, sizeof line, f) || sscanf(line, "%f %f %f", &x, &y, &z) != 3) {
                    fprintf(stderr, "%s: a polygon ends early\n", path);
                    free(v);
                    fclose(f);
                    return 1;
                }
                v[i] = v3(x, y, z);
            }
            /* a fan: right for the convex polygons of the SPD's meshes */
            for (i = 1; i + 1 < n; i++) {
                object o;
                vec3 nrm = cross(sub(v[i], v[0]), sub(v[i + 1], v[0]));
                if (dot(nrm, nrm) == 0)
                    continue;
                o.kind = TRIANGLE;
                o.material = (int)s->nmat - 1;
                o.a = v[0];
                o.b = v[i];
                o.c = v[i + 1];
                push(s, o);
            }
            free(v);
        } else if (line[0] == 'c' && (line[1] == ' ' || line[1] == '\n')) {
            /* a cone: two more lines, skipped */
            if (!fgets(line, sizeof line, f) || !fgets(line, sizeof line, f))
                break;
            s->skipped_cones++;
        }
    }
    fclose(f);
    if (s->nmat == 0) {
        material m = {{1, 1, 1}, 0.8f, 0};
        s->mat = malloc(sizeof m);
        s->mat[0] = m;
        s->nmat = 1;
    }
    for (size_t i = 0; i < s->n; i++)
        if (s->obj[i].material < 0)
            s->obj[i].material = 0;
    return 0;
}

/* ------------------------------------------------------------------------
 * Intersection tests: on a hit inside (tmin, tmax) set *t and return 1.
 */
static int intersect(const object *o, const rsa_ray *r, float *t)
{
    vec3 org = v3(r->org[0], r->org[1], r->org[2]);
    vec3 dir = v3(r->dir[0], r->dir[1], r->dir[2]);
    if (o->kind == SPHERE) {
        vec3 oc = sub(org, o->a);
        float a = dot(dir, dir), b = dot(oc, dir), c = dot(oc, oc) - o->b.v[0] * o->b.v[0];
        float disc = b * b - a * c, s, t0, t1;
        if (disc < 0)
            return 0;
        s = sqrtf(disc);
        t0 = (-b - s) / a;
        t1 = (-b + s) / a;
        if (t0 > r->tmin && t0 < r->tmax) {
            *t = t0;
            return 1;
        }
        if (t1 > r->tmin && t1 < r->tmax) {
            *t = t1;
            return 1;
        }
        return 0;
    } else { /* Moeller-Trumbore */
        vec3 e1 = sub(o->b, o->a), e2 = sub(o->c, o->a);
        vec3 p = cross(dir, e2);
        float det = dot(e1, p), inv, u, v, tt;
        vec3 s, q;
        if (fabsf(det) < 1e-20f)
            return 0;
        inv = 1.0f / det;
        s = sub(org, o->a);
        u = dot(s, p) * inv;
        if (u < 0 || u > 1)
            return 0;
        q = cross(s, e1);
        v = dot(dir, q) * inv;
        if (v < 0 || u + v > 1)
            return 0;
        tt = dot(e2, q) * inv;
        if (tt > r->tmin && tt < r->tmax) {
            *t = tt;
            return 1;
        }
        return 0;
    }
}

/* Every test goes through this pointer, so that the K repetitions the
 * probe asks for cannot be merged by the compiler. */
static int (*volatile test_fn)(const object *, const rsa_ray *, float *) = intersect;

static void bounds(const object *o, vec3 *lo, vec3 *hi)
{
    int a;
    for (a = 0; a < 3; a++) {
        if (o->kind == SPHERE) {
            lo->v[a] = o->a.v[a] - o->b.v[0];
            hi->v[a] = o->a.v[a] + o->b.v[0];
        } else {
            lo->v[a] = fminf(o->a.v[a], fminf(o->b.v[a], o->c.v[a]));
            hi->v[a] = fmaxf(o->a.v[a], fmaxf(o->b.v[a], o->c.v[a]));
        }
    }
}

/* ------------------------------------------------------------------------
 * The application's own RSA: a uniform grid of about one cell per object.
 */
typedef struct {
    vec3 lo, hi, cell;
    int res[3];
    size_t *start; /* cell i holds refs[start[i] .. start[i+1]) */
    uint32_t *refs;
    const scene *s;
} grid;

static int cell_of(const grid *g, float x, int a)
{
    int c = (int)((x - g->lo.v[a]) / g->cell.v[a]);
    return c < 0 ? 0 : c >= g->res[a] ? g->res[a] - 1 : c;
}

static void grid_build(grid *g, const scene *s)
{
    size_t i, ncells, nrefs = 0;
    int a, x, y, z;
    vec3 ext;
    double cells_per_unit;
    memset(g, 0, sizeof *g);
    g->s = s;
    g->lo = v3(INFINITY, INFINITY, INFINITY);
    g->hi = v3(-INFINITY, -INFINITY, -INFINITY);
    for (i = 0; i < s->n; i++) {
        vec3 lo, hi;
        bounds(&s->obj[i], &lo, &hi);
        for (a = 0; a < 3; a++) {
            g->lo.v[a] = fminf(g->lo.v[a], lo.v[a]);
            g->hi.v[a] = fmaxf(g->hi.v[a], hi.v[a]);
        }
    }
    for (a = 0; a < 3; a++) { /* a little margin, and no flat box */
        float m = 1e-4f * (g->hi.v[a] - g->lo.v[a]) + 1e-6f;
        g->lo.v[a] -= m;
        g->hi.v[a] += m;
    }
    ext = sub(g->hi, g->lo);
    cells_per_unit = cbrt((double)(s->n ? s->n : 1) / (ext.v[0] * ext.v[1] * ext.v[2]));
    for (a = 0; a < 3; a++) {
        int r = (int)ceil(ext.v[a] * cells_per_unit);
        g->res[a] = r < 1 ? 1 : r > 256 ? 256 : r;
        g->cell.v[a] = ext.v[a] / g->res[a];
    }
    ncells = (size_t)g->res[0] * g->res[1] * g->res[2];
    g->start = calloc(ncells + 1, sizeof *g->start);
    /* two passes: count, then fill */
    for (int pass = 0; pass < 2; pass++) {
        size_t *fill = NULL;
        if (pass == 1) {
            for (i = 0; i < ncells; i++)
                g->start[i + 1] += g->start[i];
            nrefs = g->start[ncells];
            g->refs = malloc((nrefs ? nrefs : 1) * sizeof *g->refs);
            fill = calloc(ncells, sizeof *fill);
        }
        for (i = 0; i < s->n; i++) {
            vec3 lo, hi;
            int c0[3], c1[3];
            bounds(&s->obj[i], &lo, &hi);
            for (a = 0; a < 3; a++) {
                c0[a] = cell_of(g, lo.v[a], a);
                c1[a] = cell_of(g, hi.v[a], a);
            }
            for (z = c0[2]; z <= c1[2]; z++)
                for (y = c0[1]; y <= c1[1]; y++)
                    for (x = c0[0]; x <= c1[0]; x++) {
                        size_t c = ((size_t)z * g->res[1] + y) * g->res[0] + x;
                        if (pass == 0)
                            g->start[c + 1]++;
                        else
                            g->refs[g->start[c] + fill[c]++] = (uint32_t)i;
                    }
        }
        free(fill);
    }
}

/* The probe, the grid and K, for every query. */
typedef struct {
    rsa_probe *probe;
    const grid *g;
    uint32_t k;
    int replaying;
    int counting; /* off in the timed runs: no step or test to report */
} shooter;

/* One test of object id, performed K times, reported once. */
static int test(const shooter *sh, uint32_t id, const rsa_ray *r, float *t)
{
    uint32_t k;
    int hit = test_fn(&sh->g->s->obj[id], r, t);
    for (k = 1; k < sh->k; k++) {
        float t2;
        (void)test_fn(&sh->g->s->obj[id], r, &t2);
    }
    if (sh->counting)
        rsa_probe_test(sh->probe, hit != 0);
    return hit;
}

/* A query: closest hit (any = 0) or any hit (any = 1). Returns the id of
 * the object (RSA_NO_HIT for none) and its distance in *t. */
static uint32_t shoot(const shooter *sh, const rsa_ray *ray, int any, float *t)
{
    const grid *g = sh->g;
    uint32_t best = RSA_NO_HIT;
    float tbest = ray->tmax, tenter = ray->tmin, texit = ray->tmax;
    int a, c[3], step[3];
    float tnext[3], tdelta[3];
    if (any)
        rsa_probe_begin_any(sh->probe, ray);
    else
        rsa_probe_begin(sh->probe, ray);
    if (sh->replaying) { /* the ideal RSA: one test of the recorded object */
        uint32_t id = rsa_probe_replay_next(sh->probe);
        float tt;
        if (id != RSA_NO_HIT && test(sh, id, ray, &tt)) {
            best = id;
            tbest = tt;
        }
        rsa_probe_answer_at(sh->probe, best, tbest);
        *t = tbest;
        return best;
    }
    if (sh->counting)
        rsa_probe_step(sh->probe, RSA_NODE_GENERIC);
    /* clip to the grid's box */
    for (a = 0; a < 3; a++) {
        float inv = 1.0f / ray->dir[a];
        float t0 = (g->lo.v[a] - ray->org[a]) * inv, t1 = (g->hi.v[a] - ray->org[a]) * inv;
        if (t0 > t1) {
            float s = t0;
            t0 = t1;
            t1 = s;
        }
        if (t0 > tenter)
            tenter = t0;
        if (t1 < texit)
            texit = t1;
    }
    if (tenter <= texit) {
        for (a = 0; a < 3; a++) {
            float p = ray->org[a] + ray->dir[a] * tenter;
            c[a] = cell_of(g, p, a);
            if (ray->dir[a] > 0) {
                step[a] = 1;
                tdelta[a] = g->cell.v[a] / ray->dir[a];
                tnext[a] = (g->lo.v[a] + (c[a] + 1) * g->cell.v[a] - ray->org[a]) / ray->dir[a];
            } else if (ray->dir[a] < 0) {
                step[a] = -1;
                tdelta[a] = -g->cell.v[a] / ray->dir[a];
                tnext[a] = (g->lo.v[a] + c[a] * g->cell.v[a] - ray->org[a]) / ray->dir[a];
            } else {
                step[a] = 0;
                tdelta[a] = INFINITY;
                tnext[a] = INFINITY;
            }
        }
        for (;;) {
            size_t cell = ((size_t)c[2] * g->res[1] + c[1]) * g->res[0] + c[0];
            size_t i, b = g->start[cell], e = g->start[cell + 1];
            int m = tnext[0] < tnext[1] ? (tnext[0] < tnext[2] ? 0 : 2) : (tnext[1] < tnext[2] ? 1 : 2);
            float cell_exit = tnext[m] < texit ? tnext[m] : texit;
            if (sh->counting)
                rsa_probe_step(sh->probe, b == e ? RSA_NODE_EMPTY : RSA_NODE_ELEMENTARY);
            for (i = b; i < e; i++) {
                rsa_ray r = *ray;
                float tt;
                r.tmax = tbest;
                if (test(sh, g->refs[i], &r, &tt)) {
                    tbest = tt;
                    best = g->refs[i];
                    if (any)
                        goto done;
                }
            }
            if (best != RSA_NO_HIT && tbest <= cell_exit)
                break;
            if (tnext[m] > texit)
                break;
            c[m] += step[m];
            if (c[m] < 0 || c[m] >= g->res[m])
                break;
            tnext[m] += tdelta[m];
        }
    }
done:
    rsa_probe_answer_at(sh->probe, best, tbest);
    *t = tbest;
    return best;
}

/* ------------------------------------------------------------------------
 * The testing procedure: eye rays, a shadow ray per light, a reflection.
 */
static vec3 normal_at(const object *o, vec3 p)
{
    if (o->kind == SPHERE)
        return normalize(sub(p, o->a));
    return normalize(cross(sub(o->b, o->a), sub(o->c, o->a)));
}

static vec3 trace(const shooter *sh, vec3 org, vec3 dir, int depth, float eps)
{
    const scene *s = sh->g->s;
    rsa_ray r = {{org.v[0], org.v[1], org.v[2]}, 0.0f, {dir.v[0], dir.v[1], dir.v[2]}, INFINITY};
    float t;
    uint32_t id = shoot(sh, &r, 0, &t);
    vec3 col = v3(s->background[0], s->background[1], s->background[2]);
    if (id != RSA_NO_HIT) {
        const object *o = &s->obj[id];
        const material *m = &s->mat[o->material];
        vec3 p = add(org, mul(dir, t)), n = normal_at(o, p);
        int l;
        if (dot(n, dir) > 0)
            n = mul(n, -1);
        col = mul(v3(m->colour[0], m->colour[1], m->colour[2]), 0.1f);
        for (l = 0; l < s->nlights; l++) {
            vec3 to = sub(s->lights[l], p);
            float dist = sqrtf(dot(to, to)), cosine;
            vec3 ld = mul(to, 1.0f / dist);
            vec3 o2 = add(p, mul(n, eps));
            rsa_ray sr = {{o2.v[0], o2.v[1], o2.v[2]}, 0.0f, {ld.v[0], ld.v[1], ld.v[2]}, dist};
            float ts;
            cosine = dot(n, ld);
            if (cosine <= 0)
                continue;
            if (shoot(sh, &sr, 1, &ts) == RSA_NO_HIT)
                col = add(col, mul(v3(m->colour[0], m->colour[1], m->colour[2]),
                                   m->kd * cosine / (float)s->nlights));
        }
        if (m->ks > 0 && depth < 3) {
            vec3 refl = sub(dir, mul(n, 2 * dot(dir, n)));
            col = add(col, mul(trace(sh, add(p, mul(n, eps)), normalize(refl), depth + 1, eps),
                               m->ks));
        }
    }
    return col;
}

static double seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
    scene s;
    grid g;
    shooter sh;
    int size = 128, x, y, i;
    const char *path = NULL, *image = NULL;
    unsigned char *rgb;
    unsigned long sum = 0;
    size_t ncells, nempty = 0;
    double t0;
    vec3 w, u, v;
    float half, eps;
    rsa_output out;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-o") == 0 && i + 1 < argc)
            image = argv[++i];
        else if (!path)
            path = argv[i];
        else
            size = atoi(argv[i]);
    }
    if (!path || size < 1 || size > 8192) {
        fprintf(stderr, "usage: probe_grid SCENE.nff [SIZE] [-o IMAGE.ppm]\n");
        return 2;
    }
    if (load_nff(path, &s))
        return 1;

    /* The probe first: in replay mode it reads the trace now, before
     * anything is timed. */
    sh.probe = rsa_probe_new("probe_grid");
    if (!sh.probe) {
        fprintf(stderr, "probe_grid: %s\n", rsa_last_error());
        return 1;
    }
    t0 = seconds();
    grid_build(&g, &s);
    ncells = (size_t)g.res[0] * g.res[1] * g.res[2];
    for (i = 0; (size_t)i < ncells; i++)
        nempty += g.start[i] == g.start[i + 1];
    rsa_probe_build_time(sh.probe, seconds() - t0);
    rsa_probe_sigma(sh.probe, 1, ncells, nempty, g.start[ncells]);
    rsa_probe_objects(sh.probe, s.n);
    sh.g = &g;
    sh.k = rsa_probe_k(sh.probe);
    sh.replaying = rsa_probe_replaying(sh.probe);
    sh.counting = rsa_probe_counting(sh.probe);

    /* the camera of the NFF view */
    w = normalize(sub(s.at, s.from));
    u = normalize(cross(w, s.up));
    v = cross(u, w);
    half = tanf(s.angle * 0.5f * 3.14159265f / 180.0f);
    eps = 1e-4f * sqrtf(dot(sub(g.hi, g.lo), sub(g.hi, g.lo)));
    rgb = malloc((size_t)size * size * 3);

    rsa_probe_tp_begin(sh.probe);
    for (y = 0; y < size; y++)
        for (x = 0; x < size; x++) {
            float px = (2 * (x + 0.5f) / size - 1) * half, py = (1 - 2 * (y + 0.5f) / size) * half;
            vec3 dir = normalize(add(w, add(mul(u, px), mul(v, py))));
            vec3 c = trace(&sh, s.from, dir, 1, eps);
            for (i = 0; i < 3; i++) {
                float f = c.v[i] < 0 ? 0 : c.v[i] > 1 ? 1 : c.v[i];
                rgb[((size_t)y * size + x) * 3 + i] = (unsigned char)(f * 255 + 0.5f);
                sum = sum * 31 + rgb[((size_t)y * size + x) * 3 + i];
            }
        }
    rsa_probe_tp_end(sh.probe);

    out.size = sizeof out;
    if (rsa_probe_report(sh.probe, &out) != RSA_OK) {
        fprintf(stderr, "probe_grid: %s\n", rsa_last_error());
        return 1;
    }
    printf("probe_grid: %s, %zu objects (%d cones skipped), grid %d x %d x %d, image %d x %d, "
           "checksum %lu\n",
           path, s.n, s.skipped_cones, g.res[0], g.res[1], g.res[2], size, size, sum);
    printf("mode %u, k %u: N_G %llu N_E %llu N_EE %llu N_ER %llu | r_ITM %.3f N_TS %.3f "
           "N_ETS %.3f N_EETS %.3f | T_B %.4f T_R %.4f | N_rays %llu r_SI %.4f\n",
           out.mode, out.k, (unsigned long long)out.n_g, (unsigned long long)out.n_e,
           (unsigned long long)out.n_ee, (unsigned long long)out.n_er, out.r_itm, out.n_ts,
           out.n_ets, out.n_eets, out.t_b, out.t_r, (unsigned long long)out.n_rays, out.r_si);
    if (image) {
        FILE *f = fopen(image, "wb");
        if (!f) {
            perror(image);
            return 1;
        }
        fprintf(f, "P6\n%d %d\n255\n", size, size);
        fwrite(rgb, 1, (size_t)size * size * 3, f);
        fclose(f);
    }
    rsa_probe_free(sh.probe); /* writes the report, closes a recorded trace */
    free(rgb);
    free(g.start);
    free(g.refs);
    free(s.obj);
    free(s.mat);
    return 0;
}
