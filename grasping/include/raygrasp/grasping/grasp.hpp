#pragma once
// The grasp as plain data (DESIGN.md "Conventions" and "The grasp file").

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace raygrasp {

/// Point: a friction cone, no torque about the normal. Soft (Murray, Li & Sastry 1994, §5.2.1,
/// "soft-finger contact"): the friction cone plus a torsional moment tau_n about the normal with
/// |tau_n| <= gamma f_n, gamma the torsional friction in metres (DESIGN.md "Contact models").
enum class ContactModel { Point, Soft };

const char* contactModelName(ContactModel m);  ///< "point" / "soft"
/// "point" / "soft" (case-insensitive); InputError otherwise, naming `what`.
ContactModel parseContactModel(const std::string& name, const std::string& what = "contact_model");

/// A contact on the object surface. `normal` is the object's OUTWARD unit normal; the finger
/// pushes along -normal.
struct Contact {
  Contact() = default;
  Contact(const Eigen::Vector3d& position_in, const Eigen::Vector3d& normal_in)
      : position(position_in), normal(normal_in) {}

  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  /// Per-contact overrides of Grasp::contact_model / Grasp::torsional_friction_m (unset: the grasp's).
  std::optional<ContactModel> model;
  std::optional<double> torsional_friction_m;
};

/// Contacts plus the constants of the wrench map w = [f ; torque_scale * (p - torque_origin) x f].
struct Grasp {
  std::vector<Contact> contacts;
  double friction = 0.5;                                    ///< Coulomb coefficient mu, 0 < mu <= 1e6
  Eigen::Vector3d torque_origin = Eigen::Vector3d::Zero();  ///< c: centre of mass / centroid
  double torque_scale = 1.0;                                ///< lambda, 1/m
  ContactModel contact_model = ContactModel::Point;         ///< default of every contact
  /// gamma of soft contacts, metres: |tau_n| <= gamma f_n. Ignored by point contacts.
  double torsional_friction_m = 0.0;
};

/// The effective gamma of contact i: its own or the grasp's torsional friction when the contact
/// is soft, 0 when it is a point contact.
double contactTorsionalFriction_m(const Grasp& grasp, int i);
/// True when some contact is soft with gamma > 0.
bool hasSoftContact(const Grasp& grasp);
/// Torsional friction of a flat pad pressed on a surface with a uniform pressure over a circular
/// patch of radius a: gamma = (2/3) mu a (integral of mu p r over the disc; Howe & Cutkosky 1996,
/// DESIGN.md). InputError unless mu > 0 and a >= 0 are finite.
double patchTorsionalFriction_m(double mu, double patch_radius_m);

/// Throws InputError unless: 2..max_contacts contacts; 0 < friction <= 1e6 (above ~1e15 the cone
/// edges n + mu t lose n in double precision and Q1 would read a force-closure grasp as 0);
/// torque_scale > 0 and finite; positions and torque_origin finite with every coordinate
/// |x| <= 1e6 m and torque_scale * |p - torque_origin| <= 1e6; normals finite with length > 1e-12
/// (normalised on return); every torsional friction (grasp and per contact) finite, >= 0 and
/// torque_scale * gamma <= 1e6.
Grasp validatedGrasp(Grasp grasp, int max_contacts = 6);

/// The one friction range of raygrasp, for grasp files, the planner, scans and manifests alike:
/// a finite Coulomb coefficient in (0, kMaxFriction].
constexpr double kMaxFriction = 1e6;
/// "" when `mu` is in range, else "friction must be a finite number in (0, 1e6], found <mu>".
std::string frictionError(double mu);

}  // namespace raygrasp
