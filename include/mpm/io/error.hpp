#pragma once
/// \file
/// The one exception type for errors a user can cause (bad files, bad values). Its message
/// names the input (file, key, argument) and the reason.
#include <stdexcept>
#include <string>

namespace mpm {

class InputError : public std::runtime_error {
 public:
  InputError(std::string input, const std::string& reason)
      : std::runtime_error(input + ": " + reason), input_(std::move(input)) {}
  const std::string& input() const { return input_; }

 private:
  std::string input_;
};

}  // namespace mpm
