/* Buffer objects: the same triangle and quad meshes made twice, with
 * rtcSetNewGeometryBuffer and with rtcNewBuffer / rtcNewSharedBuffer +
 * rtcSetGeometryBuffer (at a byte offset, the application's references
 * released before the data are even written, so that only the geometries
 * keep the buffers alive), must answer the same rays the same. Also
 * prints the error codes of a view that does not fit in its buffer and of
 * retain/release. Its output is the same under stock Embree and the shim
 * (tests/exports.rs). */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GRID 12
#define RAYS 2000

static int errors = 0;
static void on_error(void* user, enum RTCError code, const char* str) {
  (void)user; (void)str;
  printf("error %d\n", (int)code);
  errors++;
}

static uint32_t seed = 777;
static float rnd(void) {
  seed = seed * 1664525u + 1013904223u;
  return (float)(seed >> 8) / 16777216.0f;
}

static void vertex(int x, int y, float* p, int k) { /* a bumpy sheet */
  p[0] = -2 + 4.0f * x / GRID;
  p[1] = -2 + 4.0f * y / GRID;
  p[2] = 0.25f * sinf(1.7f * x) * cosf(1.1f * y) + (k ? 1.0f : 0.0f);
}

static const int NV = (GRID + 1) * (GRID + 1);

/* Fill `v` (stride floats) and the triangle or quad indices. */
static void fill(float* v, int stride, unsigned* ix, int quads, int k) {
  for (int y = 0; y <= GRID; y++)
    for (int x = 0; x <= GRID; x++) vertex(x, y, &v[stride * (y * (GRID + 1) + x)], k);
  for (int y = 0; y < GRID; y++)
    for (int x = 0; x < GRID; x++) {
      unsigned a = (unsigned)(y * (GRID + 1) + x), b = a + 1, c = a + GRID + 2, d = a + GRID + 1;
      int c0 = y * GRID + x;
      if (quads) {
        unsigned* q = &ix[4 * c0];
        q[0] = a; q[1] = b; q[2] = c; q[3] = d;
      } else {
        unsigned* t = &ix[6 * c0];
        t[0] = a; t[1] = b; t[2] = c; t[3] = a; t[4] = c; t[5] = d;
      }
    }
}

static RTCScene with_new_buffers(RTCDevice dev) {
  RTCScene s = rtcNewScene(dev);
  RTCGeometry t = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* v = rtcSetNewGeometryBuffer(t, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, NV);
  unsigned* ix = rtcSetNewGeometryBuffer(t, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12,
                                         2 * GRID * GRID);
  fill(v, 3, ix, 0, 0);
  rtcCommitGeometry(t);
  rtcAttachGeometry(s, t);
  rtcReleaseGeometry(t);
  RTCGeometry q = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_QUAD);
  v = rtcSetNewGeometryBuffer(q, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 16, NV);
  ix = rtcSetNewGeometryBuffer(q, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 16, GRID * GRID);
  fill(v, 4, ix, 1, 1);
  rtcCommitGeometry(q);
  rtcAttachGeometry(s, q);
  rtcReleaseGeometry(q);
  rtcCommitScene(s);
  return s;
}

static float shared_vertices[4 * (GRID + 1) * (GRID + 1) + 4];

