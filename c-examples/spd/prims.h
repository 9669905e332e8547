/*
 * prims.h: the single-precision primitives an NFF scene becomes when it is
 * handed to a ray shooter (NFF object i = primitive i), with the two
 * things the tracer needs from their exact float geometry: the scene
 * diagonal (which scales the offset of spawned rays) and the refinement
 * of a hit distance in double precision.
 *
 * Both follow librsa's own definitions (its bounds, padded by a few ulps
 * for spheres and cones; its rule that a 3-vertex polygon is a triangle),
 * so that the C tracer offsets its rays by exactly what the Rust testing
 * procedure uses.
 */
#ifndef SPD_PRIMS_H
#define SPD_PRIMS_H

#include <stddef.h>

#include "nff.h"
#include "vec.h"

typedef enum { PRIM_SPHERE, PRIM_CONE, PRIM_TRIANGLE, PRIM_POLYGON } prim_kind;

typedef struct {
    prim_kind kind;
    /* sphere: a = centre, r0 = radius; cone: a = base, r0 = base radius,
       b = apex, r1 = apex radius; triangle: a, b, c; polygon: a = first
       vertex, b = Newell normal (unnormalised, as librsa reports it) */
    float a[3], b[3], c[3];
    float r0, r1;
    float lo[3], hi[3]; /* bounding box */
} prim;

/* The primitives of `scene`, or NULL when out of memory. */
prim *prims_from_nff(const nff_scene *scene);

/* The length of the diagonal of the box of all primitives (0 if none). */
double prims_diagonal(const prim *prims, size_t n);

/*
 * The hit distance t (the shooter's float answer, for the ray o + t d)
 * made accurate to double precision on the primitive's float surface:
 * the plane of a triangle or polygon intersected in double, one Newton
 * step on the implicit surface of a sphere or cone. A refinement that
 * moves t by more than 1e-4 of it is refused (t is returned).
 */
double prim_refine(const prim *p, dvec3 o, dvec3 d, double t);

#endif
