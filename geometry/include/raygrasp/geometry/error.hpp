#pragma once
// Error conventions (DESIGN.md "Errors"): bad input at a boundary throws InputError with a message
// naming what was expected and what was found; broken internal invariants throw via RAYGRASP_CHECK.
// Expected outcomes ("no grasp", "not force-closure") are values in results, never exceptions.

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace raygrasp {

/// Bad user input (file content, option values, API preconditions). The command line maps it to
/// exit code 2 and prints what() as one line on stderr. The library names its own fields, never a
/// front end's options: `field()` is the options field at fault (e.g. "max_points"), from which
/// the command line names its option (DESIGN.md "Errors").
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  InputError(const std::string& what, std::string field) : std::runtime_error(what), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// An output that could not be written (full disk, file-size limit or quota reached, I/O error,
/// unwritable folder). A kind of InputError, so the command line exits 2 with its one line; a
/// dataset run stops on it instead of recording a failed item (the next item would hit the same
/// disk), leaving every earlier output intact (issue 19).
class OutputError : public InputError {
 public:
  using InputError::InputError;
};

/// A broken internal invariant: a bug in raygrasp, never the user's fault.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace detail {
[[noreturn]] inline void checkFailed(const char* cond, const char* file, int line, const std::string& msg) {
  std::ostringstream os;
  os << "internal check failed: " << cond << " at " << file << ":" << line;
  if (!msg.empty()) os << ": " << msg;
  throw InternalError(os.str());
}
}  // namespace detail

}  // namespace raygrasp

/// Always-on invariant check (also in release builds).
#define RAYGRASP_CHECK(cond, msg)                                                   \
  do {                                                                              \
    if (!(cond)) ::raygrasp::detail::checkFailed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)
