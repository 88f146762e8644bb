#include "raygrasp/grasping/grasp.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {
namespace {

std::string vecStr(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os.precision(17);
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

}  // namespace

constexpr double kMaxCoordinate_m = 1e6;

std::string frictionError(double mu) {
  if (std::isfinite(mu) && mu > 0.0 && mu <= kMaxFriction) return "";
  std::ostringstream os;
  os << "friction must be a finite number in (0, 1e6], found " << mu;
  return os.str();
}

Grasp validatedGrasp(Grasp grasp, int max_contacts) {
  const int n = static_cast<int>(grasp.contacts.size());
  if (n < 2 || n > max_contacts) {
    throw InputError("expected 2.." + std::to_string(max_contacts) + " contacts, found " + std::to_string(n));
  }
  // Above ~1e15 the cone edges n + mu t lose n entirely and Q1 reads a force-closure grasp as 0.
  if (const std::string e = frictionError(grasp.friction); !e.empty()) throw InputError(e);
  if (!std::isfinite(grasp.torque_scale) || !(grasp.torque_scale > 0.0)) {
    std::ostringstream os;
    os << "torque_scale must be a finite number > 0, found " << grasp.torque_scale;
    throw InputError(os.str());
  }
  if (!grasp.torque_origin.allFinite()) {
    throw InputError("torque_origin must be finite, found " + vecStr(grasp.torque_origin));
  }
  for (int i = 0; i < n; ++i) {
    Contact& c = grasp.contacts[i];
    if (!c.position.allFinite()) {
      throw InputError("contact " + std::to_string(i) + " position must be finite, found " + vecStr(c.position));
    }
    // Same bound as mesh coordinates: beyond it products like lambda (p - c) x f overflow or lose
    // all precision, and no real object is that large.
    if (c.position.cwiseAbs().maxCoeff() > kMaxCoordinate_m || grasp.torque_origin.cwiseAbs().maxCoeff() > kMaxCoordinate_m ||
        !(grasp.torque_scale * (c.position - grasp.torque_origin).norm() <= kMaxCoordinate_m)) {
      throw InputError("contact " + std::to_string(i) + " position " + vecStr(c.position) +
                       " is absurdly large (expected metres below 1e6 and torque_scale * |p - torque_origin| <= 1e6)");
    }
    const double len = c.normal.allFinite() ? c.normal.norm() : 0.0;
    if (!c.normal.allFinite() || !(len > 1e-12) || !std::isfinite(len)) {
      throw InputError("contact " + std::to_string(i) + " normal must be a finite non-zero vector, found " +
                       vecStr(c.normal));
    }
    c.normal /= len;
  }
  return grasp;
}

}  // namespace raygrasp
