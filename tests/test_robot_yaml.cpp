// Robot files: the loader's validation (every rejection names the key and the reason), the
// embedded default robot against the shipped file and the thesis numbers (SPEC.md §1), and the
// model_to_yaml -> model_from_yaml round trip.
//
// Variants of the robot file are made by editing the text of mpm::default_model_yaml() line by
// line (yaml-cpp is a private dependency of the library), so each test changes one thing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "mpm/io/robot_yaml.hpp"
#include "mpm/model/model.hpp"

namespace {

constexpr const char* kSource = "test-robot.yaml";

// ---- line-based editing of the robot file -----------------------------------------------------

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

// Index of the line holding `key` of `section` ("" = top level); -1 when absent.
// Top-level keys start in column 0; keys of a section are indented under "section:".
int find_key_line(const std::vector<std::string>& lines, const std::string& section, const std::string& key) {
  bool inside = section.empty();
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    const bool top = !l.empty() && l[0] != ' ' && l[0] != '#';
    if (!section.empty()) {
      if (top) inside = starts_with(l, section + ":");
      if (inside && !top && starts_with(l, "  " + key + ":")) return static_cast<int>(i);
    } else if (top && starts_with(l, key + ":")) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

std::string base_yaml() { return mpm::default_model_yaml(); }

// Replaces the value of section.key (keeps the key and indentation; drops the comment).
std::string with_value(const std::string& section, const std::string& key, const std::string& value,
                       const std::string& text = base_yaml()) {
  auto lines = split_lines(text);
  const int i = find_key_line(lines, section, key);
  if (i < 0) {
    ADD_FAILURE() << "test helper: key " << section << "." << key << " not in the robot file";
    return text;
  }
  lines[i] = (section.empty() ? "" : "  ") + key + ": " + value;
  return join_lines(lines);
}

// Removes section.key (a one-line entry) or a whole top-level section with its indented lines.
std::string without_key(const std::string& section, const std::string& key, const std::string& text = base_yaml()) {
  auto lines = split_lines(text);
  const int i = find_key_line(lines, section, key);
  if (i < 0) {
    ADD_FAILURE() << "test helper: key " << section << "." << key << " not in the robot file";
    return text;
  }
  size_t end = i + 1;
  if (section.empty())
    while (end < lines.size() && (lines[end].empty() || lines[end][0] == ' ')) ++end;
  lines.erase(lines.begin() + i, lines.begin() + end);
  return join_lines(lines);
}

// Adds a line right after the "section:" line (or at the end for the top level).
std::string with_extra_line(const std::string& section, const std::string& line,
                            const std::string& text = base_yaml()) {
  auto lines = split_lines(text);
  if (section.empty()) {
    lines.push_back(line);
  } else {
    const int i = find_key_line(lines, "", section);
    if (i < 0) {
      ADD_FAILURE() << "test helper: section " << section << " not in the robot file";
      return text;
    }
    lines.insert(lines.begin() + i + 1, "  " + line);
  }
  return join_lines(lines);
}

// Expects model_from_yaml(text) to throw InputError whose message contains every fragment.
void expect_rejected(const std::string& text, const std::vector<std::string>& fragments, const std::string& what) {
  SCOPED_TRACE(what);
  try {
    mpm::Model m = mpm::model_from_yaml(text, kSource);
    ADD_FAILURE() << "accepted a robot file with " << what;
  } catch (const mpm::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(kSource), std::string::npos) << "message does not name the file: " << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "message lacks '" << f << "': " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-InputError for " << what << ": " << e.what();
  }
}

const std::vector<std::string> kGeometryKeys = {"a", "b", "e", "u", "d", "h", "r", "l_a", "l_b"};
const std::vector<std::string> kPositiveGeometryKeys = {"a", "b", "e", "u", "d", "h", "r"};
const std::vector<std::string> kInertiaKeys = {"m_a", "m_b", "m_p", "m_c", "I_p", "I_c", "I_f"};
const std::vector<std::string> kLimitVectorKeys = {"q_min",    "q_max",   "qd_max", "qdd_max",
                                                   "qddd_max", "tau_min", "tau_max"};
const std::vector<std::string> kLimitKeys = {"q_min",   "q_max",   "qd_max", "qdd_max", "qddd_max",
                                             "tau_min", "tau_max", "h_min",  "h_max"};

// Every field, compared exactly.
void expect_models_equal(const mpm::Model& x, const mpm::Model& y) {
  EXPECT_EQ(x.name, y.name);
  const auto& gx = x.geometry;
  const auto& gy = y.geometry;
  EXPECT_EQ(gx.a, gy.a);
  EXPECT_EQ(gx.b, gy.b);
  EXPECT_EQ(gx.e, gy.e);
  EXPECT_EQ(gx.u, gy.u);
  EXPECT_EQ(gx.d, gy.d);
  EXPECT_EQ(gx.h, gy.h);
  EXPECT_EQ(gx.r, gy.r);
  EXPECT_EQ(gx.l_a, gy.l_a);
  EXPECT_EQ(gx.l_b, gy.l_b);
  const auto& ix = x.inertia;
  const auto& iy = y.inertia;
  EXPECT_EQ(ix.m_a, iy.m_a);
  EXPECT_EQ(ix.m_b, iy.m_b);
  EXPECT_EQ(ix.m_p, iy.m_p);
  EXPECT_EQ(ix.m_c, iy.m_c);
  EXPECT_EQ(ix.I_p, iy.I_p);
  EXPECT_EQ(ix.I_c, iy.I_c);
  EXPECT_EQ(ix.I_f, iy.I_f);
  const auto& lx = x.limits;
  const auto& ly = y.limits;
  for (int i = 0; i < 5; ++i) {
    SCOPED_TRACE("joint " + std::to_string(i));
    EXPECT_EQ(lx.q_min[i], ly.q_min[i]);
    EXPECT_EQ(lx.q_max[i], ly.q_max[i]);
    EXPECT_EQ(lx.qd_max[i], ly.qd_max[i]);
    EXPECT_EQ(lx.qdd_max[i], ly.qdd_max[i]);
    EXPECT_EQ(lx.qddd_max[i], ly.qddd_max[i]);
    EXPECT_EQ(lx.tau_min[i], ly.tau_min[i]);
    EXPECT_EQ(lx.tau_max[i], ly.tau_max[i]);
    EXPECT_EQ(x.friction.viscous[i], y.friction.viscous[i]);
    EXPECT_EQ(x.friction.coulomb[i], y.friction.coulomb[i]);
  }
  EXPECT_EQ(lx.h_min, ly.h_min);
  EXPECT_EQ(lx.h_max, ly.h_max);
  EXPECT_EQ(x.friction.coulomb_velocity, y.friction.coulomb_velocity);
  EXPECT_EQ(x.dynamics, y.dynamics);
  EXPECT_EQ(x.gravity, y.gravity);
  EXPECT_EQ(x.singularity_tolerance, y.singularity_tolerance);
}

std::string shipped_robot_path() { return std::string(MPM_SOURCE_DIR) + "/examples/robots/thesis.yaml"; }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---- the helpers themselves edit what they claim to edit ---------------------------------------

TEST(RobotYamlHelpers, EditsTheIntendedLine) {
  const std::string t = with_value("geometry", "a", "0.25");
  EXPECT_NE(t, base_yaml());
  EXPECT_EQ(mpm::model_from_yaml(t, kSource).geometry.a, 0.25);
  EXPECT_EQ(mpm::model_from_yaml(t, kSource).geometry.b, 0.2);  // b untouched
  // "a" of limits does not exist: inertia.m_a and geometry.a must not be confused.
  EXPECT_EQ(mpm::model_from_yaml(with_value("inertia", "m_a", "0.3"), kSource).inertia.m_a, 0.3);
  EXPECT_EQ(mpm::model_from_yaml(with_value("limits", "h_max", "0.5"), kSource).limits.h_max, 0.5);
}

// ---- rejections ---------------------------------------------------------------------------------

TEST(RobotYaml, MalformedYamlIsRejected) {
  expect_rejected("geometry: {a: 0.2, b: [0.2, 0.3\n", {"malformed YAML"}, "unbalanced brackets");
  expect_rejected(with_value("limits", "q_min", "[-10, -10, 0.65, 0.65, 0.65"), {"malformed YAML"},
                  "an unclosed flow sequence");
  expect_rejected(base_yaml() + "geometry: [\n", {"malformed YAML"}, "a trailing open bracket");
}

TEST(RobotYaml, EmptyOrNonMappingFileIsRejected) {
  expect_rejected("", {"empty"}, "an empty file");
  expect_rejected("# only a comment\n", {"empty"}, "a comment-only file");
  expect_rejected("- 1\n- 2\n", {"mapping"}, "a list at the top level");
  expect_rejected(without_key("", "geometry") + "geometry: 5\n", {"geometry", "mapping"}, "geometry as a number");
  expect_rejected(without_key("", "limits") + "limits: [1, 2]\n", {"limits", "mapping"}, "limits as a list");
}

TEST(RobotYaml, UnknownTopLevelKeyIsRejected) {
  expect_rejected(with_extra_line("", "foo: 1"), {"foo", "unknown key"}, "top-level key foo");
  // Near-misses of real keys are unknown too (no silent fallback to defaults).
  expect_rejected(with_extra_line("", "gravitiy: 9.81"), {"gravitiy", "unknown key"}, "misspelled gravity");
}

TEST(RobotYaml, UnknownNestedKeyIsRejected) {
  expect_rejected(with_extra_line("geometry", "foo: 1"), {"geometry.foo", "unknown key"}, "geometry.foo");
  expect_rejected(with_extra_line("inertia", "m_x: 1"), {"inertia.m_x", "unknown key"}, "inertia.m_x");
  expect_rejected(with_extra_line("limits", "v_max: [1, 1, 1, 1, 1]"), {"limits.v_max", "unknown key"}, "limits.v_max");
  expect_rejected(with_extra_line("friction", "stiction: 1"), {"friction.stiction", "unknown key"},
                  "friction.stiction");
}

TEST(RobotYaml, DuplicateKeyIsRejected) {
  expect_rejected(with_extra_line("geometry", "a: 0.3"), {"geometry.a", "duplicate"}, "geometry.a given twice");
}

TEST(RobotYaml, NonScalarKeyIsAnInputError) {
  expect_rejected(base_yaml() + "? [1, 2]\n: 3\n", {"key"}, "a sequence used as a key");
}

TEST(RobotYaml, EveryRequiredKeyIsRequired) {
  const std::vector<std::pair<std::string, const std::vector<std::string>*>> sections = {
      {"geometry", &kGeometryKeys}, {"inertia", &kInertiaKeys}, {"limits", &kLimitKeys}};
  int variants = 0;
  for (const auto& [section, keys] : sections) {
    for (const auto& key : *keys) {
      const std::string text = without_key(section, key);
      EXPECT_EQ(find_key_line(split_lines(text), section, key), -1);
      expect_rejected(text, {section + "." + key, "missing required key"}, "no " + section + "." + key);
      ++variants;
    }
    // The whole section missing.
    expect_rejected(without_key("", section), {section, "missing required key"}, "no " + section);
  }
  EXPECT_EQ(variants, 9 + 7 + 9);
}

TEST(RobotYaml, OptionalKeysMayBeOmitted) {
  mpm::Model m = mpm::model_from_yaml(
      without_key("", "friction", without_key("", "dynamics", without_key("", "gravity", without_key("", "name")))),
      kSource);
  EXPECT_EQ(m.gravity, 9.81);
  EXPECT_EQ(m.dynamics, mpm::DynamicsVariant::coupled);
  EXPECT_TRUE(m.friction.viscous.isZero());
  EXPECT_TRUE(m.friction.coulomb.isZero());
}

TEST(RobotYaml, NonFiniteAndNonNumericValuesAreRejected) {
  for (const std::string bad : {".nan", ".NaN", ".inf", "-.inf", ".Inf"}) {
    expect_rejected(with_value("geometry", "a", bad), {"geometry.a", "finite"}, "geometry.a = " + bad);
    expect_rejected(with_value("inertia", "m_c", bad), {"inertia.m_c", "finite"}, "inertia.m_c = " + bad);
    expect_rejected(with_value("limits", "h_max", bad), {"limits.h_max", "finite"}, "limits.h_max = " + bad);
    expect_rejected(with_value("", "gravity", bad), {"gravity", "finite"}, "gravity = " + bad);
    expect_rejected(with_value("limits", "q_max", "[10, 10, " + bad + ", 1.65, 1.65]"), {"limits.q_max[2]", "finite"},
                    "limits.q_max[2] = " + bad);
  }
  for (const std::string bad : {"abc", "0.2.3", "true", "[0.2]", "{x: 1}", ""}) {
    expect_rejected(with_value("geometry", "b", bad), {"geometry.b", "expected a number"},
                    "geometry.b = '" + bad + "'");
  }
  expect_rejected(with_value("limits", "tau_max", "[1, 1, abc, 3, 3]"),
                  {"limits.tau_max[2]", "expected a number", "abc"}, "tau_max[2] = abc");
  expect_rejected(with_value("limits", "qd_max", "2"), {"limits.qd_max", "list"}, "qd_max as a scalar");
}

TEST(RobotYaml, NonPositiveLengthsAndMassesAreRejected) {
  for (const std::string bad : {"0", "0.0", "-0.2", "-1e-9"}) {
    for (const auto& key : kPositiveGeometryKeys)
      expect_rejected(with_value("geometry", key, bad), {"geometry." + key, "must be positive"},
                      "geometry." + key + " = " + bad);
    for (const auto& key : kInertiaKeys)
      expect_rejected(with_value("inertia", key, bad), {"inertia." + key, "must be positive"},
                      "inertia." + key + " = " + bad);
    for (const std::string key : {"qd_max", "qdd_max", "qddd_max"})
      expect_rejected(with_value("limits", key, "[1, 1, " + bad + ", 1, 1]"),
                      {"limits." + key + "[2]", "must be positive"}, "limits." + key + "[2] = " + bad);
    expect_rejected(with_value("limits", "h_min", bad), {"limits.h_min", "positive"}, "limits.h_min = " + bad);
  }
}

TEST(RobotYaml, MassCentreOffsetsMayBeZeroOrNegative) {
  // l_a and l_b are signed offsets along -X_M (docs/robot-file.md), not lengths.
  mpm::Model m =
      mpm::model_from_yaml(with_value("geometry", "l_b", "0", with_value("geometry", "l_a", "-0.05")), kSource);
  EXPECT_EQ(m.geometry.l_a, -0.05);
  EXPECT_EQ(m.geometry.l_b, 0.0);
}

TEST(RobotYaml, InvertedLimitsAreRejected) {
  // q_min >= q_max, equal and crossed, on a wheel and on a Delta joint.
  expect_rejected(with_value("limits", "q_min", "[-10, -10, 1.65, 0.65, 0.65]"), {"limits.q_min[2]", "inverted"},
                  "q_min[2] == q_max[2]");
  expect_rejected(with_value("limits", "q_min", "[-10, -10, 0.65, 0.65, 2.0]"), {"limits.q_min[4]", "inverted"},
                  "q_min[4] > q_max[4]");
  expect_rejected(with_value("limits", "q_max", "[-11, 10, 1.65, 1.65, 1.65]"),
                  {"limits.q_min[0]", "inverted", "q_max"}, "q_max[0] < q_min[0]");
  // tau_min >= tau_max.
  expect_rejected(with_value("limits", "tau_min", "[-1, 1, -3, -3, -3]"), {"limits.tau_min[1]", "inverted"},
                  "tau_min[1] == tau_max[1]");
  expect_rejected(with_value("limits", "tau_max", "[1, 1, 3, -4, 3]"), {"limits.tau_min[3]", "inverted", "tau_max"},
                  "tau_max[3] < tau_min[3]");
  // h_max < h_min; equal periods (fixed sampling) are a valid robot, as in a task's overrides.
  expect_rejected(with_value("limits", "h_max", "0.0005"), {"limits.h_min", "inverted", "h_max"}, "h_max < h_min");
  EXPECT_EQ(mpm::model_from_yaml(with_value("limits", "h_max", "0.001"), kSource).limits.h_max, 0.001);
}

TEST(RobotYaml, WrongVectorLengthIsRejected) {
  for (const auto& key : kLimitVectorKeys) {
    expect_rejected(with_value("limits", key, "[1, 2, 3, 4]"), {"limits." + key, "5", "got 4"},
                    "limits." + key + " with 4 entries");
    expect_rejected(with_value("limits", key, "[1, 2, 3, 4, 5, 6]"), {"limits." + key, "got 6"},
                    "limits." + key + " with 6 entries");
  }
  expect_rejected(with_value("friction", "viscous", "[0, 0, 0, 0]"), {"friction.viscous", "got 4"},
                  "friction.viscous with 4 entries");
}

TEST(RobotYaml, BadDynamicsValueIsRejected) {
  expect_rejected(with_value("", "dynamics", "rigid"), {"dynamics", "coupled", "thesis", "rigid"}, "dynamics: rigid");
  expect_rejected(with_value("", "dynamics", "Coupled"), {"dynamics"}, "dynamics: Coupled");
  expect_rejected(with_value("", "dynamics", "[coupled]"), {"dynamics"}, "dynamics as a list");
  EXPECT_EQ(mpm::model_from_yaml(with_value("", "dynamics", "thesis"), kSource).dynamics, mpm::DynamicsVariant::thesis);
}

TEST(RobotYaml, OtherScalarRulesAreEnforced) {
  expect_rejected(with_value("", "gravity", "-9.81"), {"gravity"}, "negative gravity");
  expect_rejected(with_value("", "singularity_tolerance", "0"), {"singularity_tolerance"},
                  "zero singularity tolerance");
  expect_rejected(with_value("", "singularity_tolerance", "1.5"), {"singularity_tolerance"},
                  "singularity tolerance above 1");
  expect_rejected(with_value("friction", "viscous", "[0, 0, -0.1, 0, 0]"), {"friction.viscous[2]"},
                  "negative viscous friction");
  expect_rejected(with_value("friction", "coulomb_velocity", "0"), {"friction.coulomb_velocity"},
                  "zero coulomb velocity");
}

TEST(RobotYaml, LoadModelOnMissingFileNamesThePath) {
  const std::string path = "/nonexistent-dir-mpm-test/robot-does-not-exist.yaml";
  try {
    mpm::load_model(path);
    ADD_FAILURE() << "load_model accepted a nonexistent path";
  } catch (const mpm::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
    EXPECT_EQ(e.input(), path);
  }
  // A directory is not a robot file either.
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    mpm::load_model(dir);
    ADD_FAILURE() << "load_model accepted a directory";
  } catch (const mpm::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos) << e.what();
  }
}

