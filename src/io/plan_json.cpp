// JSON and CSV forms of plan results (helper-owned).
#include "mpm/planning/planner.hpp"
