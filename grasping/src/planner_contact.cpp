// The planner's contact model from the hand (PlannerOptions::contact_model, DESIGN.md "Contact
// models"): kept apart from planner.cpp so the planner only reads the resolved gamma.
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/grasping/planner.hpp"

namespace raygrasp {

double plannedTorsionalFriction_m(const HandModel& hand, const PlannerOptions& options) {
  const double a_m = hand.padContactRadius_m();
  const ContactModel model = options.contact_model.value_or(a_m > 0.0 ? ContactModel::Soft : ContactModel::Point);
  if (model == ContactModel::Point) return 0.0;
  if (!(a_m > 0.0))
    throw InputError("contact_model soft: hand '" + hand.name() +
                     "' has no pad (its YAML gives no pad_contact_radius_m)");
  return patchTorsionalFriction_m(options.friction, a_m);
}

}  // namespace raygrasp
