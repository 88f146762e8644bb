#pragma once
// The grasp as plain data (DESIGN.md "Conventions" and "The grasp file").

#include <Eigen/Core>
#include <string>
#include <vector>

namespace raygrasp {

/// A point contact on the object surface. `normal` is the object's OUTWARD unit normal; the
/// finger pushes along -normal.
struct Contact {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

/// Contacts plus the constants of the wrench map w = [f ; torque_scale * (p - torque_origin) x f].
struct Grasp {
  std::vector<Contact> contacts;
  double friction = 0.5;                                      ///< Coulomb coefficient mu, 0 < mu <= 1e6
  Eigen::Vector3d torque_origin = Eigen::Vector3d::Zero();    ///< c: centre of mass / centroid
  double torque_scale = 1.0;                                  ///< lambda, 1/m
};

/// Throws InputError unless: 2..max_contacts contacts; 0 < friction <= 1e6 (above ~1e15 the cone
/// edges n + mu t lose n in double precision and Q1 would read a force-closure grasp as 0);
/// torque_scale > 0 and finite; positions and torque_origin finite with every coordinate
/// |x| <= 1e6 m and torque_scale * |p - torque_origin| <= 1e6; normals finite with length > 1e-12
/// (normalised on return).
Grasp validatedGrasp(Grasp grasp, int max_contacts = 6);

/// The one friction range of raygrasp, for grasp files, the planner, scans and manifests alike:
/// a finite Coulomb coefficient in (0, kMaxFriction].
constexpr double kMaxFriction = 1e6;
/// "" when `mu` is in range, else "friction must be a finite number in (0, 1e6], found <mu>".
std::string frictionError(double mu);

}  // namespace raygrasp
