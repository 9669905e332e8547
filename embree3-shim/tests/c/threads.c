/* Shoots rtcIntersect1 and rtcOccluded1 from several threads: two that
 * exit before the others start, two that run alongside the main thread,
 * and one that is still alive, blocked, when the process exits; part of
 * the rays hit an instance implemented as a user geometry whose callbacks
 * call rtcIntersect1 / rtcOccluded1 on an inner scene (queries nested in
 * queries, on the same thread). Prints the queries it made and the hits
 * it saw, in all: the shim's passthrough report must count the same. Run
 * by tests/exports.rs under stock Embree and under the shim. */
#include <embree3/rtcore.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TRIS 300
#define RAYS_PER_THREAD 30000

static RTCScene outer, inner;

/* The calls this program made, nested ones included, and the hits they
 * returned. */
static atomic_ulong q_closest, h_closest, q_any, h_any;
/* ... and how many of them were made inside another. */
static atomic_ulong nested;

static void on_error(void* user, enum RTCError code, const char* str) {
  (void)user;
  printf("error %d: %s\n", (int)code, str ? str : "");
}

static float rnd(uint32_t* s) { /* [0, 1) */
  *s = *s * 1664525u + 1013904223u;
  return (float)(*s >> 8) / 16777216.0f;
}

static void closest1(RTCScene scene, struct RTCIntersectContext* ctx, struct RTCRayHit* rh) {
  rtcIntersect1(scene, ctx, rh);
  atomic_fetch_add(&q_closest, 1);
  if (rh->hit.geomID != RTC_INVALID_GEOMETRY_ID) atomic_fetch_add(&h_closest, 1);
}

static void any1(RTCScene scene, struct RTCIntersectContext* ctx, struct RTCRay* r) {
  rtcOccluded1(scene, ctx, r);
  atomic_fetch_add(&q_any, 1);
  if (r->tfar == -INFINITY) atomic_fetch_add(&h_any, 1);
}

/* The instance: the inner scene shifted by +4 in x, through its own
 * queries. Called with N = 1 by rtcIntersect1 / rtcOccluded1. */
static void instance_bounds(const struct RTCBoundsFunctionArguments* a) {
  a->bounds_o->lower_x = 2; a->bounds_o->lower_y = -2; a->bounds_o->lower_z = -2;
  a->bounds_o->upper_x = 6; a->bounds_o->upper_y = 2; a->bounds_o->upper_z = 2;
}

static void instance_intersect(const struct RTCIntersectFunctionNArguments* a) {
  if (a->N != 1 || a->valid[0] != -1) return;
  struct RTCRayHit* outer_rh = (struct RTCRayHit*)a->rayhit;
  struct RTCRayHit rh = *outer_rh;
  rh.ray.org_x -= 4;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  atomic_fetch_add(&nested, 1);
  closest1(inner, &ctx, &rh);
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID && rh.ray.tfar < outer_rh->ray.tfar) {
    outer_rh->ray.tfar = rh.ray.tfar;
    outer_rh->hit = rh.hit;
    outer_rh->hit.geomID = a->geomID;
    outer_rh->hit.primID = 0;
  }
}

static void instance_occluded(const struct RTCOccludedFunctionNArguments* a) {
  if (a->N != 1 || a->valid[0] != -1) return;
  struct RTCRay* outer_r = (struct RTCRay*)a->ray;
  struct RTCRay r = *outer_r;
  r.org_x -= 4;
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  atomic_fetch_add(&nested, 1);
  any1(inner, &ctx, &r);
  if (r.tfar == -INFINITY) outer_r->tfar = -INFINITY;
}

