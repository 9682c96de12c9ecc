// libFuzzer target: the task YAML loader, mpm::task_from_yaml (what `mpm plan TASK` reads), and
// the semantic checks against the embedded robot, planning::validate_task (closed-form
// kinematics only: cheap). The planner is never run.
// Accepted: task_to_yaml reads back to the same task, and validate_task gives the same verdict
// on the copy. Rejected: mpm::InputError naming the source. Anything else aborts.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "mpm/io/task_yaml.hpp"
#include "mpm/model/model.hpp"
#include "mpm/planning/task.hpp"

namespace {

// The verdict of validate_task: "" when accepted, else the message.
std::string verdict(const mpm::planning::Task& task) {
  try {
    const mpm::Model model = mpm::planning::apply_limit_overrides(mpm::default_model(), task);
    mpm::planning::validate_task(model, task);
    return "";
  } catch (const mpm::InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    mpm_fuzz::fail_unexpected("validate_task", e);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string kSource = "fuzz-task.yaml";
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto loaded = mpm_fuzz::load_or_refuse(
      "task_from_yaml", kSource, [&](const std::string& source) { return mpm::task_from_yaml(text, source); });
  if (!loaded) return 0;
  const mpm::planning::Task& task = *loaded;
  const std::string v = verdict(task);
  // The written form must load again, to the same task (compared by its written form).
  const std::string yaml = mpm::task_to_yaml(task);
  try {
    const mpm::planning::Task back = mpm::task_from_yaml(yaml, "round trip");
    mpm_fuzz::require(mpm::task_to_yaml(back) == yaml, "task_to_yaml -> task_from_yaml changes the task:\n" + yaml);
    mpm_fuzz::require(verdict(back) == v, "validate_task differs on the round-tripped task:\n" + yaml);
  } catch (const std::exception& e) {
    mpm_fuzz::fail(std::string("task_to_yaml of an accepted task does not load again: ") + e.what() + "\n" + yaml);
  }
  return 0;
}
