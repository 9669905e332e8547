/* Calls Embree 3 functions that the shim's swap mode does not provide
 * (and rtcInterpolateN, which it answers through Embree), on
 * a committed triangle scene, and prints what the error callback and
 * rtcGetDeviceError say after each: tests/exports.rs checks that every one
 * names itself and leaves an error code, and that the program runs on
 * (rays are still answered afterwards). */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static void on_error(void* user, enum RTCError code, const char* str) {
  (void)user;
  printf("error %d: %s\n", (int)code, str ? str : "");
}

static bool query_func(struct RTCPointQueryFunctionArguments* args) {
  (void)args;
  return false;
}

static void collide(void* user, struct RTCCollision* c, unsigned n) {
  (void)user; (void)c; (void)n;
}

static RTCDevice dev;

static void after(const char* name) {
  printf("after %s: device error %d, thread error %d\n", name, (int)rtcGetDeviceError(dev),
         (int)rtcGetDeviceError(NULL));
}

int main(void) {
  dev = rtcNewDevice(NULL);
  rtcSetDeviceErrorFunction(dev, on_error, NULL);
  RTCScene scene = rtcNewScene(dev);
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* v = (float*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                             12, 3);
  unsigned* ix = (unsigned*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0,
                                                    RTC_FORMAT_UINT3, 12, 1);
  float tri[9] = {-1, -1, 0, 1, -1, 0, 0, 1, 0};
  memcpy(v, tri, sizeof tri);
  ix[0] = 0; ix[1] = 1; ix[2] = 2;
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcCommitScene(scene);

  rtcSetGeometryTessellationRate(g, 2.0f);
  after("rtcSetGeometryTessellationRate");

  RTCBVH bvh = rtcNewBVH(dev);
  after("rtcNewBVH");
  struct RTCBuildArguments args = rtcDefaultBuildArguments();
  args.bvh = bvh;
  void* root = rtcBuildBVH(&args);
  printf("rtcBuildBVH returned %s\n", root ? "a root" : "NULL");
  after("rtcBuildBVH");
  rtcReleaseBVH(bvh);

  struct RTCPointQuery q = {0, 0, 0, 0, 1};
  struct RTCPointQueryContext qc;
  rtcInitPointQueryContext(&qc);
  bool changed = rtcPointQuery(scene, &q, &qc, query_func, NULL);
  printf("rtcPointQuery returned %d\n", (int)changed);
  after("rtcPointQuery");

  rtcCollide(scene, scene, collide, NULL);
  after("rtcCollide");

  rtcSetGeometryUserPrimitiveCount(g, 4);
  after("rtcSetGeometryUserPrimitiveCount");

  float P[3];
  unsigned prim = 0;
  float u = 0.25f, w = 0.25f;
  int valid = -1;
  struct RTCInterpolateNArguments ia;
  memset(&ia, 0, sizeof ia);
  ia.geometry = g; ia.valid = &valid; ia.primIDs = &prim; ia.u = &u; ia.v = &w; ia.N = 1;
  ia.bufferType = RTC_BUFFER_TYPE_VERTEX; ia.P = P; ia.valueCount = 3;
  rtcInterpolateN(&ia);
  printf("rtcInterpolateN P %.3f %.3f %.3f\n", P[0], P[1], P[2]);
  after("rtcInterpolateN");

  RTCGeometry user = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
  printf("rtcNewGeometry(RTC_GEOMETRY_TYPE_USER) returned %s\n", user ? "a geometry" : "NULL");
  after("rtcNewGeometry");

  /* Only valid inside a user geometry's callback: no device to report to. */
  rtcFilterIntersection(NULL, NULL);
  after("rtcFilterIntersection");

  struct RTCRayHit rh;
  memset(&rh, 0, sizeof rh);
  rh.ray.org_z = -1; rh.ray.dir_z = 1; rh.ray.tfar = INFINITY; rh.ray.mask = ~0u;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(scene, &ctx, &rh);
  printf("still answering: geomID %u t=%.3f\n", rh.hit.geomID, rh.ray.tfar);
  rtcReleaseGeometry(g);
  rtcReleaseScene(scene);
  rtcReleaseDevice(dev);
  return 0;
}
