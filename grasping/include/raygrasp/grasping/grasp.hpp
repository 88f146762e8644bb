#pragma once
// The grasp as plain data (DESIGN.md "Conventions" and "The grasp file").

#include <Eigen/Core>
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
  double friction = 0.5;                                      ///< Coulomb coefficient mu > 0
  Eigen::Vector3d torque_origin = Eigen::Vector3d::Zero();    ///< c: centre of mass / centroid
  double torque_scale = 1.0;                                  ///< lambda, 1/m
};

/// Throws InputError unless: 2..max_contacts contacts, finite positions, finite non-zero normals
/// (normalised on return), 0 < friction finite, torque_scale > 0 finite, finite torque_origin.
Grasp validatedGrasp(Grasp grasp, int max_contacts = 6);

}  // namespace raygrasp