static RTCScene with_buffer_objects(RTCDevice dev) {
  RTCScene s = rtcNewScene(dev);
  /* One buffer for the triangles' vertices and indices, at offsets. */
  size_t vbytes = 12 * (size_t)NV, ibytes = 12 * 2 * GRID * GRID, off = 64;
  RTCBuffer buf = rtcNewBuffer(dev, off + vbytes + 16 + ibytes);
  rtcRetainBuffer(buf); /* two references ... */
  rtcReleaseBuffer(buf); /* ... one left */
  char* data = rtcGetBufferData(buf);
  printf("buffer data %s\n", data ? "present" : "NULL");
  RTCGeometry t = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuffer(t, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, buf, off, 12, NV);
  rtcSetGeometryBuffer(t, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, buf, off + vbytes + 16, 12,
                       2 * GRID * GRID);
  printf("same data pointer %d\n",
         (char*)rtcGetGeometryBufferData(t, RTC_BUFFER_TYPE_VERTEX, 0) == data + off);
  /* The application's last reference goes: the geometry keeps the buffer. */
  rtcReleaseBuffer(buf);
  fill((float*)(data + off), 3, (unsigned*)(data + off + vbytes + 16), 0, 0);
  rtcCommitGeometry(t);
  rtcAttachGeometry(s, t);
  rtcReleaseGeometry(t);

  /* The quads: vertices in a shared buffer, indices in a new one. */
  RTCBuffer vb = rtcNewSharedBuffer(dev, shared_vertices, sizeof shared_vertices);
  printf("shared data is the application's %d\n", rtcGetBufferData(vb) == (void*)shared_vertices);
  RTCBuffer ib = rtcNewBuffer(dev, 16 * GRID * GRID);
  RTCGeometry q = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_QUAD);
  rtcSetGeometryBuffer(q, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vb, 0, 16, NV);
  rtcSetGeometryBuffer(q, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, ib, 0, 16, GRID * GRID);
  fill(shared_vertices, 4, rtcGetBufferData(ib), 1, 1);
  rtcReleaseBuffer(vb);
  rtcReleaseBuffer(ib);
  rtcCommitGeometry(q);
  rtcAttachGeometry(s, q);
  rtcReleaseGeometry(q);
  rtcCommitScene(s);
  return s;
}

int main(void) {
  RTCDevice dev = rtcNewDevice(NULL);
  rtcSetDeviceErrorFunction(dev, on_error, NULL);
  RTCScene a = with_new_buffers(dev);
  RTCScene b = with_buffer_objects(dev);
  printf("errors while building %d\n", errors);
  /* The scene's device, one more reference to it; the geometries by id. */
  RTCDevice d = rtcGetSceneDevice(b);
  printf("scene device is the device %d\n", d == dev);
  rtcReleaseDevice(d);
  printf("geometry 1 thread-safe lookup agrees %d\n",
         rtcGetGeometryThreadSafe(b, 1) == rtcGetGeometry(b, 1) && rtcGetGeometry(b, 1) != NULL);

  struct RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  int hits = 0, differ = 0, occ_differ = 0;
  for (int i = 0; i < RAYS; i++) {
    struct RTCRayHit r;
    memset(&r, 0, sizeof r);
    r.ray.org_x = -2.5f + 5 * rnd(); r.ray.org_y = -2.5f + 5 * rnd(); r.ray.org_z = -3;
    r.ray.dir_x = 0.4f * (rnd() - 0.5f); r.ray.dir_y = 0.4f * (rnd() - 0.5f); r.ray.dir_z = 1;
    r.ray.tfar = INFINITY; r.ray.mask = ~0u;
    r.hit.geomID = r.hit.primID = RTC_INVALID_GEOMETRY_ID;
    struct RTCRayHit ra = r, rb = r;
    rtcIntersect1(a, &ctx, &ra);
    rtcIntersect1(b, &ctx, &rb);
    hits += ra.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    differ += ra.hit.geomID != rb.hit.geomID || ra.hit.primID != rb.hit.primID ||
              memcmp(&ra.ray.tfar, &rb.ray.tfar, 4) != 0 || memcmp(&ra.hit.u, &rb.hit.u, 8) != 0;
    struct RTCRay oa = r.ray, ob = r.ray;
    oa.tfar = ob.tfar = 3.0f;
    rtcOccluded1(a, &ctx, &oa);
    rtcOccluded1(b, &ctx, &ob);
    occ_differ += (oa.tfar == -INFINITY) != (ob.tfar == -INFINITY);
  }
  printf("rays that hit: %s; rays answered differently: %d, occlusion: %d\n",
         hits > RAYS / 2 ? "most" : "few", differ, occ_differ);

  /* A view that does not fit in its buffer. */
  RTCBuffer small = rtcNewBuffer(dev, 100);
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, small, 0, 12, 100);
  printf("view too large: error %d\n", (int)rtcGetDeviceError(dev));
  rtcSetGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, small, 0, 12, 8);
  printf("view that fits: error %d\n", (int)rtcGetDeviceError(dev));
  rtcReleaseGeometry(g);
  rtcReleaseBuffer(small);
  rtcReleaseScene(a);
  rtcReleaseScene(b);
  rtcReleaseDevice(dev);
  return 0;
}
