// Task files (YAML). Stub until implemented.
#include "mpm/io/task_yaml.hpp"

namespace mpm {
planning::Task task_from_yaml(const std::string&, const std::string& source) {
  throw InputError(source, "task files are not implemented yet");
}
planning::Task load_task(const std::string& path) { return task_from_yaml("", path); }
}  // namespace mpm
