// raygrasp: the command line. See DESIGN.md "Command line" and `raygrasp --help`.

#include <exception>
#include <iostream>
#include <new>

#include <cerrno>

#include "commands.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"

namespace {

// The command-line option behind a library options field (InputError::field), so an error names
// what the user typed; fields without an option here are named by the library's text alone.
std::string errorLine(const raygrasp::InputError& e) {
  static const std::pair<const char*, const char*> kOptions[] = {{"max_points", "--max-points"},
                                                                 {"intrinsics_path", "--intrinsics"},
                                                                 {"package_paths", "--package-path"},
                                                                 {"depth_units_per_m", "--depth-scale"}};
  std::string line = e.what();
  for (const auto& [field, option] : kOptions)
    if (e.field() == field) line += " (option " + std::string(option) + ")";
  return line;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace raygrasp;
  // A file-size limit (or quota) reached while writing must be an error with a message, never
  // a kill by SIGXFSZ with a temp file left behind (issue 19).
  ignoreFileSizeSignal();
  CLI::App app{
      "raygrasp: fast, certified precision-grasp planning for robot hands "
      "(Borst, Fischer & Hirzinger, ICRA 1999, and beyond)."};
  app.require_subcommand(1, 1);
  app.set_version_flag("--version", "raygrasp 0.1.0");
  cli::Action action;
  cli::addQualityCommand(app, action);
  cli::addPlanCommand(app, action);
  cli::addExperimentCommand(app, action);
  cli::addScanCommand(app, action);
  cli::addSynthCommand(app, action);
  cli::addRunCommand(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "raygrasp: usage error: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "raygrasp: error: " << errorLine(e) << "\n";
    return 2;
  }
  if (!action) {
    std::cerr << "raygrasp: usage error: no subcommand given (see --help)\n";
    return 2;
  }
  try {
    const int status = action();
    // A report on stdout that could not be written (redirected to a full disk) is a failure too.
    errno = 0;
    std::cout.flush();
    if (!std::cout) {
      std::cerr << "raygrasp: error: standard output: write failed (" << describeErrno(errno ? errno : EIO) << ")\n";
      return 2;
    }
    return status;
  } catch (const InputError& e) {
    std::cerr << "raygrasp: error: " << errorLine(e) << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "raygrasp: error: out of memory (input too large?)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "raygrasp: internal error: " << e.what() << "\n";
    return 3;
  }
}
