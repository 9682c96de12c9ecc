#pragma once
// Shared by the libFuzzer targets of tests/fuzz (CMakeLists.txt there, scripts/fuzz.sh).
//
// The oracle of every target: a loader either accepts its input or rejects it with
// mpm::InputError whose message names the input. Any other exception (std::out_of_range,
// YAML::Exception, nlohmann::json::exception, std::bad_alloc, ...) escaping a loader is a bug —
// the CLI would print "internal error" and exit 3 instead of naming the bad input — so
// fail_unexpected() reports it and aborts, which libFuzzer records as a crash. A broken
// invariant (an accepted input whose own validation or round trip fails) aborts the same way.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cxxabi.h>
#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <typeinfo>

#include "mpm/io/error.hpp"

namespace mpm_fuzz {

inline std::string demangled_type(const std::exception& e) {
  int status = 0;
  char* name = abi::__cxa_demangle(typeid(e).name(), nullptr, nullptr, &status);
  std::string s = status == 0 && name ? name : typeid(e).name();
  std::free(name);
  return s;
}

[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "\n==mpm-fuzz== %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

[[noreturn]] inline void fail_unexpected(const char* entry, const std::exception& e) {
  fail(std::string(entry) + " let a " + demangled_type(e) + " escape (not mpm::InputError): " + e.what());
}

// An InputError must name the input it was given (`source`), so that the CLI's message does.
inline void check_names_input(const char* entry, const mpm::InputError& e, const std::string& source) {
  const std::string what = e.what();
  if (what.rfind(source, 0) != 0 || e.input().rfind(source, 0) != 0)
    fail(std::string(entry) + ": InputError does not name the input '" + source + "': input() = '" + e.input() +
         "', what() = '" + what + "'");
}

// What `entry` loads from `source`: nullopt when it refused the input with an InputError that
// names the source; any other exception is a finding.
template <class Load>
auto load_or_refuse(const char* entry, const std::string& source, Load load) -> std::optional<decltype(load(source))> {
  try {
    return load(source);
  } catch (const mpm::InputError& e) {
    check_names_input(entry, e, source);
  } catch (const std::exception& e) {
    fail_unexpected(entry, e);
  }
  return std::nullopt;
}

// An accepted input, written by `what` and read again, must be accepted again.
template <class RoundTrip>
void must_read_back(const char* what, RoundTrip round_trip) {
  try {
    (void)round_trip();
  } catch (const std::exception& e) {
    fail(std::string(what) + " of an accepted input does not read back: " + e.what());
  }
}

inline void require(bool ok, const std::string& what) {
  if (!ok) fail("invariant broken: " + what);
}

// A private scratch folder for the targets whose entry point reads a file (made once, removed at
// exit): nothing is written anywhere else. The path is never destroyed: as a static object it
// would be destroyed before the exit handler that removes the folder runs.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path* const dir = [] {
    std::string tmpl = (std::filesystem::temp_directory_path() / "mpm-fuzz-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) fail("cannot create a scratch folder in " + tmpl);
    return new std::filesystem::path(tmpl);
  }();
  static const bool cleanup = std::atexit([] {
                                std::error_code ec;
                                std::filesystem::remove_all(*dir, ec);
                              }) == 0;
  (void)cleanup;
  return *dir;
}

// Writes the input to <scratch>/<name> and returns the path.
inline std::string write_input(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = (scratch_dir() / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) fail("cannot write the input to " + path);
  return path;
}

}  // namespace mpm_fuzz
