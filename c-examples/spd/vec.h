/*
 * vec.h: double-precision 3-vectors for the SPD tracers.
 *
 * Every operation is written in the order of operations of the Rust
 * testing procedure (glam's DVec3: dot as (x*x' + y*y') + z*z',
 * normalize as a multiplication by 1/length), so that the C tracer
 * computes the same bits and therefore casts the same rays. Build it
 * with -ffp-contract=off: a fused multiply-add would change the bits.
 */
#ifndef SPD_VEC_H
#define SPD_VEC_H

#include <math.h>

typedef struct {
    double x, y, z;
} dvec3;

static inline dvec3 v3(double x, double y, double z)
{
    dvec3 r;
    r.x = x;
    r.y = y;
    r.z = z;
    return r;
}
static inline dvec3 v3f(const float p[3]) { return v3(p[0], p[1], p[2]); }
static inline dvec3 v3d(const double p[3]) { return v3(p[0], p[1], p[2]); }
static inline dvec3 vadd(dvec3 a, dvec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline dvec3 vsub(dvec3 a, dvec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline dvec3 vmul(dvec3 a, double s) { return v3(a.x * s, a.y * s, a.z * s); }
static inline dvec3 vdiv(dvec3 a, double s) { return v3(a.x / s, a.y / s, a.z / s); }
static inline dvec3 vneg(dvec3 a) { return v3(-a.x, -a.y, -a.z); }
static inline double vdot(dvec3 a, dvec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline dvec3 vcross(dvec3 a, dvec3 b)
{
    return v3(a.y * b.z - b.y * a.z, a.z * b.x - b.z * a.x, a.x * b.y - b.x * a.y);
}
static inline double vlength(dvec3 a) { return sqrt(vdot(a, a)); }
static inline dvec3 vnormalize(dvec3 a) { return vmul(a, 1.0 / vlength(a)); }
static inline int vfinite(dvec3 a) { return isfinite(a.x) && isfinite(a.y) && isfinite(a.z); }
/*
 * A double rounded to float. The volatile store makes the rounding
 * happen: gcc 12.2's SLP vectorizer (-O2 and up) drops the rounding of
 * doubles to float and back when it vectorizes such a sequence, which
 * changes the bits of what follows (Newell normals came out different).
 */
static inline float to_f32(double x)
{
    volatile float f = (float)x;
    return f;
}
static inline void vstore(dvec3 a, float out[3])
{
    out[0] = to_f32(a.x);
    out[1] = to_f32(a.y);
    out[2] = to_f32(a.z);
}

#endif
