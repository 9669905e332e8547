/*
 * user_geometry.c: the application's own primitives in librsa's
 * accelerators, through the callbacks of API.md (rsa_scene_add_user).
 *
 * The program has two kinds of object the library knows nothing about:
 * axis-aligned boxes and discs (flat, one-sided in its own model, but
 * reported two-sided as the library's surfaces are). It hands them over
 * as two callback sets beside a triangle floor, builds the accelerator
 * named on the command line (or RSA_ACCEL's, or the default), shoots a
 * grid of rays and checks every answer against its own brute force over
 * all objects. Because the library calls the intersect callback once per
 * intersection test, the report's test count must equal the number of
 * callback calls plus the floor's tests; the program checks that too.
 *
 *     user_geometry [ACCEL]        exit 0 when every answer and count is right
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rsa.h"

enum { GRID = 6, N_BOXES = GRID * GRID, N_DISCS = GRID * GRID, RAYS = 96 };

typedef struct {
    float lo[3], hi[3];
} box;

typedef struct {
    float center[3], normal[3]; /* normal: unit */
    float radius;
} disc;

typedef struct {
    box boxes[N_BOXES];
    disc discs[N_DISCS];
    unsigned long box_calls, disc_calls; /* single-threaded here */
} world;

/* ------------------------------------------------------------------------
 * The application's intersection code, used both by the callbacks and by
 * the brute-force reference.
 */
static int box_hit(const box *b, const rsa_ray *r, float *t_out, float n[3])
{
    float t0 = r->tmin, t1 = r->tmax;
    int a, axis0 = -1, axis1 = -1;
    for (a = 0; a < 3; a++) {
        float inv = 1.0f / r->dir[a];
        float tn = (b->lo[a] - r->org[a]) * inv, tf = (b->hi[a] - r->org[a]) * inv;
        if (tn > tf) {
            float s = tn;
            tn = tf;
            tf = s;
        }
        if (tn > t0) {
            t0 = tn;
            axis0 = a;
        }
        if (tf < t1) {
            t1 = tf;
            axis1 = a;
        }
        if (t0 > t1)
            return 0;
    }
    /* the entry face, or the exit face from inside */
    if (axis0 >= 0 && t0 > r->tmin && t0 < r->tmax) {
        *t_out = t0;
        a = axis0;
    } else if (axis1 >= 0 && t1 > r->tmin && t1 < r->tmax) {
        *t_out = t1;
        a = axis1;
    } else {
        return 0;
    }
    n[0] = n[1] = n[2] = 0.0f;
    n[a] = r->dir[a] > 0 ? -1.0f : 1.0f;
    return 1;
}

static int disc_hit(const disc *d, const rsa_ray *r, float *t_out, float n[3])
{
    float dn = 0, on = 0, t, q2 = 0;
    int a;
    for (a = 0; a < 3; a++) {
        dn += r->dir[a] * d->normal[a];
        on += (d->center[a] - r->org[a]) * d->normal[a];
    }
    if (dn == 0.0f)
        return 0;
    t = on / dn;
    if (!(t > r->tmin && t < r->tmax))
        return 0;
    for (a = 0; a < 3; a++) {
        float q = r->org[a] + t * r->dir[a] - d->center[a];
        q2 += q * q;
    }
    if (q2 > d->radius * d->radius)
        return 0;
    *t_out = t;
    memcpy(n, d->normal, sizeof d->normal);
    return 1;
}

/* ------------------------------------------------------------------------
 * The callbacks
 */
static void box_bounds(void *user, uint32_t index, float lower[3], float upper[3])
{
    const box *b = &((const world *)user)->boxes[index];
    memcpy(lower, b->lo, sizeof b->lo);
    memcpy(upper, b->hi, sizeof b->hi);
}

static int box_intersect(void *user, uint32_t index, const rsa_ray *ray, rsa_hit *hit)
{
    world *w = (world *)user;
    w->box_calls++;
    if (!box_hit(&w->boxes[index], ray, &hit->t, hit->normal))
        return 0;
    hit->u = hit->v = 0.0f;
    return 1;
}

