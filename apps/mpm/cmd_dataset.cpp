// mpm dataset — datasets of offline-optimal trajectories (docs/online.md).
#include "cli_common.hpp"

namespace mpm::cli {
void add_dataset_command(CLI::App& /*app*/, std::vector<Command>& /*out*/) {}
}  // namespace mpm::cli
