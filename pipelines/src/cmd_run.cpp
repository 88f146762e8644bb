// raygrasp run: PLACEHOLDER registration until the owning issue lands its implementation.
#include "commands.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp::cli {
void addRunCommand(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("run", "(not built yet)");
  sub->allow_extras();
  sub->callback([&action] { action = [] () -> int { throw InputError("'run' is not implemented yet"); }; });
}
}  // namespace raygrasp::cli