TEST(RobotYaml, LoadModelNamesTheFileInValidationErrors) {
  const auto path = std::filesystem::temp_directory_path() / ("mpm-test-robot-" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream out(path);
    out << with_value("geometry", "u", "-1");
  }
  try {
    mpm::load_model(path.string());
    ADD_FAILURE() << "accepted geometry.u = -1";
  } catch (const mpm::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("geometry.u"), std::string::npos) << msg;
  }
  std::filesystem::remove(path);
}

// ---- the default robot --------------------------------------------------------------------------

TEST(RobotYaml, EmbeddedModelEqualsShippedFile) {
  const mpm::Model shipped = mpm::load_model(shipped_robot_path());
  expect_models_equal(mpm::default_model(), shipped);
  // Embedded verbatim: the same text, so a stale build (file edited, not re-embedded) shows here.
  EXPECT_EQ(mpm::default_model_yaml(), read_file(shipped_robot_path()));
}

TEST(RobotYaml, DefaultModelHasTheThesisNumbers) {
  // SPEC.md §1 (thesis Ch. 5.3.2 and 5.2.1).
  const mpm::Model& m = mpm::default_model();
  EXPECT_DOUBLE_EQ(m.geometry.a, 0.2);
  EXPECT_DOUBLE_EQ(m.geometry.b, 0.2);
  EXPECT_DOUBLE_EQ(m.geometry.e, 0.16);
  EXPECT_DOUBLE_EQ(m.geometry.u, 0.12);
  EXPECT_DOUBLE_EQ(m.geometry.d, 0.4);
  EXPECT_DOUBLE_EQ(m.geometry.h, 0.2);
  EXPECT_DOUBLE_EQ(m.geometry.r, 0.08);
  EXPECT_DOUBLE_EQ(m.geometry.l_a, 0.2);
  EXPECT_DOUBLE_EQ(m.geometry.l_b, 0.1);
  EXPECT_DOUBLE_EQ(m.inertia.m_a, 0.2);
  EXPECT_DOUBLE_EQ(m.inertia.m_b, 0.5);
  EXPECT_DOUBLE_EQ(m.inertia.m_p, 0.8);
  EXPECT_DOUBLE_EQ(m.inertia.m_c, 7.5);
  EXPECT_DOUBLE_EQ(m.inertia.I_p, 0.00034);
  EXPECT_DOUBLE_EQ(m.inertia.I_c, 0.13982);
  EXPECT_DOUBLE_EQ(m.inertia.I_f, 0.00045);
  EXPECT_DOUBLE_EQ(m.gravity, 9.81);
  for (int i = 0; i < 2; ++i) {
    EXPECT_DOUBLE_EQ(m.limits.q_min[i], -10.0) << "wheel " << i;
    EXPECT_DOUBLE_EQ(m.limits.q_max[i], 10.0) << "wheel " << i;
  }
  for (int i = 2; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(m.limits.q_min[i], 0.65) << "Delta joint " << i;
    EXPECT_DOUBLE_EQ(m.limits.q_max[i], 1.65) << "Delta joint " << i;
  }
  // The limits the thesis does not give are mpmplan's choice: only check they are sane.
  for (int i = 0; i < 5; ++i) {
    EXPECT_GT(m.limits.qd_max[i], 0);
    EXPECT_GT(m.limits.qdd_max[i], 0);
    EXPECT_GT(m.limits.qddd_max[i], 0);
    EXPECT_LT(m.limits.tau_min[i], 0);
    EXPECT_GT(m.limits.tau_max[i], 0);
  }
  EXPECT_GT(m.limits.h_min, 0);
  EXPECT_GT(m.limits.h_max, m.limits.h_min);
  EXPECT_EQ(m.dynamics, mpm::DynamicsVariant::coupled);
}

