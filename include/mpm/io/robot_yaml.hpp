#pragma once
/// \file
/// Robot files (YAML). Format: examples/robots/thesis.yaml and docs/robot-file.md.
/// Unknown keys, missing required keys, wrong types, non-finite values, non-positive lengths or
/// masses and inverted limits throw mpm::InputError naming the file and the key.
#include <string>

#include "mpm/io/error.hpp"
#include "mpm/model/model.hpp"

namespace mpm {

/// Parses a robot from YAML text; `source` names it in error messages (e.g. the file name).
Model model_from_yaml(const std::string& text, const std::string& source);

/// Reads and parses a robot file.
Model load_model(const std::string& path);

/// Checks a model built in code with the same rules as the loader; `source` prefixes messages.
void validate_model(const Model& model, const std::string& source);

/// The model as YAML text that model_from_yaml reads back to the same Model.
std::string model_to_yaml(const Model& model);

}  // namespace mpm
