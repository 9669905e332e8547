/* The same rays shot at several scenes, interleaved: A, a square of two
 * triangles at z = 1; B, a square at z = 2 shifted along x; C, A's
 * triangles again (a geometry of its own, the same buffers) with mask 2.
 * Each ray goes to A, B and C in turn, with mask ~0 and with mask 1 (C
 * then misses), closest and occluded. Printed: every answer. Under the
 * shim's record, keyed replay and verify (tests/passthrough_scenes.rs)
 * each answer must be its own scene's, as under stock Embree. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static float square_a[12] = {-1, -1, 1, 1, -1, 1, 1, 1, 1, -1, 1, 1};
static float square_b[12] = {-0.5f, -1, 2, 1.5f, -1, 2, 1.5f, 1, 2, -0.5f, 1, 2};
static unsigned square_idx[6] = {0, 1, 2, 0, 2, 3};

static RTCScene scene_of(RTCDevice dev, const float* v, unsigned mask) {
  RTCScene s = rtcNewScene(dev);
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, v, 0,
                             3 * sizeof(float), 4);
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, square_idx, 0,
                             3 * sizeof(unsigned), 2);
  rtcSetGeometryMask(g, mask);
  rtcCommitGeometry(g);
  rtcAttachGeometry(s, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(s);
  return s;
}

int main(void) {
  RTCDevice dev = rtcNewDevice("threads=1");
  RTCScene scenes[3] = {
      scene_of(dev, square_a, ~0u),
      scene_of(dev, square_b, ~0u),
      scene_of(dev, square_a, 2),
  };
  const char* names = "ABC";
  const float xs[5] = {-0.75f, -0.25f, 0.3f, 0.8f, 1.25f};
  const float ys[5] = {-0.5f, 0.6f, -0.2f, 0.4f, 0.1f};
  const unsigned masks[2] = {~0u, 1u};
  for (int r = 0; r < 5; r++)
    for (int m = 0; m < 2; m++)
      for (int s = 0; s < 3; s++) {
        struct RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        struct RTCRayHit rh;
        memset(&rh, 0, sizeof rh);
        rh.ray.org_x = xs[r];
        rh.ray.org_y = ys[r];
        rh.ray.org_z = -1;
        rh.ray.dir_z = 1;
        rh.ray.tfar = INFINITY;
        rh.ray.mask = masks[m];
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scenes[s], &ctx, &rh);
        printf("ray %d mask %x scene %c: ", r, masks[m], names[s]);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
          printf("miss");
        else
          printf("hit p%u t=%.4f u=%.4f v=%.4f", rh.hit.primID, rh.ray.tfar, rh.hit.u, rh.hit.v);
        struct RTCRay o = rh.ray;
        o.tfar = 2.5f;
        rtcOccluded1(scenes[s], &ctx, &o);
        printf(" occluded=%d\n", o.tfar == -INFINITY);
      }
  for (int s = 0; s < 3; s++) rtcReleaseScene(scenes[s]);
  printf("error %d\n", (int)rtcGetDeviceError(dev));
  rtcReleaseDevice(dev);
  return 0;
}
