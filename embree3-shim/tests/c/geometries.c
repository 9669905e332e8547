/* The life of geometries in a scene, printed step by step so that the
 * output under the shim can be compared line for line with stock Embree's:
 * empty geometries (committed without buffers, or with buffers of zero
 * items), a geometry disabled and enabled again (which takes effect at the
 * scene's next commit), detached, released while attached, and a new
 * geometry attached in a detached one's place; rtcInterpolate on
 * triangles, quads and a vertex attribute; the errors along the way,
 * through the error callback and rtcGetDeviceError. With "churn" as
 * argument, also makes and deletes many geometries in one scene (the
 * shim's tables must not grow with them) and prints the peak resident
 * size. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void on_error(void* user, enum RTCError code, const char* msg) {
  (void)user;
  (void)msg;
  printf("error callback %d\n", (int)code);
}

static RTCDevice dev;

static void check(const char* what) {
  printf("%s: device error %d\n", what, (int)rtcGetDeviceError(dev));
}

/* One unit triangle in the plane z = z0, x, y in [x0, x0 + 1]. */
static RTCGeometry triangle(float x0, float z0) {
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* v = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                     3 * sizeof(float), 3);
  unsigned* i = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                        3 * sizeof(unsigned), 1);
  float p[9] = {x0, 0, z0, x0 + 1, 0, z0, x0, 1, z0};
  memcpy(v, p, sizeof p);
  i[0] = 0;
  i[1] = 1;
  i[2] = 2;
  rtcCommitGeometry(g);
  return g;
}

/* A ray down the z axis at (x, 0.25). */
static void shoot(RTCScene s, const char* what, float x) {
  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  struct RTCRayHit rh;
  memset(&rh, 0, sizeof rh);
  rh.ray.org_x = x;
  rh.ray.org_y = 0.25f;
  rh.ray.org_z = 10;
  rh.ray.dir_z = -1;
  rh.ray.tfar = INFINITY;
  rh.ray.mask = ~0u;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(s, &ctx, &rh);
  struct RTCRay r = rh.ray;
  r.tfar = INFINITY;
  rtcOccluded1(s, &ctx, &r);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
    printf("%s: miss, occluded %d\n", what, r.tfar == -INFINITY);
  else
    printf("%s: geomID %u primID %u t=%.3f, occluded %d\n", what, rh.hit.geomID,
           rh.hit.primID, rh.ray.tfar, r.tfar == -INFINITY);
}

static void bounds(RTCScene s, const char* what) {
  struct RTCBounds b;
  rtcGetSceneBounds(s, &b);
  printf("%s: bounds %.1f %.1f %.1f .. %.1f %.1f %.1f\n", what, b.lower_x, b.lower_y,
         b.lower_z, b.upper_x, b.upper_y, b.upper_z);
}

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

