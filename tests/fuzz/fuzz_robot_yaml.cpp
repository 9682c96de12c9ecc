// libFuzzer target: the robot YAML loader, mpm::model_from_yaml (what `--robot FILE` reads).
// Accepted: the model passes validate_model and model_to_yaml reads back to the same model.
// Rejected: mpm::InputError naming the source. Anything else aborts (fuzz_common.hpp).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/robot_yaml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string kSource = "fuzz-robot.yaml";
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto loaded = mpm_fuzz::load_or_refuse(
      "model_from_yaml", kSource, [&](const std::string& source) { return mpm::model_from_yaml(text, source); });
  if (!loaded) return 0;
  const mpm::Model& model = *loaded;
  try {
    mpm::validate_model(model, "accepted");
  } catch (const std::exception& e) {
    mpm_fuzz::fail(std::string("an accepted robot fails validate_model: ") + e.what());
  }
  // The written form (`mpm model --yaml`) must load again, to the same model.
  const std::string yaml = mpm::model_to_yaml(model);
  try {
    const mpm::Model back = mpm::model_from_yaml(yaml, "round trip");
    mpm_fuzz::require(mpm::model_to_json(back) == mpm::model_to_json(model) && back.name == model.name,
                      "model_to_yaml -> model_from_yaml changes the model:\n" + yaml);
  } catch (const std::exception& e) {
    mpm_fuzz::fail(std::string("model_to_yaml of an accepted robot does not load again: ") + e.what() + "\n" + yaml);
  }
  return 0;
}
