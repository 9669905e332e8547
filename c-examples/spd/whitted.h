/*
 * whitted.h: the recursive tracer of the SPD testing procedure
 * (../shared/spd/README.md section 3), independent of who shoots the rays.
 *
 * The rules are those of librsa's Rust procedure (src/spd/tracer/), so
 * that the same scene gives the same rays and the same counts:
 *
 * - depth 5 at most, the eye ray being depth 1; a ray at the maximum depth
 *   still gets its shadow rays;
 * - a ray that hits a reflective (Ks > 0) or transmitting (T > 0) surface
 *   below the maximum depth spawns a reflection ray; a transmitting one
 *   also a refraction ray (Snell), except at total internal reflection,
 *   which is counted and leaves the reflection ray alone;
 * - one shadow ray per light that the outward geometric normal faces, an
 *   any-hit query that ends at the light;
 * - reflection and refraction about the geometric normal; `pp` vertex
 *   normals only shade;
 * - a spawned ray starts eps (1e-7 of the scene diagonal by default) off
 *   the surface point, made accurate in double first, on the side it
 *   leaves from;
 * - background hits spawn nothing.
 */
#ifndef SPD_WHITTED_H
#define SPD_WHITTED_H

#include <stdint.h>

#include "nff.h"
#include "prims.h"
#include "vec.h"

#define SPD_MAX_DEPTH 5
#define SPD_EPSILON 1e-7
#define SPD_NO_HIT 0xFFFFFFFFu

/* A ray query (the same layout as librsa's rsa_ray). */
typedef struct {
    float org[3];
    float tmin;
    float dir[3];
    float tmax;
} spd_ray;

/* The closest hit: distance, object id, geometric normal (any length). */
typedef struct {
    float t;
    uint32_t id;
    float normal[3];
} spd_hit;

/*
 * Whoever answers the queries. closest: 1 and *hit on a hit, 0 on a miss,
 * -1 on an error; occluded: 1 when something lies between tmin and tmax,
 * 0 when not, -1 on an error. Both are called from several threads at
 * once when the render is multithreaded.
 */
typedef struct {
    int (*closest)(void *ctx, const spd_ray *ray, spd_hit *hit);
    int (*occluded)(void *ctx, const spd_ray *ray);
    void *ctx;
} spd_shooter;

/* Havran's ray invariants of one run (or one thread's share). */
typedef struct {
    uint64_t primary_ray, used_int_prim_ray;
    uint64_t shadow_ray, used_int_shad_ray;
    uint64_t reflection_ray, used_int_refl_ray;
    uint64_t refraction_ray, used_int_refr_ray;
    uint64_t total_internal_reflections;
} spd_stats;

typedef struct {
    const nff_scene *scene;
    const prim *prims; /* prims[i] is scene object i */
    spd_shooter shooter;
    double intensity; /* of each light and of the ambient: sqrt(L) / (2L) */
    double eps;       /* absolute offset of spawned rays */
    unsigned max_depth;
} spd_tracer;

/*
 * A tracer over `scene` and its primitives: eps_rel is the offset of
 * spawned rays relative to the scene diagonal. 0 and a message when the
 * arguments make no tracer.
 */
int spd_tracer_init(spd_tracer *tr, const nff_scene *scene, const prim *prims, spd_shooter shooter,
                    unsigned max_depth, double eps_rel, char *err, size_t err_size);

/*
 * The colour seen along one eye ray, its whole ray tree traced; counts go
 * to *stats. 0 and a message in err (err_size bytes) on a failed query.
 */
int spd_trace_eye(const spd_tracer *tr, const spd_ray *ray, spd_stats *stats, dvec3 *colour, char *err,
                  size_t err_size);

void spd_stats_add(spd_stats *sum, const spd_stats *s);

#endif