// ---- round trip ---------------------------------------------------------------------------------

TEST(RobotYaml, RoundTripOfTheDefaultModelIsExact) {
  const mpm::Model& m = mpm::default_model();
  const mpm::Model back = mpm::model_from_yaml(mpm::model_to_yaml(m), "round trip");
  expect_models_equal(m, back);
}

TEST(RobotYaml, RoundTripOfAnEditedModelIsExact) {
  // Values that need all 17 significant digits, non-zero friction, the other dynamics variant,
  // and a name that needs quoting.
  mpm::Model m = mpm::default_model();
  m.name = "my robot: v2 # edited";
  m.geometry.a = 1.0 / 3.0;
  m.geometry.e = 0.1 + 0.2;
  m.geometry.l_a = -std::nextafter(0.2, 1.0);
  m.geometry.l_b = 0.0;
  m.inertia.I_p = 3.4e-4 * (1 + 1e-15);
  m.inertia.m_c = 1e10 / 3.0;
  m.limits.q_min[2] = std::nextafter(0.65, 0.0);
  m.limits.tau_max[4] = std::sqrt(2.0);
  m.limits.h_min = 1e-300 * 3;
  m.limits.h_max = 2.0 / 7.0;
  m.friction.viscous << 0.01, 0.02, 1.0 / 7.0, 0, 0.5;
  m.friction.coulomb << 0, 0.1, 0.2, 0.3, 1.0 / 9.0;
  m.friction.coulomb_velocity = 0.003;
  m.dynamics = mpm::DynamicsVariant::thesis;
  m.gravity = 1.62;
  m.singularity_tolerance = 1e-9;
  ASSERT_NO_THROW(mpm::validate_model(m, "edited"));
  const std::string text = mpm::model_to_yaml(m);
  const mpm::Model back = mpm::model_from_yaml(text, "round trip");
  expect_models_equal(m, back);
  // And a second trip yields the same text.
  EXPECT_EQ(mpm::model_to_yaml(back), text);
}

