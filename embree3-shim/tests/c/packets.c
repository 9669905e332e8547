/* Shoots the same rays through every query form of Embree 3: rtcIntersect1,
 * rtcIntersect4/8/16 (some lanes invalid), rtcIntersect1M, rtcIntersect1Mp,
 * rtcIntersectNM (N = 1, 4, 8, 16 at a padded byte stride), rtcIntersectNp
 * (all fields, and the optional ones NULL), and the same occluded forms,
 * on a scene of random triangles and a quad mesh with a filter function
 * and geometry masks. Prints the rtcIntersect1 / rtcOccluded1 answers and,
 * for every other form, how many lanes differ from them (bit for bit) and
 * how many invalid lanes were touched. Run by tests/packets.rs under stock
 * Embree and under the shim. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RAYS 1024 /* a multiple of 16 */
#define TRIS 400
#define QUADS_N 8 /* quads on a QUADS_N x QUADS_N grid */

static void on_error(void* user, enum RTCError code, const char* str) {
  (void)user;
  printf("error %d: %s\n", (int)code, str ? str : "");
}

static uint32_t seed = 12345;
static float rnd(void) { /* [0, 1) */
  seed = seed * 1664525u + 1013904223u;
  return (float)(seed >> 8) / 16777216.0f;
}

/* Rejects the hits on odd quads; written for any N, as Embree asks. */
static void reject_odd(const struct RTCFilterFunctionNArguments* args) {
  unsigned n = args->N;
  for (unsigned i = 0; i < n; i++) {
    if (args->valid[i] != -1) continue;
    unsigned prim = ((unsigned*)args->hit)[5 * n + i];
    if (prim % 2 == 1) args->valid[i] = 0;
  }
}

/* The queries this program makes (lanes passed as valid) and the hits it
 * sees, which the shim's passthrough report must count the same. */
static unsigned long q_closest, h_closest, q_any, h_any;

static struct RTCRayHit rays[RAYS];
static struct RTCRayHit ref[RAYS]; /* the answers of rtcIntersect1 */
static int ref_occ[RAYS];          /* ... and of rtcOccluded1 */

static void make_rays(void) {
  for (int i = 0; i < RAYS; i++) {
    struct RTCRayHit* r = &rays[i];
    memset(r, 0, sizeof *r);
    r->ray.org_x = -3 + 6 * rnd();
    r->ray.org_y = -3 + 6 * rnd();
    r->ray.org_z = -4;
    /* towards the scene's middle, jittered */
    r->ray.dir_x = -r->ray.org_x * 0.3f + (rnd() - 0.5f);
    r->ray.dir_y = -r->ray.org_y * 0.3f + (rnd() - 0.5f);
    r->ray.dir_z = 1;
    r->ray.tnear = 0;
    r->ray.tfar = (i % 11 == 3) ? 4.5f : INFINITY; /* some end in the scene */
    if (i % 37 == 5) { r->ray.tnear = 2; r->ray.tfar = 1; } /* inactive */
    r->ray.mask = (i % 3 == 0) ? 1u : (i % 3 == 1) ? 2u : 3u;
    r->ray.id = (unsigned)i;
    r->ray.flags = 0;
    r->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    r->hit.primID = RTC_INVALID_GEOMETRY_ID;
    r->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  }
}

