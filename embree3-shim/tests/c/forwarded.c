/* Scenes that swap mode does not implement, beside one it does, as a
 * program would mix them: a triangle scene (native), points (sphere
 * points), an instance of the triangle scene, a triangle with motion blur,
 * and a user geometry beside points whose intersect callback calls
 * rtcFilterIntersection into a geometry filter. Prints every answer, and
 * the device error after each stage; tests/exports.rs runs it on stock
 * Embree and under the shim and compares. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static RTCDevice dev;
static int filter_calls;

static void on_error(void* user, enum RTCError code, const char* str) {
  (void)user;
  printf("error %d: %s\n", (int)code, str ? str : "");
}

static RTCScene triangle_scene(void) {
  RTCScene s = rtcNewScene(dev);
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* v = (float*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                             12, 3);
  unsigned* ix = (unsigned*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0,
                                                    RTC_FORMAT_UINT3, 12, 1);
  float tri[9] = {-1, -1, 5, 1, -1, 5, 0, 1, 5};
  memcpy(v, tri, sizeof tri);
  ix[0] = 0; ix[1] = 1; ix[2] = 2;
  rtcCommitGeometry(g);
  rtcAttachGeometry(s, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(s);
  return s;
}

static RTCGeometry points(float x, float y, float z, float r) {
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  float* p = (float*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                             16, 1);
  if (!p) return g; /* the fallback off: an error, the program runs on */
  p[0] = x; p[1] = y; p[2] = z; p[3] = r;
  rtcCommitGeometry(g);
  return g;
}

static void shoot(const char* what, RTCScene s, float ox, float oy, float time) {
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  struct RTCRayHit rh;
  memset(&rh, 0, sizeof rh);
  rh.ray.org_x = ox; rh.ray.org_y = oy; rh.ray.org_z = 0;
  rh.ray.dir_x = 0; rh.ray.dir_y = 0; rh.ray.dir_z = 1;
  rh.ray.tnear = 0; rh.ray.tfar = INFINITY; rh.ray.mask = 0xFFFFFFFF;
  rh.ray.time = time;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(s, &ctx, &rh);
  struct RTCRay r = rh.ray;
  r.tfar = INFINITY;
  rtcOccluded1(s, &ctx, &r);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
    printf("%s (%g, %g) t=%g: miss, occluded=%d\n", what, ox, oy, time, r.tfar < 0);
  else
    printf("%s (%g, %g) t=%g: geomID %u primID %u instID %d t %.4f, occluded=%d\n", what, ox,
           oy, time, rh.hit.geomID, rh.hit.primID, (int)rh.hit.instID[0], rh.ray.tfar,
           r.tfar < 0);
}

static void after(const char* what) {
  printf("after %s: device error %d\n", what, (int)rtcGetDeviceError(dev));
}

static void bounds(const struct RTCBoundsFunctionArguments* a) {
  struct RTCBounds* b = a->bounds_o;
  b->lower_x = 2; b->lower_y = -1; b->lower_z = 7;
  b->upper_x = 4; b->upper_y = 1; b->upper_z = 7;
}

/* A square at z = 7 over x in [2, 4]: reported through the filters. */
static void intersect(const struct RTCIntersectFunctionNArguments* a) {
  if (!a->valid[0]) return;
  struct RTCRayHit* rh = (struct RTCRayHit*)a->rayhit;
  if (rh->ray.dir_z <= 0) return;
  float t = (7 - rh->ray.org_z) / rh->ray.dir_z;
  float x = rh->ray.org_x + t * rh->ray.dir_x, y = rh->ray.org_y + t * rh->ray.dir_y;
  if (t < rh->ray.tnear || t > rh->ray.tfar || x < 2 || x > 4 || y < -1 || y > 1) return;
  struct RTCHit h;
  memset(&h, 0, sizeof h);
  h.Ng_z = -1; h.u = 0.5f; h.v = 0.5f;
  h.primID = a->primID; h.geomID = a->geomID;
  h.instID[0] = RTC_INVALID_GEOMETRY_ID;
  int valid = -1;
  float old = rh->ray.tfar;
  rh->ray.tfar = t;
  struct RTCFilterFunctionNArguments f;
  f.valid = &valid;
  f.geometryUserPtr = a->geometryUserPtr;
  f.context = a->context;
  f.ray = (struct RTCRayN*)&rh->ray;
  f.hit = (struct RTCHitN*)&h;
  f.N = 1;
  rtcFilterIntersection(a, &f);
  if (valid) rh->hit = h;
  else rh->ray.tfar = old;
}

static void occluded(const struct RTCOccludedFunctionNArguments* a) {
  if (!a->valid[0]) return;
  struct RTCRay* r = (struct RTCRay*)a->ray;
  float t = (7 - r->org_z) / r->dir_z;
  float x = r->org_x + t * r->dir_x;
  if (t >= r->tnear && t <= r->tfar && x >= 2 && x <= 4) r->tfar = -INFINITY;
}

static void filter(const struct RTCFilterFunctionNArguments* a) {
  filter_calls++;
  struct RTCHit* h = (struct RTCHit*)a->hit;
  /* Rejects the user geometry's hits for x > 3.5. */
  struct RTCRay* r = (struct RTCRay*)a->ray;
  if (h->geomID == 1 && r->org_x > 3.5f) a->valid[0] = 0;
}

