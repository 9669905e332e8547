// C++ exceptions thrown from an application's filter functions: Embree's
// query functions catch them, report them to the device's error callback
// and return; the program goes on. The shim must do the same.
#include <embree3/rtcore.h>

#include <cstdio>
#include <cstring>
#include <new>
#include <stdexcept>

static int errors = 0;
static RTCError last = RTC_ERROR_NONE;
static char message[256];
static int calls = 0;

static void on_error(void *, RTCError code, const char *str) {
    errors++;
    last = code;
    std::snprintf(message, sizeof message, "%s", str ? str : "");
}

// Throws on its second, third and fourth call, in three ways.
static void filter(const RTCFilterFunctionNArguments *) {
    calls++;
    if (calls == 2)
        throw std::runtime_error("filter says no");
    if (calls == 3)
        throw std::bad_alloc();
    if (calls == 4)
        throw 42;
}

int main() {
    RTCDevice d = rtcNewDevice(nullptr);
    rtcSetDeviceErrorFunction(d, on_error, nullptr);
    RTCScene s = rtcNewScene(d);
    RTCGeometry g = rtcNewGeometry(d, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *v = (float *)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                3 * sizeof(float), 3);
    const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    std::memcpy(v, xyz, sizeof xyz);
    unsigned *i = (unsigned *)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                      3 * sizeof(unsigned), 1);
    i[0] = 0;
    i[1] = 1;
    i[2] = 2;
    rtcSetGeometryIntersectFilterFunction(g, filter);
    rtcSetGeometryOccludedFilterFunction(g, filter);
    rtcCommitGeometry(g);
    rtcAttachGeometry(s, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(s);
    for (int q = 0; q < 6; q++) {
        RTCIntersectContext c;
        rtcInitIntersectContext(&c);
        RTCRayHit rh;
        rh.ray.org_x = 0.25f;
        rh.ray.org_y = 0.25f;
        rh.ray.org_z = -1.0f;
        rh.ray.dir_x = 0.0f;
        rh.ray.dir_y = 0.0f;
        rh.ray.dir_z = 1.0f;
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = 1e30f;
        rh.ray.mask = 0xFFFFFFFF;
        rh.ray.time = 0.0f;
        rh.ray.flags = 0;
        rh.ray.id = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        errors = 0;
        last = RTC_ERROR_NONE;
        message[0] = 0;
        if (q < 4)
            rtcIntersect1(s, &c, &rh);
        else
            rtcOccluded1(s, &c, &rh.ray);
        std::printf("query %d: errors %d, code %d, says 'filter says no': %s\n", q, errors, (int)last,
                    std::strstr(message, "filter says no") ? "yes" : "no");
        if (q == 0 || q >= 4)
            std::printf("query %d: answered %s\n", q,
                        q == 0 ? (rh.hit.geomID == 0 ? "hit" : "miss")
                               : (rh.ray.tfar < 0 ? "blocked" : "open"));
    }
    rtcReleaseScene(s);
    rtcReleaseDevice(d);
    std::printf("survived\n");
    return 0;
}
