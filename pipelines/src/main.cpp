// raygrasp: the command line. See DESIGN.md "Command line" and `raygrasp --help`.

#include <exception>
#include <iostream>
#include <new>

#include <cerrno>
#include <malloc.h>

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
  // The big short-lived buffers (per-object voxel grids, picture layers, octrees) stay in the
  // heap once touched: glibc's defaults map and unmap each one, a page fault per page at every
  // reuse (issue 16: a tenth of a scan's time in the kernel). 32 MB is glibc's largest mmap
  // threshold; freed memory is returned to the system above 256 MB.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_TOP_PAD, 16 << 20);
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