int main(int argc, char** argv) {
  dev = rtcNewDevice("threads=1");
  rtcSetDeviceErrorFunction(dev, on_error, NULL);
  RTCScene s = rtcNewScene(dev);

  /* Empty geometries: no buffers at all; buffers of zero items. */
  RTCGeometry none = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcCommitGeometry(none);
  check("triangles without buffers committed");
  RTCGeometry qnone = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_QUAD);
  rtcCommitGeometry(qnone);
  check("quads without buffers committed");
  RTCGeometry zero = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetNewGeometryBuffer(zero, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 0);
  rtcSetNewGeometryBuffer(zero, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, 0);
  rtcCommitGeometry(zero);
  check("triangles with zero items committed");
  RTCGeometry vonly = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_QUAD);
  rtcSetNewGeometryBuffer(vonly, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 4);
  rtcCommitGeometry(vonly);
  check("quads with vertices only committed");
  unsigned id_none = rtcAttachGeometry(s, none);
  unsigned id_qnone = rtcAttachGeometry(s, qnone);
  unsigned id_zero = rtcAttachGeometry(s, zero);
  unsigned id_vonly = rtcAttachGeometry(s, vonly);
  printf("empty ids %u %u %u %u\n", id_none, id_qnone, id_zero, id_vonly);
  rtcReleaseGeometry(none);
  rtcReleaseGeometry(qnone);
  rtcReleaseGeometry(zero);
  rtcReleaseGeometry(vonly);
  rtcCommitScene(s);
  check("scene of empty geometries committed");
  shoot(s, "empty scene", 0.25f);

  /* Two triangles, at x in [0, 1] (z = 0) and [2, 3] (z = 1). */
  RTCGeometry a = triangle(0, 0);
  RTCGeometry b = triangle(2, 1);
  unsigned ia = rtcAttachGeometry(s, a);
  unsigned ib = rtcAttachGeometry(s, b);
  printf("ids a %u b %u\n", ia, ib);
  rtcCommitScene(s);
  check("two triangles committed");
  shoot(s, "a", 0.25f);
  shoot(s, "b", 2.25f);
  bounds(s, "two triangles");

  /* Disabled: still hit until the scene is committed again. */
  rtcDisableGeometry(a);
  check("a disabled");
  shoot(s, "a disabled, not committed", 0.25f);
  rtcCommitScene(s);
  shoot(s, "a disabled, committed", 0.25f);
  shoot(s, "b with a disabled", 2.25f);
  bounds(s, "a disabled");
  rtcDisableGeometry(b);
  rtcCommitScene(s);
  shoot(s, "both disabled", 2.25f);
  rtcEnableGeometry(a);
  rtcEnableGeometry(b);
  rtcCommitScene(s);
  check("enabled again, committed");
  shoot(s, "a enabled", 0.25f);
  shoot(s, "b enabled", 2.25f);
  /* Disabling and enabling again before the commit changes nothing. */
  rtcDisableGeometry(a);
  rtcEnableGeometry(a);
  rtcCommitScene(s);
  shoot(s, "a disabled and enabled", 0.25f);

  /* Detached: the id is free, rtcGetGeometry fails on it. */
  rtcDetachGeometry(s, ia);
  check("a detached");
  rtcCommitScene(s);
  shoot(s, "a detached, committed", 0.25f);
  printf("rtcGetGeometry(a's id) %s\n", rtcGetGeometry(s, ia) ? "non-NULL" : "NULL");
  check("rtcGetGeometry(a's id)");
  rtcDetachGeometry(s, ia);
  check("a detached twice");
  /* The application's reference keeps a alive: attach it again. */
  unsigned ia2 = rtcAttachGeometry(s, a);
  printf("a attached again: id %u\n", ia2);
  rtcReleaseGeometry(a);
  rtcCommitScene(s);
  shoot(s, "a again", 0.25f);

  /* Released while attached: the scene holds it until detached. */
  rtcReleaseGeometry(b);
  rtcCommitScene(s);
  shoot(s, "b released, attached", 2.25f);
  rtcDetachGeometry(s, ib);
  rtcCommitScene(s);
  shoot(s, "b detached", 2.25f);
  bounds(s, "b detached");
  RTCGeometry c = triangle(2, 3);
  unsigned ic = rtcAttachGeometry(s, c);
  rtcReleaseGeometry(c);
  printf("c in b's place: id %u\n", ic);
  rtcCommitScene(s);
  shoot(s, "c", 2.25f);
  check("end");

  /* rtcInterpolate on a quad's vertices and a 5-float attribute, in both
   * of its halves, and on a triangle. */
  RTCGeometry q = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_QUAD);
  rtcSetGeometryVertexAttributeCount(q, 1);
  float qv[12] = {0, 0, 0, 2, 0, 0, 2, 3, 1, 0, 3, 0};
  float qa[20];
  for (int k = 0; k < 20; k++) qa[k] = (float)(k * k % 7) - 0.5f * k;
  unsigned qi[4] = {0, 1, 2, 3};
  rtcSetSharedGeometryBuffer(q, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, qv, 0, 12, 4);
  rtcSetSharedGeometryBuffer(q, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, qi, 0, 16, 1);
  rtcSetSharedGeometryBuffer(q, RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE, 0, RTC_FORMAT_FLOAT5, qa, 0,
                             20, 4);
  rtcCommitGeometry(q);
  check("quad with a 5-float attribute");
  RTCGeometry t = triangle(1, 2);
  float uv[3][2] = {{0.3f, 0.2f}, {0.8f, 0.7f}, {0.5f, 0.5f}};
  for (int k = 0; k < 3; k++) {
    for (int which = 0; which < 3; which++) {
      float P[5], du[5], dv[5];
      RTCGeometry g = which == 2 ? t : q;
      enum RTCBufferType bt = which == 1 ? RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE : RTC_BUFFER_TYPE_VERTEX;
      unsigned n = which == 1 ? 5 : 3;
      rtcInterpolate1(g, 0, uv[k][0], uv[k][1], bt, 0, P, du, dv, n);
      printf("interpolate %s at %.1f %.1f:", which == 2 ? "triangle" : which ? "attribute" : "quad",
             uv[k][0], uv[k][1]);
      for (unsigned j = 0; j < n; j++) printf(" %.3f/%.3f/%.3f", P[j], du[j], dv[j]);
      printf("\n");
    }
  }
  check("interpolated");
  rtcReleaseGeometry(q);
  rtcReleaseGeometry(t);

  if (argc > 1 && strcmp(argv[1], "churn") == 0) {
    /* Many geometries made, attached, committed, detached and released. */
    long before = 0;
    for (int i = 0; i < 20000; i++) {
      RTCGeometry g = triangle((float)(i % 100), 5);
      unsigned got = rtcAttachGeometry(s, g);
      rtcReleaseGeometry(g);
      if (i % 50 == 0) rtcCommitScene(s);
      rtcDetachGeometry(s, got);
      if (i == 1000) before = peak_kb();
    }
    rtcCommitScene(s);
    shoot(s, "after churn", 2.25f);
    check("churn");
    fprintf(stderr, "peak %ld kB after 1000, %ld kB after 20000\n", before, peak_kb());
  }
  rtcReleaseScene(s);
  rtcReleaseDevice(dev);
  return 0;
}
