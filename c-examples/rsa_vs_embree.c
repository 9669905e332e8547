/* rsa_vs_embree: librsa against Embree 3, both called as a C program
 * calls them, on one scene or mesh, in one process, with the same rays.
 *
 *   rsa_vs_embree SCENE [--rays camera,random,shadow,diffuse] [--n 400000]
 *                       [--rounds 5] [--accel bvh,kdtree] [--threads 1]
 *                       [--markdown]
 *
 * SCENE is a mesh (.obj, .ply), an NFF file or a built-in SPD scene name
 * ("teapot12"). Embree gets the triangles and spheres librsa has, as
 * Embree triangles and Embree sphere points (a scene with cones or user
 * objects is refused: `rayshoot bench` compares those). Embree is called
 * with rtcIntersect1 / rtcOccluded1 on an struct RTCRayHit built in place, and
 * with rtcIntersect1M / rtcOccluded1M for the batch; librsa with rsa_shoot,
 * rsa_occluded, rsa_shoot_n and rsa_occluded_n.
 *
 * The rays, per kind: camera (a pinhole camera outside the box, rows in
 * order: coherent), random (origins in the box, uniform directions:
 * incoherent), shadow (from the camera rays' hit points to a light above
 * the box; any hit) and diffuse (cosine-distributed bounces from those
 * hit points, what a path tracer shoots); and, when asked for, miss (rays
 * that leave the box at once: the fixed cost of a call). Every contestant shoots every
 * kind once per round, in an order that turns from round to round; the
 * time is the thread's CPU time; the ratio of a round is its time over
 * Embree's in the same round, and the table gives the median over the
 * rounds with its range. Before timing, every answer is checked against
 * Embree's: a hit must name the same primitive, or lie at the same
 * distance (a ray through an edge shared by two triangles may name
 * either, as the two libraries round differently); a ray that grazes an
 * edge may be a hit for one and a miss for the other, which Embree's
 * test, not watertight, allows.
 *
 * Builds are timed the same way, each contestant built once a round with
 * the same build threads (Embree's device "threads=N", librsa's
 * "threads=N"), as wall time. Memory: librsa's rsa_accel_memory, Embree's
 * bytes by its device's memory monitor (what its commit allocated beyond
 * the geometry buffers it was handed), both per primitive (triangle or sphere).
 *
 * The exit status is 1 when more than one answer in 10^4 differs beyond
 * the ties above. */

#define _POSIX_C_SOURCE 200809L

#include <embree3/rtcore.h>
#include <math.h>
#include <rsa.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_RSA 8
#define MAX_ROUNDS 64

enum kind { CAMERA, RANDOM, SHADOW, DIFFUSE, MISS, KINDS };
static const char *kind_name[KINDS] = {"camera", "random", "shadow", "diffuse", "miss"};

typedef struct {
    const char *spec;
    rsa_accel *accel;
    double build[MAX_ROUNDS];
    size_t bytes;
    int has_bytes;
} contestant;

typedef struct {
    RTCDevice device;
    RTCScene scene;
    const uint32_t *tri_ids;    /* Embree primID of the triangle geometry -> id */
    const uint32_t *sphere_ids; /* primID of the sphere geometry -> id */
    int64_t held;         /* bytes the device holds, by its monitor */
    double build[MAX_ROUNDS];
    size_t bytes;
} embree;

static const unsigned GEOM_TRIS = 0, GEOM_SPHERES = 1;