int main(void) {
  dev = rtcNewDevice(NULL);
  rtcSetDeviceErrorFunction(dev, on_error, NULL);

  RTCScene tris = triangle_scene();
  shoot("triangles", tris, 0, 0, 0);
  shoot("triangles", tris, 3, 0, 0);
  after("triangles");

  RTCScene pts = rtcNewScene(dev);
  RTCGeometry p = points(0, 0, 10, 1);
  rtcAttachGeometry(pts, p);
  rtcReleaseGeometry(p);
  rtcCommitScene(pts);
  shoot("points", pts, 0, 0, 0);
  shoot("points", pts, 0, 0.5f, 0);
  shoot("points", pts, 2, 0, 0);
  struct RTCBounds b;
  rtcGetSceneBounds(pts, &b);
  printf("points bounds %.2f %.2f %.2f %.2f %.2f %.2f\n", b.lower_x, b.lower_y, b.lower_z,
         b.upper_x, b.upper_y, b.upper_z);
  after("points");

  RTCScene top = rtcNewScene(dev);
  RTCGeometry inst = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(inst, tris);
  float xfm[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 10, 0, 0};
  rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  rtcCommitGeometry(inst);
  rtcAttachGeometryByID(top, inst, 3);
  rtcReleaseGeometry(inst);
  RTCGeometry p2 = points(0, 0, 20, 1);
  rtcAttachGeometry(top, p2);
  rtcReleaseGeometry(p2);
  rtcCommitScene(top);
  shoot("instance", top, 10, 0, 0);
  shoot("instance", top, 0, 0, 0);
  shoot("instance", top, 5, 0, 0);
  after("instance");

  RTCScene mb = rtcNewScene(dev);
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryTimeStepCount(g, 2);
  for (unsigned slot = 0; slot < 2; slot++) {
    float* v = (float*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, slot,
                                               RTC_FORMAT_FLOAT3, 12, 3);
    if (!v) continue;
    float dx = slot ? 4.0f : 0.0f;
    float tri[9] = {-1 + dx, -1, 5, 1 + dx, -1, 5, dx, 1, 5};
    memcpy(v, tri, sizeof tri);
  }
  unsigned* ix = (unsigned*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0,
                                                    RTC_FORMAT_UINT3, 12, 1);
  ix[0] = 0; ix[1] = 1; ix[2] = 2;
  rtcCommitGeometry(g);
  rtcAttachGeometry(mb, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(mb);
  shoot("motion blur", mb, 0, 0, 0);
  shoot("motion blur", mb, 0, 0, 1);
  shoot("motion blur", mb, 4, 0, 1);
  shoot("motion blur", mb, 2, 0, 0.5f);
  after("motion blur");

  RTCScene mixed = rtcNewScene(dev);
  RTCGeometry p3 = points(-3, 0, 10, 1);
  rtcAttachGeometry(mixed, p3);
  rtcReleaseGeometry(p3);
  RTCGeometry u = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(u, 1);
  rtcSetGeometryBoundsFunction(u, bounds, NULL);
  rtcSetGeometryIntersectFunction(u, intersect);
  rtcSetGeometryOccludedFunction(u, occluded);
  rtcSetGeometryIntersectFilterFunction(u, filter);
  rtcCommitGeometry(u);
  rtcAttachGeometry(mixed, u);
  rtcReleaseGeometry(u);
  rtcCommitScene(mixed);
  shoot("user beside points", mixed, -3, 0, 0);
  shoot("user beside points", mixed, 3, 0, 0);
  shoot("user beside points", mixed, 3.8f, 0, 0);
  shoot("user beside points", mixed, 0, 0, 0);
  printf("filter calls %d\n", filter_calls);
  after("user beside points");

  /* Robust triangles of size 1e15: beyond single precision for librsa's
   * watertight test, answered by Embree's robust one. */
  RTCScene big = rtcNewScene(dev);
  rtcSetSceneFlags(big, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry bg = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* bv = (float*)rtcSetNewGeometryBuffer(bg, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                              12, 3);
  unsigned* bi = (unsigned*)rtcSetNewGeometryBuffer(bg, RTC_BUFFER_TYPE_INDEX, 0,
                                                    RTC_FORMAT_UINT3, 12, 1);
  float btri[9] = {-1e15f, -1e15f, 5e15f, 1e15f, -1e15f, 5e15f, 0, 1e15f, 5e15f};
  memcpy(bv, btri, sizeof btri);
  bi[0] = 0; bi[1] = 1; bi[2] = 2;
  rtcCommitGeometry(bg);
  rtcAttachGeometry(big, bg);
  rtcReleaseGeometry(bg);
  rtcCommitScene(big);
  shoot("robust 1e15", big, 0, 0, 0);
  after("robust 1e15");
  rtcReleaseScene(big);

  /* The native scene still answers after the others. */
  shoot("triangles again", tris, 0, 0, 0);
  after("all");

  rtcReleaseScene(mixed);
  rtcReleaseScene(mb);
  rtcReleaseScene(top);
  rtcReleaseScene(pts);
  rtcReleaseScene(tris);
  rtcReleaseDevice(dev);
  printf("done\n");
  return 0;
}
