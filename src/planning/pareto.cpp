// The time–energy Pareto front. Stub until implemented.
#include <stdexcept>

#include "mpm/planning/planner.hpp"

namespace mpm::planning {
std::vector<ParetoPoint> pareto_front(const Model&, const Task&, int) {
  throw std::runtime_error("pareto_front not implemented yet");
}
}  // namespace mpm::planning
