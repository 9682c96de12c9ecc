// mpm train, mpm online — the AL-ANFIS online planner (docs/online.md).
#include "cli_common.hpp"

namespace mpm::cli {
void add_online_commands(CLI::App& /*app*/, std::vector<Command>& /*out*/) {}
}  // namespace mpm::cli
