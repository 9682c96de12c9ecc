// mpm nefik train|eval — learned inverse kinematics of the Delta (docs/online.md).
#include "cli_common.hpp"

namespace mpm::cli {
void add_nefik_command(CLI::App& /*app*/, std::vector<Command>& /*out*/) {}
}  // namespace mpm::cli
