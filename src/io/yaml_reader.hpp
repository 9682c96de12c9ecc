#pragma once
// Internal (not installed): strict reading of YAML maps for the robot and task loaders. Every
// message names `source: key.path` and the reason; yaml-cpp stays a private dependency.
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <string>

#include "mpm/io/error.hpp"
#include "mpm/model/model.hpp"

namespace mpm::io_detail {

// Reads YAML maps with strict key checking; every message names source + key path.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }

  [[noreturn]] void fail(const std::string& key, const std::string& reason) const {
    throw InputError(source_ + (key.empty() ? "" : ": " + key), reason);
  }

  // YAML::LoadAll (yaml-cpp 0.7) never returns on some malformed streams: for a lone "," its
  // parser hands back the same empty document again and again without consuming anything
  // (found by tests/fuzz). Called before LoadAll: walks the documents' events and fails where a
  // document does not advance the stream. A YAML::Exception is the caller's "malformed YAML".
  void check_documents_advance(const std::string& text) const {
    struct Starts : YAML::EventHandler {
      YAML::Mark start;
      void OnDocumentStart(const YAML::Mark& mark) override { start = mark; }
      void OnDocumentEnd() override {}
      void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
      void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
      void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
      void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
      void OnSequenceEnd() override {}
      void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
      void OnMapEnd() override {}
    } events;
    std::istringstream in(text);
    YAML::Parser parser(in);
    int last = -1;
    while (parser.HandleNextDocument(events)) {
      if (events.start.pos == last)
        fail("", "malformed YAML: cannot parse past line " + std::to_string(events.start.line + 1) + ", column " +
                     std::to_string(events.start.column + 1));
      last = events.start.pos;
    }
  }

  // The one document of a file: a YAML parse error is "malformed YAML", a second non-empty
  // document (after `---`) is an error (YAML::Load would silently read the first only; a bare
  // `---` does not count), and an empty file is "empty <what> file".
  YAML::Node single_document(const std::string& text, const std::string& what) const {
    YAML::Node root;
    std::size_t documents = 0;
    try {
      check_documents_advance(text);  // else LoadAll may never return
      for (const YAML::Node& d : YAML::LoadAll(text))
        if (!d.IsNull() && documents++ == 0) root = d;
    } catch (const YAML::Exception& ex) {
      throw InputError(source_, std::string("malformed YAML: ") + ex.what());
    }
    if (documents > 1)
      fail("", "holds " + std::to_string(documents) + " YAML documents (separated by ---), expected one");
    if (!root || root.IsNull()) fail("", "empty " + what + " file");
    return root;
  }

  void check_keys(const YAML::Node& map, const std::string& path, const std::set<std::string>& allowed) const {
    if (!map.IsMap()) fail(path, "expected a mapping of keys");
    std::set<std::string> seen;
    for (const auto& kv : map) {
      // A non-scalar key (`? [1, 2]`) would make as<std::string>() throw a YAML exception.
      if (!kv.first.IsScalar()) fail(path, "keys must be plain names, got a non-scalar key");
      const std::string k = kv.first.Scalar();
      // yaml-cpp keeps the first of duplicate keys silently: a second value would be ignored.
      if (!seen.insert(k).second) fail(join(path, k), "duplicate key");
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(join(path, k), "unknown key (allowed: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  YAML::Node require(const YAML::Node& map, const std::string& path, const std::string& key) const {
    YAML::Node n = map[key];
    if (!n) fail(join(path, key), "missing required key");
    return n;
  }

  double number(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected a number");
    double v = 0;
    const std::string& s = n.Scalar();
    // yaml-cpp accepts .nan/.inf: catch them explicitly to name the reason.
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "expected a number, got '" + s + "'");
    }
    if (!std::isfinite(v)) fail(key, "value must be finite, got '" + s + "'");
    return v;
  }

  // A whole number in [lo, hi], written as an integer or as a float with no fraction (1e3).
  int integer(const YAML::Node& n, const std::string& key, int lo, int hi) const {
    if (!n.IsScalar()) fail(key, "expected an integer");
    const double v = number(n, key);
    if (v != std::floor(v)) fail(key, "expected an integer, got '" + n.Scalar() + "'");
    if (v < lo) fail(key, "must be at least " + std::to_string(lo) + ", got '" + n.Scalar() + "'");
    if (v > hi) fail(key, "must be at most " + std::to_string(hi) + ", got '" + n.Scalar() + "'");
    return static_cast<int>(v);
  }