TEST(RobotYaml, RoundTripKeepsAwkwardNames) {
  for (const std::string name : {"", "null", "true", "123", "[x]", "a\"b'c", "  padded  ", "~", "a: b", "#x", "- a",
                                 "\xC3\xA9 \xE6\xBC\xA2\xE5\xAD\x97 \xF0\x9F\xA4\x96", "back\\slash"}) {
    SCOPED_TRACE("name '" + name + "'");
    mpm::Model m = mpm::default_model();
    m.name = name;
    try {
      EXPECT_EQ(mpm::model_from_yaml(mpm::model_to_yaml(m), "round trip").name, name);
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what() << "\n" << mpm::model_to_yaml(m);
    }
  }
}

TEST(RobotYaml, NameThatWouldNotReadBackIsRefused) {
  // Each `name:` value (YAML double-quoted escapes, or raw bytes) holds something that yaml-cpp's
  // writer does not give back unchanged; the first one came from fuzz_robot_yaml.
  const std::string robot = mpm::default_model_yaml();
  const std::size_t at = robot.find("name:");
  ASSERT_NE(at, std::string::npos);
  const std::size_t eol = robot.find('\n', at);
  struct Case {
    std::string value, reason;
  };
  for (const Case& c : std::vector<Case>{{"\"a\\r\"", "control character 0xD at byte 2"},
                                         {"\"tab\\there\"", "control character 0x9 at byte 4"},
                                         {"\"\\x7F\"", "control character 0x7F"},
                                         {"\"\\x85\"", "control character 0x85"},
                                         {"\"a\\u2028b\"", "line separator"},
                                         {"\"\\uFEFF\"", "byte-order mark"},
                                         {"\"\\uFDD0\"", "noncharacter"},
                                         {"\"\\uFFFE\"", "noncharacter"},
                                         {"x\xFF", "invalid UTF-8 at byte 2"},
                                         {"\xC0\xAF", "invalid UTF-8 at byte 1"},
                                         {"\xED\xA0\x80", "invalid UTF-8 at byte 1"},
                                         {"ab\xE6\xBC", "invalid UTF-8 at byte 3"}}) {
    const std::string text = robot.substr(0, at) + "name: " + c.value + robot.substr(eol);
    expect_rejected(text, {": name", "printable UTF-8", c.reason}, "name " + c.value);
  }
}