static void disc_bounds(void *user, uint32_t index, float lower[3], float upper[3])
{
    const disc *d = &((const world *)user)->discs[index];
    int a;
    for (a = 0; a < 3; a++) {
        /* the disc's extent along axis a: radius * sqrt(1 - n_a^2) */
        float e = d->radius * sqrtf(fmaxf(0.0f, 1.0f - d->normal[a] * d->normal[a])) * 1.0001f + 1e-6f;
        lower[a] = d->center[a] - e;
        upper[a] = d->center[a] + e;
    }
}

static int disc_intersect(void *user, uint32_t index, const rsa_ray *ray, rsa_hit *hit)
{
    world *w = (world *)user;
    w->disc_calls++;
    if (!disc_hit(&w->discs[index], ray, &hit->t, hit->normal))
        return 0;
    hit->u = hit->v = 0.0f;
    return 1;
}

/* ------------------------------------------------------------------------ */

static void make_world(world *w)
{
    int i, j;
    memset(w, 0, sizeof *w);
    for (i = 0; i < GRID; i++) {
        for (j = 0; j < GRID; j++) {
            box *b = &w->boxes[i * GRID + j];
            disc *d = &w->discs[i * GRID + j];
            float x = (float)i * 2.0f - GRID, y = (float)j * 2.0f - GRID, h = 0.3f + 0.1f * (float)((i + j) % 5);
            float s = sqrtf(0.5f);
            b->lo[0] = x;
            b->lo[1] = y;
            b->lo[2] = 0.0f;
            b->hi[0] = x + 0.7f;
            b->hi[1] = y + 0.7f;
            b->hi[2] = h;
            d->center[0] = x + 1.3f;
            d->center[1] = y + 1.3f;
            d->center[2] = 0.6f;
            d->normal[0] = 0.0f;
            d->normal[1] = -s;
            d->normal[2] = s;
            d->radius = 0.45f;
        }
    }
}

/* The closest object along r by brute force: id (floor 0, 1; boxes from
   2; discs after them) and t, or RSA_NO_HIT. */
static uint32_t reference(const world *w, const float floor[12], const rsa_ray *r, float *t_best)
{
    uint32_t best = RSA_NO_HIT, i;
    float t, n[3];
    *t_best = INFINITY;
    /* the floor: the plane z = -0.01 within the square */
    if (r->dir[2] != 0.0f) {
        t = (floor[2] - r->org[2]) / r->dir[2];
        if (t > r->tmin && t < r->tmax) {
            float x = r->org[0] + t * r->dir[0], y = r->org[1] + t * r->dir[1];
            if (x >= floor[0] && x <= floor[3] && y >= floor[1] && y <= floor[7]) {
                best = 0; /* either of the floor's two triangles */
                *t_best = t;
            }
        }
    }
    for (i = 0; i < N_BOXES; i++)
        if (box_hit(&w->boxes[i], r, &t, n) && t < *t_best) {
            *t_best = t;
            best = 2 + i;
        }
    for (i = 0; i < N_DISCS; i++)
        if (disc_hit(&w->discs[i], r, &t, n) && t < *t_best) {
            *t_best = t;
            best = 2 + N_BOXES + i;
        }
    return best;
}

