// raygrasp bench: PLACEHOLDER registration until the owning issue lands its implementation.
#include "commands.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp::cli {
void addBenchCommand(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("bench", "(not built yet)");
  sub->allow_extras();
  sub->callback([&action] { action = [] () -> int { throw InputError("'bench' is not implemented yet"); }; });
}
}  // namespace raygrasp::cli