static void add_triangles(RTCDevice dev, RTCScene scene, uint32_t seed) {
  RTCGeometry tri = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* v = (float*)rtcSetNewGeometryBuffer(tri, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                             3 * sizeof(float), 3 * TRIS);
  unsigned* ix = (unsigned*)rtcSetNewGeometryBuffer(tri, RTC_BUFFER_TYPE_INDEX, 0,
                                                    RTC_FORMAT_UINT3, 3 * sizeof(unsigned), TRIS);
  for (int t = 0; t < TRIS; t++) {
    float cx = -2 + 4 * rnd(&seed), cy = -2 + 4 * rnd(&seed), cz = -1 + 2 * rnd(&seed);
    for (int k = 0; k < 3; k++) {
      v[9 * t + 3 * k + 0] = cx + 0.5f * (rnd(&seed) - 0.5f);
      v[9 * t + 3 * k + 1] = cy + 0.5f * (rnd(&seed) - 0.5f);
      v[9 * t + 3 * k + 2] = cz + 0.5f * (rnd(&seed) - 0.5f);
      ix[3 * t + k] = (unsigned)(3 * t + k);
    }
  }
  rtcCommitGeometry(tri);
  rtcAttachGeometry(scene, tri);
  rtcReleaseGeometry(tri);
}

/* One thread's rays: from z = -5 towards the triangles at x in [-2, 2]
 * or the instance at x in [2, 6], half closest-hit, half any-hit. */
static void shoot(uint32_t seed) {
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  for (int i = 0; i < RAYS_PER_THREAD; i++) {
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = -2.5f + 9 * rnd(&seed);
    rh.ray.org_y = -2.5f + 5 * rnd(&seed);
    rh.ray.org_z = -5;
    rh.ray.dir_x = 0.2f * (rnd(&seed) - 0.5f);
    rh.ray.dir_y = 0.2f * (rnd(&seed) - 0.5f);
    rh.ray.dir_z = 1;
    rh.ray.tfar = INFINITY;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    if (i % 2 == 0)
      closest1(outer, &ctx, &rh);
    else
      any1(outer, &ctx, &rh.ray);
  }
}

static void* worker(void* arg) {
  shoot((uint32_t)(uintptr_t)arg);
  return NULL;
}

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t done = PTHREAD_COND_INITIALIZER;
static int lingerer_done;

/* Shoots, says so, and then waits for ever: alive at the process's exit. */
static void* lingerer(void* arg) {
  shoot((uint32_t)(uintptr_t)arg);
  pthread_mutex_lock(&lock);
  lingerer_done = 1;
  pthread_cond_signal(&done);
  for (;;) pthread_cond_wait(&done, &lock);
  return NULL;
}

int main(void) {
  RTCDevice dev = rtcNewDevice("threads=1");
  rtcSetDeviceErrorFunction(dev, on_error, NULL);
  inner = rtcNewScene(dev);
  add_triangles(dev, inner, 7);
  rtcCommitScene(inner);
  outer = rtcNewScene(dev);
  add_triangles(dev, outer, 11);
  RTCGeometry inst = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(inst, 1);
  rtcSetGeometryBoundsFunction(inst, instance_bounds, NULL);
  rtcSetGeometryIntersectFunction(inst, instance_intersect);
  rtcSetGeometryOccludedFunction(inst, instance_occluded);
  rtcCommitGeometry(inst);
  rtcAttachGeometry(outer, inst);
  rtcReleaseGeometry(inst);
  rtcCommitScene(outer);

  pthread_t t[4];
  for (int i = 0; i < 2; i++) pthread_create(&t[i], NULL, worker, (void*)(uintptr_t)(100 + i));
  for (int i = 0; i < 2; i++) pthread_join(t[i], NULL); /* gone before the rest start */
  for (int i = 2; i < 4; i++) pthread_create(&t[i], NULL, worker, (void*)(uintptr_t)(100 + i));
  pthread_t l;
  pthread_create(&l, NULL, lingerer, (void*)(uintptr_t)200);
  shoot(300);
  for (int i = 2; i < 4; i++) pthread_join(t[i], NULL);
  pthread_mutex_lock(&lock);
  while (!lingerer_done) pthread_cond_wait(&done, &lock);
  pthread_mutex_unlock(&lock);

  printf("queries closest %lu hits %lu any %lu hits %lu nested %lu\n",
         (unsigned long)q_closest, (unsigned long)h_closest, (unsigned long)q_any,
         (unsigned long)h_any, (unsigned long)nested);
  fflush(stdout);
  /* The scenes and the device are left to the process's end: the
   * lingering thread is not joined. */
  return 0;
}