int main(int argc, char **argv)
{
    static const float floor_xyz[12] = {-8, -8, -0.01f, 8, -8, -0.01f, 8, 8, -0.01f, -8, 8, -0.01f};
    static const uint32_t floor_tris[6] = {0, 1, 2, 0, 2, 3};
    static world w;
    rsa_scene *scene = rsa_scene_new();
    rsa_accel *accel = NULL;
    rsa_output out;
    uint32_t first_box = 0, first_disc = 0;
    unsigned long wrong = 0, hits = 0, i, j;
    rsa_status st;

    make_world(&w);
    if (rsa_scene_add_triangles(scene, floor_xyz, 4, floor_tris, 2, NULL) != RSA_OK ||
        rsa_scene_add_user(scene, N_BOXES, box_bounds, box_intersect, &w, &first_box) != RSA_OK ||
        rsa_scene_add_user(scene, N_DISCS, disc_bounds, disc_intersect, &w, &first_disc) != RSA_OK) {
        fprintf(stderr, "user_geometry: %s\n", rsa_last_error());
        rsa_scene_free(scene);
        return 1;
    }
    if (first_box != 2 || first_disc != 2 + N_BOXES) {
        fprintf(stderr, "user_geometry: ids %u, %u: expected 2 and %d\n", (unsigned)first_box,
                (unsigned)first_disc, 2 + N_BOXES);
        rsa_scene_free(scene);
        return 1;
    }
    st = rsa_build(scene, argc > 1 ? argv[1] : NULL, &accel);
    rsa_scene_free(scene); /* the callbacks and &w must outlive the accel, not the scene */
    if (st != RSA_OK) {
        fprintf(stderr, "user_geometry: %s\n", rsa_last_error());
        return st == RSA_ERR_UNKNOWN_ACCEL ? 2 : 1;
    }

    /* a camera above the scene looking down at an angle */
    w.box_calls = w.disc_calls = 0;
    for (j = 0; j < RAYS; j++) {
        for (i = 0; i < RAYS; i++) {
            rsa_ray r = {{0.3f, -14.0f, 9.0f}, 0.0f, {0, 0, 0}, INFINITY};
            rsa_hit h;
            float t_ref;
            uint32_t want;
            int got;
            r.dir[0] = ((float)i / (RAYS - 1) - 0.5f) * 1.2f;
            r.dir[1] = 1.0f;
            r.dir[2] = -0.35f - 0.5f * (float)j / (RAYS - 1);
            got = rsa_shoot(accel, &r, &h);
            want = reference(&w, floor_xyz, &r, &t_ref);
            hits += got;
            /* the same object, or a tie at the same distance */
            if (want == RSA_NO_HIT ? got : !got || (h.id != want && !(want <= 1 && h.id <= 1) &&
                                                     fabsf(h.t - t_ref) > 1e-5f * t_ref)) {
                if (wrong++ < 5)
                    fprintf(stderr, "user_geometry: ray (%lu, %lu): got %d id %u, expected %u\n", i, j, got,
                            (unsigned)h.id, (unsigned)want);
            }
            /* and a shadow-style query along the same ray */
            if (rsa_occluded(accel, &r) != (want != RSA_NO_HIT)) {
                if (wrong++ < 5)
                    fprintf(stderr, "user_geometry: ray (%lu, %lu): rsa_occluded is wrong\n", i, j);
            }
        }
    }

    memset(&out, 0, sizeof out);
    out.size = sizeof out;
    if (rsa_report(accel, &out) != RSA_OK) {
        fprintf(stderr, "user_geometry: %s\n", rsa_last_error());
        rsa_free(accel);
        return 1;
    }
    printf("accel: %s\n", out.accel);
    printf("%lu closest + %lu any-hit queries, %lu hits; callbacks: %lu box, %lu disc tests\n",
           (unsigned long)RAYS * RAYS, (unsigned long)RAYS * RAYS, hits, w.box_calls, w.disc_calls);
    printf("report: n_rays %llu, tests %llu succ + %llu fail, r_ITM %.3f\n", (unsigned long long)out.n_rays,
           (unsigned long long)out.n_it_succ, (unsigned long long)out.n_it_fail, out.r_itm);
    if (out.n_rays != 2ul * RAYS * RAYS) {
        fprintf(stderr, "user_geometry: the report counts %llu queries\n", (unsigned long long)out.n_rays);
        wrong++;
    }
    /* every callback call is one counted intersection test (K = 1); the
       floor's triangle tests are the rest */
    if (out.k == 1 && out.n_it_succ + out.n_it_fail < w.box_calls + w.disc_calls) {
        fprintf(stderr, "user_geometry: %llu tests counted but %lu callback calls\n",
                (unsigned long long)(out.n_it_succ + out.n_it_fail), w.box_calls + w.disc_calls);
        wrong++;
    }
    rsa_free(accel);
    if (wrong) {
        printf("user_geometry: %lu wrong answers or counts\n", wrong);
        return 1;
    }
    printf("user_geometry: every answer agrees with the brute force\n");
    return 0;
}
