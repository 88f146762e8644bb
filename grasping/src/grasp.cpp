#include "raygrasp/grasping/grasp.hpp"

#include <cctype>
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

void checkTorsion(double gamma, double lambda, const std::string& what) {
  if (!std::isfinite(gamma) || gamma < 0.0) {
    std::ostringstream os;
    os << what << " must be a finite number >= 0 (metres), found " << gamma;
    throw InputError(os.str());
  }
  // Same bound as lambda |p - c|: the torsion wrench lambda gamma n sits beside lambda (p - c) x f.
  if (!(lambda * gamma <= 1e6)) {
    std::ostringstream os;
    os << what << " " << gamma << " is absurdly large (expected torque_scale * torsional_friction <= 1e6)";
    throw InputError(os.str());
  }
}

}  // namespace

const char* contactModelName(ContactModel m) { return m == ContactModel::Soft ? "soft" : "point"; }

ContactModel parseContactModel(const std::string& name, const std::string& what) {
  std::string s = name;
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (s == "point") return ContactModel::Point;
  if (s == "soft") return ContactModel::Soft;
  throw InputError(what + ": unknown contact model '" + name + "' (expected point or soft)");
}

double contactTorsionalFriction_m(const Grasp& grasp, int i) {
  const Contact& c = grasp.contacts[static_cast<size_t>(i)];
  if (c.model.value_or(grasp.contact_model) != ContactModel::Soft) return 0.0;
  return c.torsional_friction_m.value_or(grasp.torsional_friction_m);
}

bool hasSoftContact(const Grasp& grasp) {
  for (int i = 0; i < static_cast<int>(grasp.contacts.size()); ++i)
    if (contactTorsionalFriction_m(grasp, i) > 0.0) return true;
  return false;
}

double patchTorsionalFriction_m(double mu, double patch_radius_m) {
  if (!std::isfinite(mu) || !(mu > 0.0) || !std::isfinite(patch_radius_m) || patch_radius_m < 0.0) {
    std::ostringstream os;
    os << "pad torsional friction needs a finite friction > 0 and a patch radius >= 0, found mu " << mu
       << " and radius " << patch_radius_m << " m";
    throw InputError(os.str());
  }
  return 2.0 / 3.0 * mu * patch_radius_m;
}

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
  checkTorsion(grasp.torsional_friction_m, grasp.torque_scale, "torsional_friction");
  for (int i = 0; i < n; ++i) {
    Contact& c = grasp.contacts[i];
    if (c.torsional_friction_m)
      checkTorsion(*c.torsional_friction_m, grasp.torque_scale, "contact " + std::to_string(i) + " torsional_friction");
    if (!c.position.allFinite()) {
      throw InputError("contact " + std::to_string(i) + " position must be finite, found " + vecStr(c.position));
    }
    // Same bound as mesh coordinates: beyond it products like lambda (p - c) x f overflow or lose
    // all precision, and no real object is that large.
    if (c.position.cwiseAbs().maxCoeff() > kMaxCoordinate_m ||
        grasp.torque_origin.cwiseAbs().maxCoeff() > kMaxCoordinate_m ||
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