  bool boolean(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected true or false");
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(key, "expected true or false, got '" + n.Scalar() + "'");
    }
  }

  std::string string(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected a string");
    return n.Scalar();
  }

  // Free text that the writers emit again (a robot's or task's name, a file name): printable
  // UTF-8 only. yaml-cpp writes what it is given, and a control character or a noncharacter does
  // not read back the same (fuzz_robot_yaml: a name ending in "\r" came back without it).
  std::string text(const YAML::Node& n, const std::string& key) const {
    std::string s = string(n, key);
    const std::string why = unprintable(s);
    if (!why.empty()) fail(key, "expected printable UTF-8 text: " + why);
    return s;
  }

  // Why `s` is not printable UTF-8 text (empty if it is): invalid UTF-8, a control character
  // (C0, DEL, C1), a line or paragraph separator, a byte-order mark or a Unicode noncharacter.
  static std::string unprintable(const std::string& s) {
    auto at = [](std::size_t i) { return " at byte " + std::to_string(i + 1); };
    for (std::size_t i = 0; i < s.size();) {
      const auto b = static_cast<unsigned char>(s[i]);
      const std::size_t len = b < 0x80 ? 1 : (b >> 5) == 0x6 ? 2 : (b >> 4) == 0xE ? 3 : (b >> 3) == 0x1E ? 4 : 0;
      if (len == 0 || i + len > s.size()) return "invalid UTF-8" + at(i);
      unsigned cp = len == 1 ? b : b & (0x7Fu >> len);
      for (std::size_t k = 1; k < len; ++k) {
        const auto c = static_cast<unsigned char>(s[i + k]);
        if ((c >> 6) != 0x2) return "invalid UTF-8" + at(i);
        cp = (cp << 6) | (c & 0x3Fu);
      }
      static constexpr unsigned kShortest[5] = {0, 0, 0x80, 0x800, 0x10000};
      if (cp < kShortest[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp < 0xE000)) return "invalid UTF-8" + at(i);
      if (cp < 0x20 || (cp >= 0x7F && cp < 0xA0)) {
        std::ostringstream hex;
        hex << "control character 0x" << std::hex << std::uppercase << cp << at(i);
        return hex.str();
      }
      if (cp == 0x2028 || cp == 0x2029 || cp == 0xFEFF || (cp >= 0xFDD0 && cp <= 0xFDEF) || (cp & 0xFFFEu) == 0xFFFEu)
        return "a line separator, byte-order mark or noncharacter" + at(i);
      i += len;
    }
    return {};
  }

  // A list of exactly N numbers; `names` describes the entries in messages, e.g. "[x, y, z]".
  template <int N>
  Eigen::Matrix<double, N, 1> vector(const YAML::Node& n, const std::string& key, const std::string& names) const {
    const std::string what = std::to_string(N) + " numbers " + names;
    if (!n.IsSequence()) fail(key, "expected a list of " + what);
    if (n.size() != static_cast<std::size_t>(N)) fail(key, "expected " + what + ", got " + std::to_string(n.size()));
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = number(n[i], key + "[" + std::to_string(i) + "]");
    return v;
  }

  Vector5 vector5(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence()) fail(key, "expected a list of 5 numbers [thL, thR, th1, th2, th3]");
    if (n.size() != 5) fail(key, "expected 5 numbers [thL, thR, th1, th2, th3], got " + std::to_string(n.size()));
    Vector5 v;
    for (int i = 0; i < 5; ++i) v[i] = number(n[i], key + "[" + std::to_string(i) + "]");
    return v;
  }

  // A number (the same for all five joints) or a list of 5 numbers.
  Vector5 scalar_or_vector5(const YAML::Node& n, const std::string& key) const {
    if (n.IsScalar()) return Vector5::Constant(number(n, key));
    if (!n.IsSequence()) fail(key, "expected a number or a list of 5 numbers [thL, thR, th1, th2, th3]");
    return vector5(n, key);
  }

 private:
  std::string source_;
};

}  // namespace mpm::io_detail
