#pragma once
// Internal: every subcommand registers itself on the root CLI11 app. The callback stores the work
// in `action`; main() runs it after parsing and maps exceptions to exit codes (DESIGN.md):
// 0 success, 1 ran but found nothing, 2 bad input or usage.

#include <CLI/CLI.hpp>
#include <functional>

namespace raygrasp::cli {

using Action = std::function<int()>;

void addQualityCommand(CLI::App& app, Action& action);     // cmd_quality.cpp
void addPlanCommand(CLI::App& app, Action& action);        // cmd_plan.cpp
void addExperimentCommand(CLI::App& app, Action& action);  // cmd_experiment.cpp
void addScanCommand(CLI::App& app, Action& action);        // cmd_scan.cpp
void addSynthCommand(CLI::App& app, Action& action);       // cmd_synth.cpp
void addRunCommand(CLI::App& app, Action& action);         // cmd_run.cpp

}  // namespace raygrasp::cli