static RTCScene make_scene(RTCDevice dev) {
  RTCScene scene = rtcNewScene(dev);
  RTCGeometry tri = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* v = (float*)rtcSetNewGeometryBuffer(tri, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                             3 * sizeof(float), 3 * TRIS);
  unsigned* ix = (unsigned*)rtcSetNewGeometryBuffer(tri, RTC_BUFFER_TYPE_INDEX, 0,
                                                    RTC_FORMAT_UINT3, 3 * sizeof(unsigned), TRIS);
  for (int t = 0; t < TRIS; t++) {
    float cx = -2 + 4 * rnd(), cy = -2 + 4 * rnd(), cz = -1 + 2 * rnd();
    for (int k = 0; k < 3; k++) {
      v[9 * t + 3 * k + 0] = cx + 0.6f * (rnd() - 0.5f);
      v[9 * t + 3 * k + 1] = cy + 0.6f * (rnd() - 0.5f);
      v[9 * t + 3 * k + 2] = cz + 0.6f * (rnd() - 0.5f);
      ix[3 * t + k] = (unsigned)(3 * t + k);
    }
  }
  rtcSetGeometryMask(tri, 1);
  rtcCommitGeometry(tri);
  rtcAttachGeometry(scene, tri);
  rtcReleaseGeometry(tri);

  RTCGeometry quad = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_QUAD);
  int nv = (QUADS_N + 1) * (QUADS_N + 1);
  float* qv = (float*)rtcSetNewGeometryBuffer(quad, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                              4 * sizeof(float), (size_t)nv);
  unsigned* qi = (unsigned*)rtcSetNewGeometryBuffer(quad, RTC_BUFFER_TYPE_INDEX, 0,
                                                    RTC_FORMAT_UINT4, 4 * sizeof(unsigned),
                                                    QUADS_N * QUADS_N);
  for (int y = 0; y <= QUADS_N; y++)
    for (int x = 0; x <= QUADS_N; x++) {
      float* p = &qv[4 * (y * (QUADS_N + 1) + x)];
      p[0] = -3 + 6.0f * x / QUADS_N;
      p[1] = -3 + 6.0f * y / QUADS_N;
      p[2] = 1.5f + 0.3f * sinf(1.3f * x + 0.7f * y); /* not planar */
      p[3] = 0;
    }
  for (int y = 0; y < QUADS_N; y++)
    for (int x = 0; x < QUADS_N; x++) {
      unsigned a = (unsigned)(y * (QUADS_N + 1) + x);
      unsigned* q = &qi[4 * (y * QUADS_N + x)];
      q[0] = a; q[1] = a + 1; q[2] = a + QUADS_N + 2; q[3] = a + QUADS_N + 1;
    }
  rtcSetGeometryMask(quad, 2);
  rtcSetGeometryIntersectFilterFunction(quad, reject_odd);
  rtcSetGeometryOccludedFilterFunction(quad, reject_odd);
  rtcCommitGeometry(quad);
  rtcAttachGeometry(scene, quad);
  rtcReleaseGeometry(quad);
  rtcCommitScene(scene);
  return scene;
}

/* Whether a hit equals the reference bit for bit. */
static int same_hit(const struct RTCRayHit* a, const struct RTCRayHit* b, int with_ng) {
  if (a->hit.geomID != b->hit.geomID) return 0;
  if (a->hit.geomID == RTC_INVALID_GEOMETRY_ID) return memcmp(&a->ray.tfar, &b->ray.tfar, 4) == 0;
  int same = a->hit.primID == b->hit.primID && memcmp(&a->ray.tfar, &b->ray.tfar, 4) == 0 &&
             memcmp(&a->hit.u, &b->hit.u, 4) == 0 && memcmp(&a->hit.v, &b->hit.v, 4) == 0;
  if (with_ng)
    same = same && memcmp(&a->hit.Ng_x, &b->hit.Ng_x, 12) == 0 &&
           a->hit.instID[0] == b->hit.instID[0];
  return same;
}

/* Lane l of field f of a SOA packet of n lanes. */
#define W(base, n, f, l) (((uint32_t*)(base))[(f) * (n) + (l)])

static void to_soa(void* base, unsigned n, unsigned l, const struct RTCRayHit* r, int hit) {
  const uint32_t* w = (const uint32_t*)&r->ray;
  for (int f = 0; f < 12; f++) W(base, n, f, l) = w[f];
  if (hit) {
    const uint32_t* h = (const uint32_t*)&r->hit;
    for (int f = 0; f < 8; f++) W(base, n, 12 + f, l) = h[f];
  }
}

static void from_soa(const void* base, unsigned n, unsigned l, struct RTCRayHit* r) {
  uint32_t* w = (uint32_t*)&r->ray;
  for (int f = 0; f < 12; f++) w[f] = W(base, n, f, l);
  uint32_t* h = (uint32_t*)&r->hit;
  for (int f = 0; f < 8; f++) h[f] = W(base, n, 12 + f, l);
}

static int neg_inf(uint32_t w) {
  float f;
  memcpy(&f, &w, 4);
  return f == -INFINITY;
}

static int lane_valid(int ray) { return ray % 5 != 2; }

