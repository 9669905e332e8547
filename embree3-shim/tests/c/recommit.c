/* An animation: one scene of TRIANGLES triangles (a strip in the plane
 * z = 0) moved along z and recommitted FRAMES times, a few rays shot at
 * it every frame; with "release" as third argument, every frame also
 * makes a second scene of the same geometry, commits it, shoots at it and
 * releases it. Prints a digest of the answers and, last, the process's
 * peak resident size (VmHWM): tests/passthrough_tables.rs runs it under
 * the shim's record, replay and verify modes, which read a scene's
 * triangles at every commit, and checks that the peak does not grow with
 * the frames. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { RAYS = 8 };

static long peak_kb(void) {
  FILE* f = fopen("/proc/self/status", "r");
  char line[256];
  long kb = -1;
  if (!f) return -1;
  while (fgets(line, sizeof line, f))
    if (sscanf(line, "VmHWM: %ld kB", &kb) == 1) break;
  fclose(f);
  return kb;
}

static unsigned long long digest = 1469598103934665603ull;
static unsigned hits = 0;

static void mix(unsigned x) {
  digest ^= x;
  digest *= 1099511628211ull;
}

static void shoot(RTCScene scene, unsigned n, int frame) {
  for (int i = 0; i < RAYS; i++) {
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    /* the same rays every frame, along the strip */
    rh.ray.org_x = (float)(n / 2) * (i + 0.37f) / RAYS;
    rh.ray.org_y = 0.25f;
    rh.ray.org_z = 5;
    rh.ray.dir_z = -1;
    rh.ray.tfar = INFINITY;
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &ctx, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      hits++;
      unsigned t;
      memcpy(&t, &rh.ray.tfar, 4);
      mix(rh.hit.primID);
      mix(t);
    }
    struct RTCRay r = rh.ray;
    r.tfar = (i & 1) ? INFINITY : 4.0f + 0.001f * frame;
    rtcOccluded1(scene, &ctx, &r);
    mix(r.tfar == -INFINITY);
  }
}

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: %s FRAMES TRIANGLES [release]\n", argv[0]);
    return 2;
  }
  int frames = atoi(argv[1]);
  unsigned n = (unsigned)atoi(argv[2]);
  int release = argc > 3 && strcmp(argv[3], "release") == 0;
  if (frames < 1 || n < 1) {
    fprintf(stderr, "FRAMES and TRIANGLES must be positive\n");
    return 2;
  }
  RTCDevice dev = rtcNewDevice("threads=1");
  RTCScene scene = rtcNewScene(dev);
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  /* vertices 2k (y = 0) and 2k + 1 (y = 1) at x = k; triangle i of
   * pair k = i / 2 is (2k, 2k + 2, 2k + 1) or (2k + 1, 2k + 2, 2k + 3) */
  unsigned nv = 2 * (n / 2 + 2);
  float* v = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                     3 * sizeof(float), nv);
  unsigned* idx = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                          3 * sizeof(unsigned), n);
  for (unsigned i = 0; i < n; i++) {
    unsigned a = 2 * (i / 2) + (i & 1);
    idx[3 * i] = a;
    idx[3 * i + 1] = a + 2 - (i & 1);
    idx[3 * i + 2] = a + 1 + (i & 1);
  }
  rtcAttachGeometry(scene, g);
  for (int f = 0; f < frames; f++) {
    for (unsigned i = 0; i < nv; i++) {
      v[3 * i] = (float)(i / 2);
      v[3 * i + 1] = (float)(i % 2);
      v[3 * i + 2] = 0.001f * f + 0.01f * (i % 7);
    }
    rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(g);
    rtcCommitScene(scene);
    shoot(scene, n, f);
    if (release) {
      RTCScene other = rtcNewScene(dev);
      rtcAttachGeometry(other, g);
      rtcCommitScene(other);
      shoot(other, n, f);
      rtcReleaseScene(other);
    }
  }
  printf("frames %d triangles %u hits %u digest %016llx\n", frames, n, hits, digest);
  printf("error %d\n", (int)rtcGetDeviceError(dev));
  rtcReleaseGeometry(g);
  rtcReleaseScene(scene);
  rtcReleaseDevice(dev);
  printf("peak_rss_kb %ld\n", peak_kb());
  return 0;
}
