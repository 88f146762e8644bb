// raygrasp synth: PLACEHOLDER registration until the owning issue lands its implementation.
#include "commands.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp::cli {
void addSynthCommand(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("synth", "(not built yet)");
  sub->allow_extras();
  sub->callback([&action] { action = [] () -> int { throw InputError("'synth' is not implemented yet"); }; });
}
}  // namespace raygrasp::cli
