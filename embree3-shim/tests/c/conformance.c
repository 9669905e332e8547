/* Prints what Embree answers for a small scene: hits (geomID, primID, u,
 * v, Ng, tfar) of a triangle mesh (two triangles sharing an edge, vertex
 * stride 16, shared buffers) and a quad mesh (new buffers, stride 12),
 * occlusion, masks, a filter function, the stream forms, scene bounds and
 * error codes. Run under stock Embree and under the shim, the outputs are
 * compared by tests/conformance.rs. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void on_error(void* user, enum RTCError code, const char* str) {
  (void)user;
  printf("error %d: %s\n", (int)code, str ? str : "");
}

static float plane[4 * 4] = {-1, 0, -1, 0, 1, 0, -1, 0, 1, 0, 1, 0, -1, 0, 1, 0};
static unsigned plane_idx[6] = {0, 1, 2, 0, 2, 3};

static int rejects = 0;
static void reject_geom1(const struct RTCFilterFunctionNArguments* args) {
  struct RTCHit* h = (struct RTCHit*)args->hit;
  if (h->primID == 0) { args->valid[0] = 0; rejects++; }
}

static void shoot(RTCScene scene, float ox, float oy, float oz, float dx, float dy, float dz,
                  unsigned mask) {
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  struct RTCRayHit rh;
  memset(&rh, 0, sizeof rh);
  rh.ray.org_x = ox; rh.ray.org_y = oy; rh.ray.org_z = oz;
  rh.ray.dir_x = dx; rh.ray.dir_y = dy; rh.ray.dir_z = dz;
  rh.ray.tnear = 0; rh.ray.tfar = INFINITY; rh.ray.mask = mask;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
    printf("miss tfar=%g\n", rh.ray.tfar);
  } else {
    printf("hit g%u p%u u=%.4f v=%.4f Ng=(%.4f %.4f %.4f) t=%.4f inst=%d\n", rh.hit.geomID,
           rh.hit.primID, rh.hit.u, rh.hit.v, rh.hit.Ng_x + 0.0f, rh.hit.Ng_y + 0.0f, rh.hit.Ng_z + 0.0f,
           rh.ray.tfar, (int)rh.hit.instID[0]);
  }
  struct RTCRay r = rh.ray;
  r.tfar = INFINITY;
  rtcOccluded1(scene, &ctx, &r);
  printf("  occluded=%d\n", r.tfar == -INFINITY);
}

int main(void) {
  RTCDevice dev = rtcNewDevice("threads=1");
  rtcSetDeviceErrorFunction(dev, on_error, NULL);
  RTCScene scene = rtcNewScene(dev);

  RTCGeometry tri = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(tri, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, plane, 0, 16, 4);
  rtcSetSharedGeometryBuffer(tri, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, plane_idx, 0, 12, 2);
  rtcCommitGeometry(tri);
  unsigned gtri = rtcAttachGeometry(scene, tri);
  rtcReleaseGeometry(tri);

  RTCGeometry quad = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_QUAD);
  float* v = rtcSetNewGeometryBuffer(quad, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 4);
  float qv[12] = {-1, 1, 2, 1, 1, 2, 1, 3, 2, -1, 3, 2};
  memcpy(v, qv, sizeof qv);
  unsigned* qi = rtcSetNewGeometryBuffer(quad, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 16, 1);
  qi[0] = 0; qi[1] = 1; qi[2] = 2; qi[3] = 3;
  rtcSetGeometryMask(quad, 2);
  rtcCommitGeometry(quad);
  unsigned gquad = rtcAttachGeometry(scene, quad);
  printf("ids %u %u user=%p\n", gtri, gquad, rtcGetGeometryUserData(quad));
  rtcCommitScene(scene);

  struct RTCBounds b;
  rtcGetSceneBounds(scene, &b);
  printf("bounds %g %g %g  %g %g %g\n", b.lower_x, b.lower_y, b.lower_z, b.upper_x, b.upper_y,
         b.upper_z);

  /* the plane from above and below, its triangles, the quad's two halves */
  shoot(scene, 0.5f, 1, -0.2f, 0, -1, 0, ~0u);
  shoot(scene, -0.5f, 1, 0.2f, 0, -1, 0, ~0u);
  shoot(scene, -0.5f, -1, 0.2f, 0, 1, 0, ~0u);
  shoot(scene, -0.5f, 1.5f, -1, 0, 0, 1, ~0u);
  shoot(scene, 0.6f, 2.7f, -1, 0, 0, 1, ~0u);
  shoot(scene, 0.2f, 1.2f, 5, 0, 0, -1, ~0u);
  /* on the shared edge of the plane's two triangles */
  shoot(scene, 0.25f, 1, 0.25f, 0, -1, 0, ~0u);
  shoot(scene, -0.5f, 1, -0.5f, 0.01f, -1, 0.01f, ~0u);
  /* masks: the quad has mask 2 */
  shoot(scene, 0.6f, 2.7f, -1, 0, 0, 1, 1);
  shoot(scene, 0.6f, 2.7f, -1, 0, 0, 1, 2);
  shoot(scene, 0.5f, 1, -0.2f, 0, -1, 0, 0);
  shoot(scene, 10, 10, 10, 0, 1, 0, ~0u);

  /* a filter function rejecting primID 0 of the quad geometry */
  rtcSetGeometryIntersectFilterFunction(quad, reject_geom1);
  rtcSetGeometryOccludedFilterFunction(quad, reject_geom1);
  rtcCommitGeometry(quad);
  rtcCommitScene(scene);
  shoot(scene, 0.6f, 2.7f, -1, 0, 0, 1, ~0u);
  printf("rejected %d\n", rejects > 0);

  /* streams */
  struct RTCRayHit rhs[3];
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  memset(rhs, 0, sizeof rhs);
  for (int i = 0; i < 3; i++) {
    rhs[i].ray.org_x = -0.9f + 0.8f * i; rhs[i].ray.org_y = 1; rhs[i].ray.org_z = 0.1f;
    rhs[i].ray.dir_y = -1; rhs[i].ray.tfar = INFINITY; rhs[i].ray.mask = ~0u;
    rhs[i].hit.geomID = RTC_INVALID_GEOMETRY_ID;
  }
  rhs[2].ray.dir_y = 1;
  rtcIntersect1M(scene, &ctx, rhs, 3, sizeof rhs[0]);
  for (int i = 0; i < 3; i++)
    printf("stream %d: g%d p%d t=%.4f\n", i, (int)rhs[i].hit.geomID, (int)rhs[i].hit.primID,
           rhs[i].ray.tfar);
  struct RTCRay rays[3];
  for (int i = 0; i < 3; i++) rays[i] = rhs[i].ray, rays[i].tfar = INFINITY;
  rtcOccluded1M(scene, &ctx, rays, 3, sizeof rays[0]);
  for (int i = 0; i < 3; i++) printf("stream occluded %d: %d\n", i, rays[i].tfar == -INFINITY);

  /* detach: the plane goes after the next commit */
  rtcDetachGeometry(scene, gtri);
  rtcCommitScene(scene);
  shoot(scene, 0.5f, 1, -0.2f, 0, -1, 0, ~0u);
  printf("device error %d\n", (int)rtcGetDeviceError(dev));

  if (getenv("CONF_UNSUPPORTED")) {
    float xfm[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    rtcSetGeometryTransform(quad, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    printf("after unsupported: device error %d\n", (int)rtcGetDeviceError(dev));
  }
  rtcReleaseGeometry(quad);
  rtcReleaseScene(scene);
  rtcReleaseDevice(dev);
  printf("done\n");
  return 0;
}
