/* The layouts the Rust definitions assert for themselves (librsa's
 * src/ffi/embree/abi.rs, re-exported by the shim's src/abi.rs), checked
 * against the real header: compiled (never run) by
 * tests/embree_programs.rs. */
#include <embree3/rtcore.h>
#include <stddef.h>

#define SAME(a, b) _Static_assert((a) == (b), #a " == " #b)
SAME(sizeof(struct RTCRay), 48);
SAME(_Alignof(struct RTCRay), 16);
SAME(offsetof(struct RTCRay, tnear), 12);
SAME(offsetof(struct RTCRay, time), 28);
SAME(offsetof(struct RTCRay, tfar), 32);
SAME(offsetof(struct RTCRay, mask), 36);
SAME(offsetof(struct RTCRay, flags), 44);
SAME(sizeof(struct RTCHit), 32);
SAME(_Alignof(struct RTCHit), 16);
SAME(offsetof(struct RTCHit, u), 12);
SAME(offsetof(struct RTCHit, primID), 20);
SAME(offsetof(struct RTCHit, geomID), 24);
SAME(offsetof(struct RTCHit, instID), 28);
SAME(sizeof(struct RTCRayHit), 80);
SAME(offsetof(struct RTCRayHit, hit), 48);
SAME(sizeof(struct RTCBounds), 32);
SAME(offsetof(struct RTCInterpolateArguments, P), 32);
SAME(offsetof(struct RTCInterpolateArguments, valueCount), 80);
SAME(sizeof(struct RTCInterpolateArguments), 88);
SAME(RTC_FORMAT_FLOAT16, 0x9010);
SAME(sizeof(struct RTCBoundsFunctionArguments), 24);
SAME(offsetof(struct RTCIntersectFunctionNArguments, rayhit), 32);
SAME(offsetof(struct RTCIntersectFunctionNArguments, geomID), 44);
SAME(sizeof(struct RTCIntersectFunctionNArguments), 48);
SAME(offsetof(struct RTCOccludedFunctionNArguments, ray), 32);
SAME(sizeof(struct RTCOccludedFunctionNArguments), 48);
SAME(RTC_GEOMETRY_TYPE_USER, 120);
SAME(sizeof(struct RTCIntersectContext), 24);
SAME(offsetof(struct RTCIntersectContext, filter), 8);
SAME(offsetof(struct RTCIntersectContext, instID), 16);
SAME(sizeof(struct RTCFilterFunctionNArguments), 48);
SAME(offsetof(struct RTCFilterFunctionNArguments, N), 40);
SAME(sizeof(enum RTCError), 4);
SAME(RTC_ERROR_INVALID_OPERATION, 3);
SAME(RTC_GEOMETRY_TYPE_QUAD, 1);
SAME(RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE, 2);
SAME(RTC_FORMAT_UINT3, 0x5003);
SAME(RTC_FORMAT_UINT4, 0x5004);
SAME(RTC_FORMAT_FLOAT, 0x9001);
SAME(RTC_FORMAT_FLOAT3, 0x9003);
SAME(RTC_FORMAT_FLOAT4, 0x9004);
SAME(RTC_SCENE_FLAG_ROBUST, 4);
SAME(RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION, 8);
SAME(RTC_INVALID_GEOMETRY_ID, 0xffffffffu);
SAME(RTC_MAX_INSTANCE_LEVEL_COUNT, 1);
SAME(RTC_DEVICE_PROPERTY_RAY_MASK_SUPPORTED, 64);
SAME(RTC_DEVICE_PROPERTY_QUAD_GEOMETRY_SUPPORTED, 97);
SAME(RTC_DEVICE_PROPERTY_TASKING_SYSTEM, 128);
SAME(sizeof(struct RTCLinearBounds), 64);
SAME(offsetof(struct RTCBuildArguments, bvh), 48);
SAME(sizeof(struct RTCBuildArguments), 136);
SAME(sizeof(struct RTCRay4), 192);
SAME(_Alignof(struct RTCRay4), 16);
SAME(sizeof(struct RTCHit4), 128);
SAME(sizeof(struct RTCRayHit4), 320);
SAME(offsetof(struct RTCRayHit4, hit), 192);
SAME(sizeof(struct RTCRay8), 384);
SAME(_Alignof(struct RTCRay8), 32);
SAME(sizeof(struct RTCHit8), 256);
SAME(sizeof(struct RTCRayHit8), 640);
SAME(offsetof(struct RTCRayHit8, hit), 384);
SAME(offsetof(struct RTCRay8, tfar), 8 * 32);
SAME(sizeof(struct RTCRay16), 768);
SAME(_Alignof(struct RTCRay16), 64);
SAME(sizeof(struct RTCHit16), 512);
SAME(sizeof(struct RTCRayHit16), 1280);
SAME(offsetof(struct RTCRayHit16, hit), 768);
SAME(offsetof(struct RTCHit16, geomID), 6 * 64);
SAME(offsetof(struct RTCHit4, instID), 7 * 16);
SAME(sizeof(struct RTCRayNp), 96);
SAME(offsetof(struct RTCRayNp, tfar), 64);
SAME(sizeof(struct RTCHitNp), 64);
SAME(offsetof(struct RTCHitNp, geomID), 48);
SAME(sizeof(struct RTCRayHitNp), 160);
SAME(offsetof(struct RTCRayHitNp, hit), 96);
