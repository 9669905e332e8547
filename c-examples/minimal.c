/*
 * minimal.c: the smallest complete use of librsa, written against API.md.
 *
 * Builds a scene with one primitive of each kind (two triangles, a sphere,
 * a polygon, a cone and two objects of the program's own, through
 * callbacks), builds an accelerator (the name given as argv[1], or NULL for
 * RSA_ACCEL or the default), shoots rays whose answers it knows with
 * rsa_shoot, rsa_occluded, rsa_shoot_n and rsa_occluded_n, prints the
 * report, and shows how
 * an error reads. It exits with 1 on any wrong answer.
 *
 *     make && ./minimal grid        (see the Makefile)
 */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rsa.h"

static int checks = 0;
static int failures = 0;

#define CHECK(cond, what)                                                        \
    do {                                                                         \
        checks++;                                                                \
        if (!(cond)) {                                                           \
            failures++;                                                          \
            fprintf(stderr, "minimal.c:%d: wrong: %s (%s)\n", __LINE__, what,    \
                    #cond);                                                      \
        }                                                                        \
    } while (0)

/* ------------------------------------------------------------------------
 * The program's own objects: balls, which the library knows only through
 * their bounds and an intersection test.
 */
typedef struct {
    float center[3];
    float radius;
} ball;

typedef struct {
    ball balls[2];
    unsigned long tests; /* how often the library asked (single-threaded here) */
} user_balls;

static void balls_bounds(void *user, uint32_t index, float lower[3], float upper[3])
{
    const ball *b = &((const user_balls *)user)->balls[index];
    int a;
    for (a = 0; a < 3; a++) {
        lower[a] = b->center[a] - b->radius;
        upper[a] = b->center[a] + b->radius;
    }
}

static int balls_intersect(void *user, uint32_t index, const rsa_ray *ray, rsa_hit *hit)
{
    user_balls *u = (user_balls *)user;
    const ball *b = &u->balls[index];
    float oc[3], a = 0, half_b = 0, c = 0, disc, t;
    int i, k;
    u->tests++;
    for (k = 0; k < 3; k++) {
        oc[k] = ray->org[k] - b->center[k];
        a += ray->dir[k] * ray->dir[k];
        half_b += oc[k] * ray->dir[k];
        c += oc[k] * oc[k];
    }
    c -= b->radius * b->radius;
    disc = half_b * half_b - a * c;
    if (disc < 0)
        return 0;
    for (i = 0; i < 2; i++) {
        t = (-half_b + (i == 0 ? -1 : 1) * sqrtf(disc)) / a;
        if (t > ray->tmin && t < ray->tmax) {
            hit->t = t;
            hit->u = 0.5f;
            hit->v = 0.5f;
            for (k = 0; k < 3; k++)
                hit->normal[k] = oc[k] + t * ray->dir[k];
            return 1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * The scene: every object on the x axis, 10 apart, in this order of ids.
 *   0, 1  two triangles: the square y, z in [-1, 1] in the plane x = 0
 *   2     a sphere at x = 10, radius 1
 *   3     a pentagon in the plane x = 20
 *   4     a cone around the y axis at x = 30: radius 1 at y = -1, 0.5 at y = 1
 *   5, 6  the program's balls at x = 40 and x = 50, radius 1
 */
static rsa_scene *make_scene(user_balls *balls)
{
    static const float square[] = {0, -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1};
    static const uint32_t square_tris[] = {0, 1, 2, 0, 2, 3};
    static const float sphere[] = {10, 0, 0, 1};
    static const float pentagon[] = {20, -1, -1, 20, 1, -1, 20, 1.5f, 0.5f, 20, 0, 1.5f, 20, -1, 1};
    static const float cone[] = {30, -1, 0, 1, 30, 1, 0, 0.5f};
    rsa_scene *scene = rsa_scene_new();
    uint32_t id = 0;

    CHECK(rsa_scene_add_triangles(scene, square, 4, square_tris, 2, &id) == RSA_OK && id == 0,
          "two triangles get ids 0 and 1");
    CHECK(rsa_scene_add_spheres(scene, sphere, 1, &id) == RSA_OK && id == 2, "the sphere is 2");
    CHECK(rsa_scene_add_polygon(scene, pentagon, 5, &id) == RSA_OK && id == 3, "the polygon is 3");
    CHECK(rsa_scene_add_cones(scene, cone, 1, &id) == RSA_OK && id == 4, "the cone is 4");
    CHECK(rsa_scene_add_user(scene, 2, balls_bounds, balls_intersect, balls, &id) == RSA_OK && id == 5,
          "the balls are 5 and 6");
    CHECK(rsa_scene_size(scene) == 7, "seven primitives");

    /* A failed call changes nothing, and says why. */
    {
        const float bad[] = {0, 0, 0, 1, 0, 0, NAN, 1, 0};
        CHECK(rsa_scene_add_polygon(scene, bad, 3, &id) == RSA_ERR_INVALID_ARGUMENT,
              "a polygon with a NaN vertex is refused");
        printf("expected error: %s\n", rsa_last_error());
        CHECK(rsa_scene_size(scene) == 7, "still seven primitives");
    }
    return scene;
}

static rsa_ray along_x(float x, float tmax)
{
    rsa_ray r;
    r.org[0] = x;
    r.org[1] = 0;
    r.org[2] = 0;
    r.tmin = 0;
    r.dir[0] = 1;
    r.dir[1] = 0;
    r.dir[2] = 0;
    r.tmax = tmax;
    return r;
}

int main(int argc, char **argv)
{
    /* From x = start along +x: the id hit first and at which t. */
    static const struct {
        float start;
        uint32_t id;
        float t;
    } known[] = {{-5, 0, 5}, {5, 2, 4}, {15, 3, 5}, {25, 4, 4.25f}, {35, 5, 4}, {45, 6, 4}, {55, RSA_NO_HIT, 0}};
    enum { N = sizeof known / sizeof known[0] };
    const char *accel_name = argc > 1 ? argv[1] : NULL;
    const char *names[16];
    size_t n_names, i;
    user_balls balls = {{{{40, 0, 0}, 1}, {{50, 0, 0}, 1}}, 0};
    rsa_scene *scene;
    rsa_accel *accel = NULL, *bad = NULL;
    rsa_ray rays[N];
    rsa_hit hit, hits[N];
    bool blocked[N];
    rsa_output out;
    char *json = NULL;
    size_t cap = 0, written = 0;
    rsa_status st;
    uint32_t v = rsa_version();

    printf("librsa %u.%u.%u\n", (unsigned)(v >> 16), (unsigned)((v >> 8) & 0xff), (unsigned)(v & 0xff));
    n_names = rsa_accel_names(names, 16);
    printf("accelerators:");
    for (i = 0; i < n_names && i < 16; i++)
        printf(" %s", names[i]);
    printf("\n");

    scene = make_scene(&balls);

    /* An unknown name: the message lists what is known. */
    st = rsa_build(scene, "kdtre", &bad);
    CHECK(st == RSA_ERR_UNKNOWN_ACCEL && bad == NULL, "'kdtre' is unknown");
    printf("expected error: %s\n", rsa_last_error());
    CHECK(strstr(rsa_last_error(), "kdtre") != NULL, "the message names the value");

    st = rsa_build(scene, accel_name, &accel);
    if (st != RSA_OK) {
        fprintf(stderr, "rsa_build failed (%d): %s\n", (int)st, rsa_last_error());
        rsa_scene_free(scene);
        return 1;
    }
    rsa_scene_free(scene); /* the accel keeps what it needs */

    rsa_tp_begin(accel);
    for (i = 0; i < N; i++) {
        rays[i] = along_x(known[i].start, INFINITY);
        if (rsa_shoot(accel, &rays[i], &hit)) {
            /* Through the diagonal the two triangles share: either one. */
            int id_ok = hit.id == known[i].id || (known[i].id == 0 && hit.id == 1);
            CHECK(id_ok && fabsf(hit.t - known[i].t) < 1e-3f, "rsa_shoot hits the known object");
            printf("ray from x=%g: id %u at t=%g\n", known[i].start, (unsigned)hit.id, hit.t);
        } else {
            CHECK(known[i].id == RSA_NO_HIT && hit.id == RSA_NO_HIT, "rsa_shoot misses only past the end");
            printf("ray from x=%g: no hit\n", known[i].start);
        }
        if (known[i].id != RSA_NO_HIT) {
            rsa_ray shorter = along_x(known[i].start, known[i].t - 0.5f);
            CHECK(rsa_occluded(accel, &rays[i]), "rsa_occluded sees the object");
            CHECK(!rsa_occluded(accel, &shorter), "rsa_occluded stops at tmax");
        }
    }

    CHECK(rsa_shoot_n(accel, rays, hits, N) == RSA_OK, "rsa_shoot_n");
    for (i = 0; i < N; i++)
        CHECK(hits[i].id == known[i].id || (known[i].id == 0 && hits[i].id == 1), "rsa_shoot_n ids");
    CHECK(rsa_occluded_n(accel, rays, blocked, N) == RSA_OK, "rsa_occluded_n");
    for (i = 0; i < N; i++)
        CHECK(blocked[i] == (known[i].id != RSA_NO_HIT), "rsa_occluded_n answers");

    /* An invalid query is a miss with a message; so is a bad ray in a batch. */
    rays[0].dir[0] = NAN;
    CHECK(!rsa_shoot(accel, &rays[0], &hit) && hit.id == RSA_NO_HIT, "a NaN ray is a miss");
    printf("expected error: %s\n", rsa_last_error());
    CHECK(rsa_shoot_n(accel, rays, hits, N) == RSA_ERR_INVALID_ARGUMENT, "rsa_shoot_n names the bad ray");
    printf("expected error: %s\n", rsa_last_error());
    CHECK(hits[0].id == RSA_NO_HIT && hits[1].id == 2, "the other rays are still answered");
    rsa_tp_end(accel);

    /* The report, as the struct and as JSON. */
    memset(&out, 0, sizeof out);
    out.size = sizeof out;
    CHECK(rsa_report(accel, &out) == RSA_OK, "rsa_report");
    printf("accel: %s\n", out.accel);
    printf("n_obj %llu, n_rays %llu, n_hits %llu, n_invalid %llu, tests %llu + %llu, r_si %.3f\n",
           (unsigned long long)out.n_obj, (unsigned long long)out.n_rays, (unsigned long long)out.n_hits,
           (unsigned long long)out.n_invalid, (unsigned long long)out.n_it_succ,
           (unsigned long long)out.n_it_fail, out.r_si);
    CHECK(out.n_obj == 7, "n_obj");
    /* rsa_shoot and two rsa_occluded of the hitting rays, two batches of
     * N, and the batch with one bad ray. */
    CHECK(out.n_rays == (3 * N - 2) + 2 * N + (N - 1), "n_rays counts the valid queries");
    CHECK(out.n_invalid == 2, "n_invalid");
    CHECK(out.mode == RSA_MODE_NORMAL, "normal mode");
    CHECK(balls.tests > 0, "the balls were tested through the callback");

    /* Ask for the size, then retry until it fits (the figures may grow). */
    for (;;) {
        st = rsa_report_json(accel, json, cap, &written);
        if (st == RSA_OK)
            break;
        if (st != RSA_ERR_INVALID_ARGUMENT || written <= cap) {
            CHECK(0, "rsa_report_json");
            break;
        }
        cap = written;
        json = realloc(json, cap);
        if (!json)
            return 1;
    }
    if (st == RSA_OK) {
        CHECK(strlen(json) == written && strstr(json, "\"n_rays\"") != NULL, "the JSON report");
        printf("%s\n", json);
    }
    free(json);
    rsa_free(accel);

    if (failures) {
        printf("minimal: %d of %d checks wrong\n", failures, checks);
        return 1;
    }
    printf("minimal: all %d checks passed\n", checks);
    return 0;
}
