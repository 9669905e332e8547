/* A user geometry of spheres beside a triangle, as Embree's user_geometry
 * tutorial writes one: bounds, intersect and occluded callbacks (written
 * for any N), the intersect callback updating tfar and the hit itself
 * after rtcFilterIntersection, the occluded one setting tfar to -inf after
 * rtcFilterOcclusion; an intersect filter on the user geometry that
 * rejects sphere 1. Prints every ray's answer, for comparison with stock
 * Embree's. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* The SOA lanes of RTCRayN / RTCHitN (the header's accessors are C++):
 * field k of lane i of N at word k * N + i; the hit after 12 * N words. */
#define RAYF(r, N, i, k) (((float*)(r))[(k) * (N) + (i)])
#define HITF(h, N, i, k) (((float*)(h))[(k) * (N) + (i)])
#define HITU(h, N, i, k) (((unsigned*)(h))[(k) * (N) + (i)])
enum { ORG_X, ORG_Y, ORG_Z, TNEAR, DIR_X, DIR_Y, DIR_Z, TIME, TFAR, MASK };
enum { NG_X, NG_Y, NG_Z, U, V, PRIM, GEOM, INST };

struct Sphere {
  float x, y, z, r;
};

static struct Sphere spheres[3] = {{0, 0, 0, 1}, {3, 0, 0, 1}, {6, 0, 2, 1.5f}};
static unsigned bounds_calls = 0;

static void bounds(const struct RTCBoundsFunctionArguments* a) {
  const struct Sphere* s = (const struct Sphere*)a->geometryUserPtr + a->primID;
  bounds_calls++;
  a->bounds_o->lower_x = s->x - s->r;
  a->bounds_o->lower_y = s->y - s->r;
  a->bounds_o->lower_z = s->z - s->r;
  a->bounds_o->upper_x = s->x + s->r;
  a->bounds_o->upper_y = s->y + s->r;
  a->bounds_o->upper_z = s->z + s->r;
}

/* The nearer root of the ray with sphere s inside [tnear, tfar], or -1. */
static float hit_t(const struct Sphere* s, float ox, float oy, float oz, float dx, float dy,
                   float dz, float tnear, float tfar) {
  float px = ox - s->x, py = oy - s->y, pz = oz - s->z;
  float A = dx * dx + dy * dy + dz * dz;
  float B = 2 * (px * dx + py * dy + pz * dz);
  float C = px * px + py * py + pz * pz - s->r * s->r;
  float D = B * B - 4 * A * C;
  if (D < 0) return -1;
  float q = sqrtf(D);
  float t0 = (-B - q) / (2 * A), t1 = (-B + q) / (2 * A);
  if (tnear < t0 && t0 < tfar) return t0;
  if (tnear < t1 && t1 < tfar) return t1;
  return -1;
}

static void intersect(const struct RTCIntersectFunctionNArguments* a) {
  const struct Sphere* s = (const struct Sphere*)a->geometryUserPtr + a->primID;
  struct RTCRayHitN* rh = a->rayhit;
  struct RTCRayN* ray = (struct RTCRayN*)rh;
  struct RTCHitN* hit = (struct RTCHitN*)((float*)rh + 12 * a->N);
  for (unsigned i = 0; i < a->N; i++) {
    if (a->valid[i] != -1) continue;
    float ox = RAYF(ray, a->N, i, ORG_X), oy = RAYF(ray, a->N, i, ORG_Y),
          oz = RAYF(ray, a->N, i, ORG_Z);
    float dx = RAYF(ray, a->N, i, DIR_X), dy = RAYF(ray, a->N, i, DIR_Y),
          dz = RAYF(ray, a->N, i, DIR_Z);
    float t = hit_t(s, ox, oy, oz, dx, dy, dz, RAYF(ray, a->N, i, TNEAR),
                    RAYF(ray, a->N, i, TFAR));
    if (t < 0) continue;
    /* A hit of one lane, through the filters. */
    struct RTCHit h;
    h.Ng_x = ox + t * dx - s->x;
    h.Ng_y = oy + t * dy - s->y;
    h.Ng_z = oz + t * dz - s->z;
    h.u = 0.25f;
    h.v = 0.5f;
    h.primID = a->primID;
    h.geomID = a->geomID;
    h.instID[0] = a->context->instID[0];
    struct RTCRayHit one;
    memset(&one, 0, sizeof one);
    one.ray.org_x = ox;
    one.ray.org_y = oy;
    one.ray.org_z = oz;
    one.ray.dir_x = dx;
    one.ray.dir_y = dy;
    one.ray.dir_z = dz;
    one.ray.tnear = RAYF(ray, a->N, i, TNEAR);
    one.ray.tfar = t;
    one.ray.mask = ((unsigned*)ray)[MASK * a->N + i];
    one.hit = h;
    int valid = -1;
    struct RTCFilterFunctionNArguments f;
    f.valid = &valid;
    f.geometryUserPtr = a->geometryUserPtr;
    f.context = a->context;
    f.ray = (struct RTCRayN*)&one.ray;
    f.hit = (struct RTCHitN*)&one.hit;
    f.N = 1;
    rtcFilterIntersection(a, &f);
    if (valid != -1) continue;
    RAYF(ray, a->N, i, TFAR) = t;
    HITF(hit, a->N, i, NG_X) = h.Ng_x;
    HITF(hit, a->N, i, NG_Y) = h.Ng_y;
    HITF(hit, a->N, i, NG_Z) = h.Ng_z;
    HITF(hit, a->N, i, U) = h.u;
    HITF(hit, a->N, i, V) = h.v;
    HITU(hit, a->N, i, PRIM) = h.primID;
    HITU(hit, a->N, i, GEOM) = h.geomID;
    HITU(hit, a->N, i, INST) = h.instID[0];
  }
}

