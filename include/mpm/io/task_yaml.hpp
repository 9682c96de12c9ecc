#pragma once
/// \file
/// Task files (YAML), validated like robot files: unknown keys, missing required keys, wrong
/// types, NaN/inf, inverted limits throw mpm::InputError naming the file and the key. The
/// semantic checks that need the robot (start inside the limits, goal reachable) are
/// mpm::planning::validate_task. Format: docs/task-file.md and examples/tasks/.
#include <string>

#include "mpm/io/error.hpp"
#include "mpm/planning/task.hpp"

namespace mpm {

/// Parses a task from YAML text; `source` names it in messages (e.g. the file name).
planning::Task task_from_yaml(const std::string& text, const std::string& source);

/// Reads and parses a task file. A relative `robot:` path is resolved against the file's folder.
planning::Task load_task(const std::string& path);

/// Writes every field of the task as a task file that task_from_yaml reads back to the same
/// Task (doubles with 17 significant digits; free via-point times and unset knots omitted).
std::string task_to_yaml(const planning::Task& task);

}  // namespace mpm