// ---- validate_model on models built in code -------------------------------------------------------

void expect_invalid(const mpm::Model& m, const std::vector<std::string>& fragments, const std::string& what) {
  SCOPED_TRACE(what);
  try {
    mpm::validate_model(m, "code-model");
    ADD_FAILURE() << "validate_model accepted " << what;
  } catch (const mpm::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("code-model"), std::string::npos) << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "message lacks '" << f << "': " << msg;
  }
}

TEST(RobotYaml, ValidateModelRejectsBrokenModels) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_NO_THROW(mpm::validate_model(mpm::default_model(), "code-model"));
  {
    mpm::Model m = mpm::default_model();
    m.geometry.a = -0.2;
    expect_invalid(m, {"geometry.a", "positive"}, "negative a");
  }
  {
    mpm::Model m = mpm::default_model();
    m.geometry.r = 0;
    expect_invalid(m, {"geometry.r", "positive"}, "zero wheel radius");
  }
  {
    mpm::Model m = mpm::default_model();
    m.geometry.l_b = nan;
    expect_invalid(m, {"geometry.l_b", "finite"}, "NaN l_b");
  }
  {
    mpm::Model m = mpm::default_model();
    m.inertia.m_c = nan;
    expect_invalid(m, {"inertia.m_c", "finite"}, "NaN cart mass");
  }
  {
    mpm::Model m = mpm::default_model();
    m.inertia.I_f = inf;
    expect_invalid(m, {"inertia.I_f", "finite"}, "infinite wheel inertia");
  }
  {
    mpm::Model m = mpm::default_model();
    m.inertia.m_p = -0.8;
    expect_invalid(m, {"inertia.m_p", "positive"}, "negative platform mass");
  }
  {
    mpm::Model m = mpm::default_model();
    m.limits.q_min[3] = 2.0;
    expect_invalid(m, {"limits.q_min[3]", "inverted"}, "q_min[3] > q_max[3]");
  }
  {
    mpm::Model m = mpm::default_model();
    m.limits.tau_max[0] = m.limits.tau_min[0];
    expect_invalid(m, {"limits.tau_min[0]", "inverted"}, "tau_min[0] == tau_max[0]");
  }
  {
    mpm::Model m = mpm::default_model();
    m.limits.q_max[1] = nan;
    expect_invalid(m, {"limits.q_max", "finite"}, "NaN q_max[1]");
  }
  {
    mpm::Model m = mpm::default_model();
    m.limits.qdd_max[4] = 0;
    expect_invalid(m, {"limits.qdd_max[4]", "positive"}, "zero qdd_max[4]");
  }
  {
    mpm::Model m = mpm::default_model();
    m.limits.h_max = m.limits.h_min / 2;
    expect_invalid(m, {"limits.h_min", "inverted"}, "h_max < h_min");
  }
  {
    mpm::Model m = mpm::default_model();
    m.limits.h_min = 0;
    expect_invalid(m, {"limits.h_min"}, "h_min = 0");
  }
  {
    mpm::Model m = mpm::default_model();
    m.friction.coulomb[2] = -1;
    expect_invalid(m, {"friction.coulomb[2]"}, "negative Coulomb friction");
  }
  {
    mpm::Model m = mpm::default_model();
    m.gravity = nan;
    expect_invalid(m, {"gravity"}, "NaN gravity");
  }
  {
    mpm::Model m = mpm::default_model();
    m.singularity_tolerance = 1.0;
    expect_invalid(m, {"singularity_tolerance"}, "singularity tolerance 1");
  }
  {
    mpm::Model m;  // all zeros: the first rule to fail is the first length
    expect_invalid(m, {"geometry.a"}, "a default-constructed Model");
  }
}

}  // namespace