/* rtcIntersectK / rtcOccludedK over all rays, some lanes invalid. */
static void packets(RTCScene scene, struct RTCIntersectContext* ctx, unsigned k, int closest) {
  size_t bytes = (closest ? 20 : 12) * 4 * k;
  void* p = aligned_alloc(64, bytes);
  int* valid = aligned_alloc(64, 64);
  unsigned differ = 0, touched = 0;
  for (int base = 0; base < RAYS; base += (int)k) {
    memset(p, 0, bytes);
    for (unsigned l = 0; l < k; l++) {
      valid[l] = lane_valid(base + (int)l) ? -1 : 0;
      to_soa(p, k, l, &rays[base + l], closest);
    }
    void* before = malloc(bytes);
    memcpy(before, p, bytes);
    if (closest) {
      if (k == 4) rtcIntersect4(valid, scene, ctx, p);
      if (k == 8) rtcIntersect8(valid, scene, ctx, p);
      if (k == 16) rtcIntersect16(valid, scene, ctx, p);
    } else {
      if (k == 4) rtcOccluded4(valid, scene, ctx, p);
      if (k == 8) rtcOccluded8(valid, scene, ctx, p);
      if (k == 16) rtcOccluded16(valid, scene, ctx, p);
    }
    for (unsigned l = 0; l < k; l++) {
      int i = base + (int)l;
      if (!valid[l]) {
        for (int f = 0; f < (closest ? 20 : 12); f++)
          touched += W(p, k, f, l) != W(before, k, f, l);
        continue;
      }
      if (closest) {
        struct RTCRayHit r;
        from_soa(p, k, l, &r);
        differ += !same_hit(&r, &ref[i], 1);
        q_closest++;
        h_closest += r.hit.geomID != RTC_INVALID_GEOMETRY_ID;
      } else {
        differ += neg_inf(W(p, k, 8, l)) != ref_occ[i];
        q_any++;
        h_any += neg_inf(W(p, k, 8, l));
      }
    }
    free(before);
  }
  printf("%s%u: %u lanes differ from %s1, %u invalid lane fields touched\n",
         closest ? "rtcIntersect" : "rtcOccluded", k, differ,
         closest ? "rtcIntersect" : "rtcOccluded", touched);
  free(p);
  free(valid);
}

/* rtcIntersectNM / rtcOccludedNM: RAYS / n packets of n lanes, each
 * padded by 64 bytes. */
static void stream_nm(RTCScene scene, struct RTCIntersectContext* ctx, unsigned n, int closest) {
  size_t packet = (closest ? 20 : 12) * 4 * n, stride = packet + 64;
  unsigned m = RAYS / n, differ = 0;
  char* p = aligned_alloc(64, stride * m);
  memset(p, 0, stride * m);
  for (unsigned j = 0; j < m; j++)
    for (unsigned l = 0; l < n; l++) to_soa(p + j * stride, n, l, &rays[j * n + l], closest);
  if (closest)
    rtcIntersectNM(scene, ctx, (struct RTCRayHitN*)p, n, m, stride);
  else
    rtcOccludedNM(scene, ctx, (struct RTCRayN*)p, n, m, stride);
  for (unsigned j = 0; j < m; j++)
    for (unsigned l = 0; l < n; l++) {
      int i = (int)(j * n + l);
      if (closest) {
        struct RTCRayHit r;
        from_soa(p + j * stride, n, l, &r);
        differ += !same_hit(&r, &ref[i], 1);
        q_closest++;
        h_closest += r.hit.geomID != RTC_INVALID_GEOMETRY_ID;
      } else {
        differ += neg_inf(W(p + j * stride, n, 8, l)) != ref_occ[i];
        q_any++;
        h_any += neg_inf(W(p + j * stride, n, 8, l));
      }
    }
  printf("%sNM N=%u: %u rays differ\n", closest ? "rtcIntersect" : "rtcOccluded", n, differ);
  free(p);
}

/* rtcIntersectNp / rtcOccludedNp over all rays; `sparse` leaves the
 * optional arrays NULL (tnear, time, id, flags, Ng, instID), and gives
 * every ray the mask NULL stands for (all ones) when `no_mask`. */
static void stream_np(RTCScene scene, struct RTCIntersectContext* ctx, int closest, int sparse) {
  static uint32_t f[20][RAYS];
  unsigned differ = 0;
  for (int i = 0; i < RAYS; i++) {
    const uint32_t* w = (const uint32_t*)&rays[i];
    for (int k = 0; k < 12; k++) f[k][i] = w[k];
    const uint32_t* h = (const uint32_t*)&rays[i].hit;
    for (int k = 0; k < 8; k++) f[12 + k][i] = h[k];
  }
  struct RTCRayHitNp np;
  void** ptrs = (void**)&np;
  for (int k = 0; k < 20; k++) ptrs[k] = f[k];
  if (sparse) {
    np.ray.tnear = NULL; np.ray.time = NULL; np.ray.id = NULL; np.ray.flags = NULL;
    np.hit.Ng_x = NULL; np.hit.Ng_y = NULL; np.hit.Ng_z = NULL; np.hit.instID[0] = NULL;
  }
  if (closest)
    rtcIntersectNp(scene, ctx, &np, RAYS);
  else
    rtcOccludedNp(scene, ctx, &np.ray, RAYS);
  for (int i = 0; i < RAYS; i++) {
    if (closest) {
      q_closest++;
      h_closest += f[12 + 6][i] != RTC_INVALID_GEOMETRY_ID;
    } else {
      q_any++;
      h_any += neg_inf(f[8][i]);
    }
    /* tnear NULL is 0: the inactive rays (tnear 2 > tfar 1) become active */
    if (sparse && rays[i].ray.tnear != 0) continue;
    if (closest) {
      struct RTCRayHit r;
      uint32_t* w = (uint32_t*)&r;
      for (int k = 0; k < 12; k++) w[k] = f[k][i];
      uint32_t* h = (uint32_t*)&r.hit;
      for (int k = 0; k < 8; k++) h[k] = f[12 + k][i];
      differ += !same_hit(&r, &ref[i], !sparse);
    } else {
      differ += neg_inf(f[8][i]) != ref_occ[i];
    }
  }
  printf("%sNp%s: %u rays differ\n", closest ? "rtcIntersect" : "rtcOccluded",
         sparse ? " (optional fields NULL)" : "", differ);
}