static void occluded(const struct RTCOccludedFunctionNArguments* a) {
  const struct Sphere* s = (const struct Sphere*)a->geometryUserPtr + a->primID;
  struct RTCRayN* ray = a->ray;
  for (unsigned i = 0; i < a->N; i++) {
    if (a->valid[i] != -1) continue;
    float t = hit_t(s, RAYF(ray, a->N, i, ORG_X), RAYF(ray, a->N, i, ORG_Y),
                    RAYF(ray, a->N, i, ORG_Z), RAYF(ray, a->N, i, DIR_X),
                    RAYF(ray, a->N, i, DIR_Y), RAYF(ray, a->N, i, DIR_Z),
                    RAYF(ray, a->N, i, TNEAR), RAYF(ray, a->N, i, TFAR));
    if (t < 0) continue;
    struct RTCRay one;
    memset(&one, 0, sizeof one);
    one.tfar = t;
    struct RTCHit h;
    memset(&h, 0, sizeof h);
    h.primID = a->primID;
    h.geomID = a->geomID;
    int valid = -1;
    struct RTCFilterFunctionNArguments f;
    f.valid = &valid;
    f.geometryUserPtr = a->geometryUserPtr;
    f.context = a->context;
    f.ray = (struct RTCRayN*)&one;
    f.hit = (struct RTCHitN*)&h;
    f.N = 1;
    rtcFilterOcclusion(a, &f);
    if (valid != -1) continue;
    RAYF(ray, a->N, i, TFAR) = -INFINITY;
  }
}

static unsigned filter_calls = 0;

/* Rejects sphere 1. */
static void reject1(const struct RTCFilterFunctionNArguments* a) {
  filter_calls++;
  for (unsigned i = 0; i < a->N; i++)
    if (HITU(a->hit, a->N, i, PRIM) == 1) a->valid[i] = 0;
}

int main(void) {
  RTCDevice dev = rtcNewDevice("threads=1");
  RTCScene scene = rtcNewScene(dev);
  RTCGeometry u = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(u, 3);
  rtcSetGeometryUserData(u, spheres);
  rtcSetGeometryBoundsFunction(u, bounds, NULL);
  rtcSetGeometryIntersectFunction(u, intersect);
  rtcSetGeometryOccludedFunction(u, occluded);
  rtcCommitGeometry(u);
  unsigned uid = rtcAttachGeometry(scene, u);
  /* A triangle behind sphere 0, at z = -5. */
  RTCGeometry t = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* v = rtcSetNewGeometryBuffer(t, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 3);
  unsigned* ix = rtcSetNewGeometryBuffer(t, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, 1);
  float p[9] = {-10, -10, -5, 20, -10, -5, -10, 20, -5};
  memcpy(v, p, sizeof p);
  ix[0] = 0;
  ix[1] = 1;
  ix[2] = 2;
  rtcCommitGeometry(t);
  unsigned tid = rtcAttachGeometry(scene, t);
  rtcReleaseGeometry(t);
  rtcCommitScene(scene);
  printf("user %u triangle %u, bounds called: %s, device error %d\n", uid, tid,
         bounds_calls >= 3 ? "yes" : "no", (int)rtcGetDeviceError(dev));
  for (int pass = 0; pass < 2; pass++) {
    if (pass == 1) {
      rtcSetGeometryIntersectFilterFunction(u, reject1);
      rtcSetGeometryOccludedFilterFunction(u, reject1);
      rtcCommitGeometry(u);
      rtcCommitScene(scene);
      printf("with a filter rejecting sphere 1\n");
    }
    for (int k = 0; k < 16; k++) {
      struct RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      struct RTCRayHit rh;
      memset(&rh, 0, sizeof rh);
      rh.ray.org_x = -1.2f + 0.55f * k;
      rh.ray.org_y = 0.1f;
      rh.ray.org_z = 10;
      rh.ray.dir_z = -1;
      rh.ray.tfar = k == 5 ? 8.5f : INFINITY;
      rh.ray.mask = ~0u;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &ctx, &rh);
      struct RTCRay r;
      memset(&r, 0, sizeof r);
      r = rh.ray;
      r.tfar = k == 5 ? 8.5f : INFINITY;
      rtcOccluded1(scene, &ctx, &r);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        printf("ray %d: miss, occluded %d\n", k, r.tfar == -INFINITY);
      else
        printf("ray %d: geomID %u primID %u t=%.4f u=%.2f v=%.2f Ng=%.3f %.3f %.3f, occluded %d\n",
               k, rh.hit.geomID, rh.hit.primID, rh.ray.tfar, rh.hit.u, rh.hit.v, rh.hit.Ng_x,
               rh.hit.Ng_y, rh.hit.Ng_z, r.tfar == -INFINITY);
    }
  }
  printf("filter called: %s, device error %d\n", filter_calls > 0 ? "yes" : "no",
         (int)rtcGetDeviceError(dev));
  rtcReleaseGeometry(u);
  rtcReleaseScene(scene);
  rtcReleaseDevice(dev);
  return 0;
}
