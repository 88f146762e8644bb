#pragma once
// Internal: the fast path of the JSON Lines grasp reader and of the quality line writer.
//
// The reader is a strict JSON parser for one line that builds no document: it accepts only what
// nlohmann::json accepts with the same meaning (RFC 8259 grammar, numbers by a correctly rounded
// conversion as nlohmann's strtod, integer tokens through their integer value), and it gives up
// (returns false) on everything it does not handle itself: string escapes and non-ASCII bytes,
// duplicated grasp keys, a wrong type for a grasp key, an unknown contact model, out-of-range
// numbers, nesting deeper than kMaxDepth. The caller then takes the nlohmann path, which yields
// the same grasp or the proper error message, so the fast path never changes a result.

#include <string>
#include <string_view>

#include "raygrasp/grasping/grasp.hpp"
#include "raygrasp/grasping/quality.hpp"

namespace raygrasp::detail {

/// What the line says, before the checks graspFromJson makes after extraction.
struct RawGrasp {
  Grasp grasp;
  bool has_friction = false, has_contacts = false, has_gamma = false;
};

/// Parses one JSON Lines line. False: not handled here (see above), take the nlohmann path.
bool fastGraspLine(std::string_view line, RawGrasp* out);

/// Appends qualityToJson(r).dump() (same bytes: keys sorted as nlohmann's std::map keeps them,
/// numbers through nlohmann's own double formatting).
void appendQualityJson(std::string* out, const QualityResult& r);

}  // namespace raygrasp::detail
