#include "sim/lidar/ray_caster.hpp"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace muitare::sim {

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
};

RayCaster::RayCaster(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  // One build thread: a deterministic BVH (the same hits bit for bit run after run).
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) throw std::runtime_error("embree: cannot create device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  if (!mesh.triangles.empty()) {
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.vertices.size()));
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      v[3 * i] = mesh.vertices[i].x();
      v[3 * i + 1] = mesh.vertices[i].y();
      v[3 * i + 2] = mesh.vertices[i].z();
    }
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), mesh.triangles.size()));
    for (size_t i = 0; i < mesh.triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) idx[3 * i + k] = mesh.triangles[i][k];
    rtcCommitGeometry(geom);
    rtcAttachGeometry(impl_->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE) throw std::runtime_error("embree: scene build failed");
}

RayCaster::~RayCaster() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

namespace {
void fill_ray(RTCRayHit& rh, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min, float t_max) {
  rh.ray.org_x = o.x();
  rh.ray.org_y = o.y();
  rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x();
  rh.ray.dir_y = d.y();
  rh.ray.dir_z = d.z();
  rh.ray.tnear = t_min;
  rh.ray.tfar = t_max;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.time = 0;
  rh.ray.flags = 0;
  rh.ray.id = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}
}  // namespace

RayHit RayCaster::cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
                       float t_max) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  fill_ray(rh, origin, direction, t_min, t_max);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  RayHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  out.hit = true;
  out.distance = rh.ray.tfar;
  // Embree's Ng = e1 x e2 with e1 = v0 - v1, e2 = v2 - v0: that is (v1-v0)x(v2-v0), the CCW normal.
  out.normal = Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
  return out;
}

void RayCaster::cast_distances(const Eigen::Vector3f& origin, const Eigen::Vector3f* directions, int count,
                               float t_min, float t_max, float* distances) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // a lidar column: one origin, neighbouring directions
  // Packets of 16 (a VLP-16 column is exactly one packet).
  for (int base = 0; base < count; base += 16) {
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    for (int k = 0; k < 16; ++k) {
      const int i = base + k;
      valid[k] = i < count ? -1 : 0;
      const Eigen::Vector3f& d = directions[i < count ? i : base];
      rh.ray.org_x[k] = origin.x();
      rh.ray.org_y[k] = origin.y();
      rh.ray.org_z[k] = origin.z();
      rh.ray.dir_x[k] = d.x();
      rh.ray.dir_y[k] = d.y();
      rh.ray.dir_z[k] = d.z();
      rh.ray.tnear[k] = t_min;
      rh.ray.tfar[k] = t_max;
      rh.ray.mask[k] = 0xFFFFFFFFu;
      rh.ray.time[k] = 0;
      rh.ray.flags[k] = 0;
      rh.ray.id[k] = k;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, impl_->scene, &ctx, &rh);
    for (int k = 0; k < 16 && base + k < count; ++k)
      distances[base + k] = rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID ? -1.0f : rh.ray.tfar[k];
  }
}

}  // namespace muitare::sim