static double now(clockid_t c) {
    struct timespec ts;
    clock_gettime(c, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void die(const char *what) {
    fprintf(stderr, "rsa_vs_embree: %s\n", what);
    exit(2);
}

static void die_rsa(const char *call) {
    fprintf(stderr, "rsa_vs_embree: %s: %s\n", call, rsa_last_error());
    exit(2);
}

static void *xmalloc(size_t n) {
    void *p = malloc(n ? n : 1);
    if (!p)
        die("out of memory");
    return p;
}

/* A small deterministic generator, so that every run shoots the same rays. */
static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double rnd(void) {
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(const double *v, int n) {
    double s[MAX_ROUNDS];
    memcpy(s, v, (size_t)n * sizeof *s);
    qsort(s, (size_t)n, sizeof *s, cmp_double);
    return n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

static void range(const double *v, int n, double *lo, double *hi) {
    *lo = *hi = v[0];
    for (int i = 1; i < n; i++) {
        if (v[i] < *lo)
            *lo = v[i];
        if (v[i] > *hi)
            *hi = v[i];
    }
}

/* ---- Embree ---------------------------------------------------------- */

static bool on_memory(void *user, ssize_t bytes, bool post) {
    (void)post;
    ((embree *)user)->held += (int64_t)bytes;
    return true;
}

static void on_error(void *user, enum RTCError code, const char *msg) {
    (void)user;
    fprintf(stderr, "rsa_vs_embree: embree error %d: %s\n", (int)code, msg ? msg : "");
    exit(2);
}

/* Builds Embree's scene from the triangles and spheres; returns the wall
 * time of the build (geometry and commit). */
static double embree_build(embree *e, const float *tri, const uint32_t *tri_ids, size_t ntri,
                           const float *sph, const uint32_t *sph_ids, size_t nsph, int threads) {
    char config[64];
    snprintf(config, sizeof config, "threads=%d", threads);
    e->held = 0;
    double t0 = now(CLOCK_MONOTONIC);
    e->device = rtcNewDevice(config);
    if (!e->device)
        die("rtcNewDevice failed");
    rtcSetDeviceErrorFunction(e->device, on_error, NULL);
    rtcSetDeviceMemoryMonitorFunction(e->device, on_memory, e);
    e->scene = rtcNewScene(e->device);
    if (ntri) {
        RTCGeometry g = rtcNewGeometry(e->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        float *vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                            3 * sizeof(float), 3 * ntri);
        uint32_t *ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                               3 * sizeof(uint32_t), ntri);
        memcpy(vb, tri, 9 * ntri * sizeof(float));
        for (size_t i = 0; i < 3 * ntri; i++)
            ib[i] = (uint32_t)i;
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(e->scene, g, GEOM_TRIS);
        rtcReleaseGeometry(g);
    }
    if (nsph) {
        RTCGeometry g = rtcNewGeometry(e->device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
        float *vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                            4 * sizeof(float), nsph);
        memcpy(vb, sph, 4 * nsph * sizeof(float));
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(e->scene, g, GEOM_SPHERES);
        rtcReleaseGeometry(g);
    }
    int64_t buffers = e->held;
    rtcCommitScene(e->scene);
    double t = now(CLOCK_MONOTONIC) - t0;
    e->bytes = (size_t)(e->held - buffers);
    e->tri_ids = tri_ids;
    e->sphere_ids = sph_ids;
    return t;
}

static void embree_free(embree *e) {
    rtcReleaseScene(e->scene);
    rtcReleaseDevice(e->device);
}

static void to_rtc(const rsa_ray *r, struct RTCRayHit *rh) {
    rh->ray.org_x = r->org[0];
    rh->ray.org_y = r->org[1];
    rh->ray.org_z = r->org[2];
    rh->ray.tnear = r->tmin;
    rh->ray.dir_x = r->dir[0];
    rh->ray.dir_y = r->dir[1];
    rh->ray.dir_z = r->dir[2];
    rh->ray.time = 0.0f;
    rh->ray.tfar = r->tmax;
    rh->ray.mask = 0xffffffffu;
    rh->ray.id = 0;
    rh->ray.flags = 0;
    rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

/* Embree's answer as librsa's: id, t and the geometric normal. */
static rsa_hit embree_hit(const embree *e, const struct RTCRayHit *rh) {
    rsa_hit h = {INFINITY, RSA_NO_HIT, 0, 0, {0, 0, 0}};
    if (rh->hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return h;
    h.t = rh->ray.tfar;
    h.id = rh->hit.geomID == GEOM_TRIS ? e->tri_ids[rh->hit.primID] : e->sphere_ids[rh->hit.primID];
    h.u = rh->hit.u;
    h.v = rh->hit.v;
    h.normal[0] = rh->hit.Ng_x;
    h.normal[1] = rh->hit.Ng_y;
    h.normal[2] = rh->hit.Ng_z;
    return h;
}

/* ---- the rays -------------------------------------------------------- */

typedef struct {
    float lo[3], hi[3];
} box;

static box bounds(const float *tri, size_t ntri, const float *sph, size_t nsph) {
    box b = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    for (size_t i = 0; i < 3 * ntri; i++)
        for (int k = 0; k < 3; k++) {
            b.lo[k] = fminf(b.lo[k], tri[3 * i + k]);
            b.hi[k] = fmaxf(b.hi[k], tri[3 * i + k]);
        }
    for (size_t i = 0; i < nsph; i++)
        for (int k = 0; k < 3; k++) {
            b.lo[k] = fminf(b.lo[k], sph[4 * i + k] - sph[4 * i + 3]);
            b.hi[k] = fmaxf(b.hi[k], sph[4 * i + k] + sph[4 * i + 3]);
        }
    return b;
}

static void camera_rays(const box *b, rsa_ray *rays, size_t n) {
    size_t side = (size_t)ceil(sqrt((double)n));
    float c[3], d = 0;
    for (int k = 0; k < 3; k++) {
        c[k] = 0.5f * (b->lo[k] + b->hi[k]);
        d = fmaxf(d, b->hi[k] - b->lo[k]);
    }
    /* Eye on a diagonal, 1.2 box sizes from the centre, a 40-degree view. */
    float eye[3] = {c[0] + 0.7f * d, c[1] + 0.5f * d, c[2] + 0.85f * d};
    float f[3], r[3], u[3], len;
    for (int k = 0; k < 3; k++)
        f[k] = c[k] - eye[k];
    len = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int k = 0; k < 3; k++)
        f[k] /= len;
    r[0] = f[1] * 0 - f[2] * 1, r[1] = f[2] * 0 - f[0] * 0, r[2] = f[0] * 1 - f[1] * 0;
    len = sqrtf(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    for (int k = 0; k < 3; k++)
        r[k] /= len;
    u[0] = r[1] * f[2] - r[2] * f[1], u[1] = r[2] * f[0] - r[0] * f[2], u[2] = r[0] * f[1] - r[1] * f[0];
    float s = tanf(20.0f * 3.14159265f / 180.0f);
    for (size_t i = 0; i < n; i++) {
        float x = ((float)(i % side) + 0.5f) / (float)side * 2 - 1;
        float y = 1 - ((float)(i / side) + 0.5f) / (float)side * 2;
        rsa_ray *ray = &rays[i];
        for (int k = 0; k < 3; k++) {
            ray->org[k] = eye[k];
            ray->dir[k] = f[k] + s * (x * r[k] + y * u[k]);
        }
        ray->tmin = 0;
        ray->tmax = INFINITY;
    }
}

static void unit_dir(float *d) {
    double z = 2 * rnd() - 1, phi = 2 * 3.14159265358979 * rnd(), s = sqrt(1 - z * z);
    d[0] = (float)(s * cos(phi));
    d[1] = (float)(s * sin(phi));
    d[2] = (float)z;
}

static void random_rays(const box *b, rsa_ray *rays, size_t n) {
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < 3; k++)
            rays[i].org[k] = b->lo[k] + (float)rnd() * (b->hi[k] - b->lo[k]);
        unit_dir(rays[i].dir);
        rays[i].tmin = 0;
        rays[i].tmax = INFINITY;
    }
}

/* Rays that start outside the box and point away from it: what a call
 * costs that has nothing to find (not in the default list). */
static void miss_rays(const box *b, rsa_ray *rays, size_t n) {
    float c[3], size = 0;
    for (int k = 0; k < 3; k++) {
        c[k] = 0.5f * (b->lo[k] + b->hi[k]);
        size = fmaxf(size, b->hi[k] - b->lo[k]);
    }
    for (size_t i = 0; i < n; i++) {
        unit_dir(rays[i].dir);
        for (int k = 0; k < 3; k++)
            rays[i].org[k] = c[k] + 2.0f * size * rays[i].dir[k];
        rays[i].tmin = 0;
        rays[i].tmax = INFINITY;
    }
}

/* Shadow and diffuse rays start at the camera rays' hits (by Embree); a
 * camera ray that misses gives a ray from a random point of the box. */
static void secondary_rays(const embree *e, const box *b, const rsa_ray *cam, rsa_ray *rays,
                           size_t n, int shadow) {
    float size = 0, light[3];
    for (int k = 0; k < 3; k++)
        size = fmaxf(size, b->hi[k] - b->lo[k]);
    light[0] = 0.5f * (b->lo[0] + b->hi[0]) + 0.3f * size;
    light[1] = b->hi[1] + 0.8f * size;
    light[2] = 0.5f * (b->lo[2] + b->hi[2]) - 0.2f * size;
    float eps = 1e-4f * size;
    for (size_t i = 0; i < n; i++) {
        struct RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        struct RTCRayHit rh;
        to_rtc(&cam[i], &rh);
        rtcIntersect1(e->scene, &ctx, &rh);
        float p[3], nrm[3] = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
        int hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        for (int k = 0; k < 3; k++)
            p[k] = hit ? cam[i].org[k] + rh.ray.tfar * cam[i].dir[k]
                       : b->lo[k] + (float)rnd() * (b->hi[k] - b->lo[k]);
        rsa_ray *ray = &rays[i];
        memcpy(ray->org, p, sizeof p);
        ray->tmin = eps;
        if (shadow) {
            for (int k = 0; k < 3; k++)
                ray->dir[k] = light[k] - p[k];
            ray->tmax = 1.0f - 1e-4f;
            continue;
        }
        float len = sqrtf(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
        if (!hit || len == 0) {
            unit_dir(ray->dir);
        } else {
            /* Face the normal towards the incoming ray; then cosine
             * distribution: normal plus a random unit vector. */
            float dot = nrm[0] * cam[i].dir[0] + nrm[1] * cam[i].dir[1] + nrm[2] * cam[i].dir[2];
            float sgn = dot > 0 ? -1.0f / len : 1.0f / len;
            float d[3];
            unit_dir(d);
            for (int k = 0; k < 3; k++)
                ray->dir[k] = sgn * nrm[k] + d[k];
        }
        ray->tmax = INFINITY;
    }
}

/* ---- shooting -------------------------------------------------------- */

/* One contestant's pass over the rays: 0 = Embree one by one, 1 = Embree
 * rtcIntersect1M (rtcOccluded1M), 2 = librsa one by one, 3 = librsa
 * rsa_shoot_n (rsa_occluded_n). */
typedef struct {
    rsa_hit *hits;
    bool *blocked;
    struct RTCRayHit *rh; /* rtcIntersect1M's array */
} answers;

static double shoot_embree(const embree *e, const rsa_ray *rays, size_t n, int any, answers *a) {
    double t0 = now(CLOCK_THREAD_CPUTIME_ID);
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t i = 0; i < n; i++) {
        struct RTCRayHit rh;
        to_rtc(&rays[i], &rh);
        if (any) {
            rtcOccluded1(e->scene, &ctx, &rh.ray);
            a->blocked[i] = rh.ray.tfar < 0;
        } else {
            rtcIntersect1(e->scene, &ctx, &rh);
            a->hits[i] = embree_hit(e, &rh);
        }
    }
    return now(CLOCK_THREAD_CPUTIME_ID) - t0;
}

static double shoot_embree_m(const embree *e, const rsa_ray *rays, size_t n, int any, answers *a) {
    double t0 = now(CLOCK_THREAD_CPUTIME_ID);
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const size_t batch = 256;
    for (size_t i = 0; i < n; i += batch) {
        size_t m = n - i < batch ? n - i : batch;
        for (size_t j = 0; j < m; j++)
            to_rtc(&rays[i + j], &a->rh[j]);
        if (any) {
            /* The rays in place in the RTCRayHit array, its stride. */
            rtcOccluded1M(e->scene, &ctx, &a->rh[0].ray, (unsigned)m, sizeof(struct RTCRayHit));
            for (size_t j = 0; j < m; j++)
                a->blocked[i + j] = a->rh[j].ray.tfar < 0;
        } else {
            rtcIntersect1M(e->scene, &ctx, a->rh, (unsigned)m, sizeof(struct RTCRayHit));
            for (size_t j = 0; j < m; j++)
                a->hits[i + j] = embree_hit(e, &a->rh[j]);
        }
    }
    return now(CLOCK_THREAD_CPUTIME_ID) - t0;
}

static double shoot_rsa(rsa_accel *accel, const rsa_ray *rays, size_t n, int any, answers *a) {
    double t0 = now(CLOCK_THREAD_CPUTIME_ID);
    for (size_t i = 0; i < n; i++) {
        if (any)
            a->blocked[i] = rsa_occluded(accel, &rays[i]);
        else
            rsa_shoot(accel, &rays[i], &a->hits[i]);
    }
    return now(CLOCK_THREAD_CPUTIME_ID) - t0;
}

static double shoot_rsa_n(rsa_accel *accel, const rsa_ray *rays, size_t n, int any, answers *a) {
    double t0 = now(CLOCK_THREAD_CPUTIME_ID);
    const size_t batch = 256;
    for (size_t i = 0; i < n; i += batch) {
        size_t m = n - i < batch ? n - i : batch;
        if (any) {
            if (rsa_occluded_n(accel, rays + i, a->blocked + i, m) != RSA_OK)
                die_rsa("rsa_occluded_n");
        } else if (rsa_shoot_n(accel, rays + i, a->hits + i, m) != RSA_OK) {
            die_rsa("rsa_shoot_n");
        }
    }
    return now(CLOCK_THREAD_CPUTIME_ID) - t0;
}

/* Answers that differ from Embree's beyond a tie at the same distance. */
static size_t differ(const answers *ref, const answers *a, size_t n, int any, size_t *ties) {
    size_t bad = 0;
    *ties = 0;
    for (size_t i = 0; i < n; i++) {
        if (any) {
            bad += ref->blocked[i] != a->blocked[i];
            continue;
        }
        const rsa_hit *x = &ref->hits[i], *y = &a->hits[i];
        if (x->id == y->id)
            continue;
        if (x->id != RSA_NO_HIT && y->id != RSA_NO_HIT &&
            fabsf(x->t - y->t) <= 1e-4f * fmaxf(1.0f, fabsf(x->t)))
            (*ties)++;
        else
            bad++;
    }
    return bad;
}

/* ---- the command line ------------------------------------------------- */

static void usage(void) {
    fprintf(stderr,
            "usage: rsa_vs_embree SCENE [--rays camera,random,shadow,diffuse,miss] [--n 400000]\n"
            "                     [--rounds 5] [--accel bvh,kdtree] [--threads 1] [--markdown]\n"
            "SCENE: a mesh (.obj, .ply), an NFF file or a built-in SPD scene name\n");
    exit(2);
}

static int has_suffix(const char *s, const char *suf) {
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && strcmp(s + a - b, suf) == 0;
}

static void cpu_name(char *out, size_t cap) {
    snprintf(out, cap, "unknown CPU");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f)
        return;
    char line[8192];
    int avx512 = 0, named = 0;
    while (fgets(line, sizeof line, f)) {
        if (!named && strncmp(line, "model name", 10) == 0) {
            char *p = strchr(line, ':');
            if (p) {
                p += 2;
                p[strcspn(p, "\n")] = 0;
                snprintf(out, cap, "%s", p);
                named = 1;
            }
        }
        if (strncmp(line, "flags", 5) == 0 && strstr(line, " avx512f"))
            avx512 = 1;
    }
    fclose(f);
    size_t l = strlen(out);
    snprintf(out + l, cap - l, avx512 ? ", AVX-512" : ", no AVX-512");
}

int main(int argc, char **argv) {
    if (argc < 2 || argv[1][0] == '-')
        usage();
    const char *path = argv[1];
    char kinds_arg[128] = "camera,random,shadow,diffuse", accel_arg[256] = "bvh,kdtree";
    size_t n = 400000;
    int rounds = 5, threads = 1, markdown = 0;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--markdown")) {
            markdown = 1;
            continue;
        }
        if (!v)
            usage();
        if (!strcmp(a, "--rays"))
            snprintf(kinds_arg, sizeof kinds_arg, "%s", v);
        else if (!strcmp(a, "--accel"))
            snprintf(accel_arg, sizeof accel_arg, "%s", v);
        else if (!strcmp(a, "--n"))
            n = (size_t)strtoull(v, NULL, 10);
        else if (!strcmp(a, "--rounds"))
            rounds = atoi(v);
        else if (!strcmp(a, "--threads"))
            threads = atoi(v);
        else
            usage();
        i++;
    }
    if (n == 0 || rounds < 1 || rounds > MAX_ROUNDS || threads < 1)
        usage();

    /* The scene, and the same geometry for Embree. */
    rsa_scene *scene = rsa_scene_new();
    if (!scene)
        die_rsa("rsa_scene_new");
    rsa_status st = has_suffix(path, ".obj") || has_suffix(path, ".ply")
                        ? rsa_scene_load_mesh(scene, path, NULL)
                        : rsa_scene_load_nff(scene, path);
    if (st != RSA_OK)
        die_rsa(path);
    size_t ntri = 0, nsph = 0;
    if (rsa_scene_triangles(scene, NULL, NULL, 0, &ntri) != RSA_OK ||
        rsa_scene_spheres(scene, NULL, NULL, 0, &nsph) != RSA_OK)
        die_rsa("rsa_scene_triangles");
    float *tri = xmalloc(9 * ntri * sizeof(float)), *sph = xmalloc(4 * nsph * sizeof(float));
    uint32_t *tri_ids = xmalloc(ntri * sizeof(uint32_t)), *sph_ids = xmalloc(nsph * sizeof(uint32_t));
    if (rsa_scene_triangles(scene, tri, tri_ids, ntri, &ntri) != RSA_OK ||
        rsa_scene_spheres(scene, sph, sph_ids, nsph, &nsph) != RSA_OK)
        die_rsa("rsa_scene_triangles");
    size_t nprim = rsa_scene_size(scene), covered = nsph;
    for (size_t i = 0; i < ntri; i++)
        covered += i == 0 || tri_ids[i] != tri_ids[i - 1];
    if (covered != nprim) {
        fprintf(stderr,
                "rsa_vs_embree: %s has %zu cones or user objects, which Embree gets only as user "
                "geometry here; `rayshoot bench` compares such scenes\n",
                path, nprim - covered);
        return 2;
    }

    contestant rsa[MAX_RSA];
    int nrsa = 0;
    for (char *tok = strtok(accel_arg, ","); tok && nrsa < MAX_RSA; tok = strtok(NULL, ",")) {
        rsa[nrsa].spec = tok;
        nrsa++;
    }
    int kinds[KINDS], nkinds = 0;
    for (char *tok = strtok(kinds_arg, ","); tok; tok = strtok(NULL, ",")) {
        int k = 0;
        while (k < KINDS && strcmp(tok, kind_name[k]))
            k++;
        if (k == KINDS)
            usage();
        kinds[nkinds++] = k;
    }

    char cpu[256];
    cpu_name(cpu, sizeof cpu);
    printf("# %s: %zu primitives (%zu triangles, %zu spheres), %zu rays a kind, %d rounds, "
           "build threads %d\n# %s; Embree %d.%d.%d\n",
           path, nprim, ntri, nsph, n, rounds, threads, cpu, RTC_VERSION_MAJOR, RTC_VERSION_MINOR,
           RTC_VERSION_PATCH);

    /* Builds, interleaved: Embree, then every librsa accel, turning. */
    embree e;
    memset(&e, 0, sizeof e);
    for (int r = 0; r < rounds; r++) {
        for (int c = 0; c <= nrsa; c++) {
            int who = (c + r) % (nrsa + 1);
            if (who == nrsa) {
                if (r > 0)
                    embree_free(&e);
                e.build[r] = embree_build(&e, tri, tri_ids, ntri, sph, sph_ids, nsph, threads);
                continue;
            }
            contestant *x = &rsa[who];
            /* "name[:options][;run options]": the build threads join the
             * options. */
            char spec[320];
            const char *run = strchr(x->spec, ';');
            int head = run ? (int)(run - x->spec) : (int)strlen(x->spec);
            const char *opts = memchr(x->spec, ':', (size_t)head);
            snprintf(spec, sizeof spec, "%.*s%sthreads=%d%s", head, x->spec, opts ? "," : ":",
                     threads, run ? run : "");
            if (r > 0)
                rsa_free(x->accel);
            double t0 = now(CLOCK_MONOTONIC);
            if (rsa_build(scene, spec, &x->accel) != RSA_OK)
                die_rsa(spec);
            x->build[r] = now(CLOCK_MONOTONIC) - t0;
            x->has_bytes = rsa_accel_memory(x->accel, &x->bytes) == RSA_OK;
        }
    }
    rsa_scene_free(scene);

    /* The rays of every kind. */
    box b = bounds(tri, ntri, sph, nsph);
    rsa_ray *rays[KINDS], *cam = xmalloc(n * sizeof(rsa_ray));
    camera_rays(&b, cam, n);
    for (int k = 0; k < KINDS; k++) {
        rays[k] = xmalloc(n * sizeof(rsa_ray));
        if (k == CAMERA)
            memcpy(rays[k], cam, n * sizeof(rsa_ray));
        else if (k == RANDOM)
            random_rays(&b, rays[k], n);
        else if (k == MISS)
            miss_rays(&b, rays[k], n);
        else
            secondary_rays(&e, &b, cam, rays[k], n, k == SHADOW);
    }

    answers ref = {xmalloc(n * sizeof(rsa_hit)), xmalloc(n * sizeof(bool)),
                   xmalloc(256 * sizeof(struct RTCRayHit))};
    answers got = {xmalloc(n * sizeof(rsa_hit)), xmalloc(n * sizeof(bool)), ref.rh};
    /* Contestants: 0 Embree, 1 Embree 1M, 2.. librsa one by one, then
     * librsa rsa_shoot_n for each. */
    int ncont = 2 + 2 * nrsa;
    static double t[KINDS][2 + 2 * MAX_RSA][MAX_ROUNDS];
    int failed = 0;

    printf("\n%-8s %-34s %10s %12s %s\n", "rays", "checked", "differ", "ties", "verdict");
    for (int ki = 0; ki < nkinds; ki++) {
        int k = kinds[ki], any = k == SHADOW;
        shoot_embree(&e, rays[k], n, any, &ref);
        for (int c = 1; c < ncont; c++) {
            if (c == 1)
                shoot_embree_m(&e, rays[k], n, any, &got);
            else if (c < 2 + nrsa)
                shoot_rsa(rsa[c - 2].accel, rays[k], n, any, &got);
            else
                shoot_rsa_n(rsa[c - 2 - nrsa].accel, rays[k], n, any, &got);
            size_t ties, bad = differ(&ref, &got, n, any, &ties);
            char name[64];
            if (c == 1)
                snprintf(name, sizeof name, "embree %s", any ? "rtcOccluded1M" : "rtcIntersect1M");
            else
                snprintf(name, sizeof name, "%s%s", rsa[(c - 2) % nrsa].spec,
                         c < 2 + nrsa ? "" : any ? " rsa_occluded_n" : " rsa_shoot_n");
            /* Embree's triangle test is not watertight and rounds
             * otherwise: a ray grazing an edge may be decided either way,
             * so a few answers in 10^4 may differ. */
            int wrong = (double)bad > ceil(1e-4 * (double)n);
            printf("%-8s %-34s %10zu %12zu %s\n", kind_name[k], name, bad, ties,
                   wrong ? "WRONG" : "ok");
            failed |= wrong;
        }
    }

    /* Timed rounds, the contestants' order turning. */
    for (int r = 0; r < rounds; r++)
        for (int ki = 0; ki < nkinds; ki++) {
            int k = kinds[ki], any = k == SHADOW;
            for (int j = 0; j < ncont; j++) {
                int c = (j + r) % ncont;
                if (c == 0)
                    t[k][c][r] = shoot_embree(&e, rays[k], n, any, &got);
                else if (c == 1)
                    t[k][c][r] = shoot_embree_m(&e, rays[k], n, any, &got);
                else if (c < 2 + nrsa)
                    t[k][c][r] = shoot_rsa(rsa[c - 2].accel, rays[k], n, any, &got);
                else
                    t[k][c][r] = shoot_rsa_n(rsa[c - 2 - nrsa].accel, rays[k], n, any, &got);
            }
        }

    const char *sep = markdown ? " | " : "  ";
    printf("\n%s%-8s%s%-34s%s%9s%s%9s%s%18s%s\n", markdown ? "| " : "", "rays", sep, "contestant",
           sep, "Mrays/s", sep, "ns/ray", sep, "/ Embree (range)", markdown ? " |" : "");
    if (markdown)
        printf("|---|---|---:|---:|---:|\n");
    for (int ki = 0; ki < nkinds; ki++) {
        int k = kinds[ki], any = k == SHADOW;
        for (int c = 0; c < ncont; c++) {
            double ratio[MAX_ROUNDS], lo, hi;
            for (int r = 0; r < rounds; r++)
                ratio[r] = t[k][c][r] / t[k][0][r];
            range(ratio, rounds, &lo, &hi);
            double med = median(t[k][c], rounds);
            char name[64], rs[64];
            if (c == 0)
                snprintf(name, sizeof name, "embree %s", any ? "rtcOccluded1" : "rtcIntersect1");
            else if (c == 1)
                snprintf(name, sizeof name, "embree %s", any ? "rtcOccluded1M" : "rtcIntersect1M");
            else
                snprintf(name, sizeof name, "%s %s", rsa[(c - 2) % nrsa].spec,
                         c >= 2 + nrsa ? (any ? "rsa_occluded_n" : "rsa_shoot_n")
                                       : any ? "rsa_occluded" : "rsa_shoot");
            snprintf(rs, sizeof rs, "%.3f (%.3f-%.3f)", median(ratio, rounds), lo, hi);
            printf("%s%-8s%s%-34s%s%9.2f%s%9.1f%s%18s%s\n", markdown ? "| " : "", kind_name[k], sep,
                   name, sep, (double)n / med * 1e-6, sep, med / (double)n * 1e9, sep, rs,
                   markdown ? " |" : "");
        }
    }

    printf("\n%s%-34s%s%10s%s%18s%s%10s%s\n", markdown ? "| " : "", "build", sep, "ms", sep,
           "/ Embree (range)", sep, "B/prim", markdown ? " |" : "");
    if (markdown)
        printf("|---|---:|---:|---:|\n");
    size_t per = ntri + nsph ? ntri + nsph : 1;
    printf("%s%-34s%s%10.1f%s%18s%s%10.1f%s\n", markdown ? "| " : "", "embree", sep,
           1e3 * median(e.build, rounds), sep, "1", sep, (double)e.bytes / (double)per,
           markdown ? " |" : "");
    for (int c = 0; c < nrsa; c++) {
        double ratio[MAX_ROUNDS], lo, hi;
        for (int r = 0; r < rounds; r++)
            ratio[r] = rsa[c].build[r] / e.build[r];
        range(ratio, rounds, &lo, &hi);
        char rs[64], bytes[32];
        snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f)", median(ratio, rounds), lo, hi);
        if (rsa[c].has_bytes)
            snprintf(bytes, sizeof bytes, "%.1f", (double)rsa[c].bytes / (double)per);
        else
            snprintf(bytes, sizeof bytes, "-");
        printf("%s%-34s%s%10.1f%s%18s%s%10s%s\n", markdown ? "| " : "", rsa[c].spec, sep,
               1e3 * median(rsa[c].build, rounds), sep, rs, sep, bytes, markdown ? " |" : "");
    }

    for (int c = 0; c < nrsa; c++)
        rsa_free(rsa[c].accel);
    embree_free(&e);
    return failed;
}
