#pragma once
// Readers take paths, so each fuzz input is written to a per-process temporary file first.
// Only InputError (the documented reaction to bad input) may escape a reader; anything else
// (another exception, a crash, a sanitizer report, a hang) is a finding.

#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp::fuzz {

inline std::string writeInput(const uint8_t* data, size_t size, const std::string& suffix) {
  const std::string path = "/tmp/rg_fuzz_" + std::to_string(::getpid()) + suffix;
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

template <class F>
void expectOnlyInputErrors(F&& f) {
  try {
    f();
  } catch (const raygrasp::InputError&) {
  }
}

}  // namespace raygrasp::fuzz