/* rtcIntersect1M / 1Mp and the occluded forms. */
static void stream_1m(RTCScene scene, struct RTCIntersectContext* ctx, int closest, int pointers) {
  static struct RTCRayHit copy[RAYS];
  static struct RTCRayHit* ptr[RAYS];
  static struct RTCRay* rptr[RAYS];
  unsigned differ = 0;
  memcpy(copy, rays, sizeof copy);
  for (int i = 0; i < RAYS; i++) {
    ptr[i] = &copy[RAYS - 1 - i]; /* in reverse, to be sure */
    rptr[i] = &copy[RAYS - 1 - i].ray;
  }
  if (closest && pointers) rtcIntersect1Mp(scene, ctx, ptr, RAYS);
  if (closest && !pointers) rtcIntersect1M(scene, ctx, copy, RAYS, sizeof(struct RTCRayHit));
  if (!closest && pointers) rtcOccluded1Mp(scene, ctx, rptr, RAYS);
  /* as rays of an RTCRayHit array: stride 80 */
  if (!closest && !pointers) rtcOccluded1M(scene, ctx, &copy[0].ray, RAYS, sizeof(struct RTCRayHit));
  for (int i = 0; i < RAYS; i++) {
    differ += closest ? !same_hit(&copy[i], &ref[i], 1) : (copy[i].ray.tfar == -INFINITY) != ref_occ[i];
    if (closest) {
      q_closest++;
      h_closest += copy[i].hit.geomID != RTC_INVALID_GEOMETRY_ID;
    } else {
      q_any++;
      h_any += copy[i].ray.tfar == -INFINITY;
    }
  }
  printf("%s1M%s: %u rays differ\n", closest ? "rtcIntersect" : "rtcOccluded", pointers ? "p" : "",
         differ);
}

int main(void) {
  RTCDevice dev = rtcNewDevice(NULL);
  rtcSetDeviceErrorFunction(dev, on_error, NULL);
  make_rays();
  RTCScene scene = make_scene(dev);
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);

  for (int i = 0; i < RAYS; i++) {
    ref[i] = rays[i];
    rtcIntersect1(scene, &ctx, &ref[i]);
    struct RTCRay r = rays[i].ray;
    rtcOccluded1(scene, &ctx, &r);
    ref_occ[i] = r.tfar == -INFINITY;
    q_closest++;
    h_closest += ref[i].hit.geomID != RTC_INVALID_GEOMETRY_ID;
    q_any++;
    h_any += ref_occ[i];
    if (ref[i].hit.geomID == RTC_INVALID_GEOMETRY_ID)
      printf("ray %d miss occluded=%d\n", i, ref_occ[i]);
    else
      printf("ray %d hit g%u p%u t=%.9g u=%.6f v=%.6f occluded=%d\n", i, ref[i].hit.geomID,
             ref[i].hit.primID, ref[i].ray.tfar, ref[i].hit.u, ref[i].hit.v, ref_occ[i]);
  }
  for (int closest = 1; closest >= 0; closest--) {
    for (unsigned k = 4; k <= 16; k *= 2) packets(scene, &ctx, k, closest);
    for (unsigned n = 1; n <= 16; n *= (n == 1 ? 4 : 2)) stream_nm(scene, &ctx, n, closest);
    stream_np(scene, &ctx, closest, 0);
    stream_np(scene, &ctx, closest, 1);
    stream_1m(scene, &ctx, closest, 0);
    stream_1m(scene, &ctx, closest, 1);
  }
  printf("device error %d\n", (int)rtcGetDeviceError(dev));
  printf("queries closest %lu hits %lu any %lu hits %lu\n", q_closest, h_closest, q_any, h_any);
  rtcReleaseScene(scene);
  rtcReleaseDevice(dev);
  return 0;
}
