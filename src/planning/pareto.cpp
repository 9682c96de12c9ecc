// The time–energy Pareto front (SPEC §5 "beyond the thesis").
//
// Normalisation. Duration T and energy E = sum_k tau_k^T tau_k h_k have different units and
// magnitudes, so the sweep weighs each by its single-objective optimum:
//   1. min-time anchor:   U = 0, w_t = 1 (Q = 0, delta = 0)  ->  T* = its duration;
//   2. min-energy anchor: U = I, w_t = 0 (Q = 0, delta = 0)  ->  E* = its energy;
//   3. for alpha = 1, 1 - 1/(K-1), ..., 0 (K points):
//        w_t = alpha / T*,  U = (1 - alpha) / E* * I,  Q and delta from the task,
//      i.e. cost = alpha T/T* + (1 - alpha) E/E* (+ the task's kinetic and singularity terms).
// Each point is warm-started from the previous one along alpha (the first from the min-time
// anchor); after a failed point the last converged result is the warm start. The energy
// reported for each point is the same left-knot sum the planner's cost uses,
// E = sum_{k=0}^{N-1} tau_k^T tau_k h_k, whatever U the point was solved with.
#include <cmath>
#include <string>

#include "mpm/io/error.hpp"
#include "mpm/planning/planner.hpp"

namespace mpm::planning {
namespace {

double knot_energy(const PlanResult& r) {
  double e = 0;
  for (size_t k = 0; k + 1 < r.knots.size(); ++k) e += r.knots[k].tau.squaredNorm() * r.knots[k].h;
  return e;
}

bool usable_normaliser(double v) { return std::isfinite(v) && v > 0; }

// An anchor with no usable optimum (e.g. a task infeasible before solving, with no trajectory)
// leaves nothing to normalise by: every point reports that anchor's failed result as its own.
std::vector<ParetoPoint> failed_front(const PlanResult& anchor, const char* what, int points) {
  std::vector<ParetoPoint> front;
  for (int i = 0; i < points; ++i) {
    ParetoPoint p;
    p.weight_time = i == points - 1 ? 0.0 : 1.0 - static_cast<double>(i) / (points - 1);
    p.weight_energy = 1 - p.weight_time;
    p.result = anchor;
    if (p.result.status == "converged") p.result.status = "numerical_error";
    p.result.message = std::string("the ") + what + " anchor gave no usable optimum (status " + anchor.status +
                       (anchor.message.empty() ? "" : ": " + anchor.message) + ")";
    p.duration = p.result.duration;
    p.energy = knot_energy(p.result);
    p.status = p.result.status;
    front.push_back(std::move(p));
  }
  return front;
}

}  // namespace

std::vector<ParetoPoint> pareto_front(const Model& model, const Task& task, int points) {
  // Each point is a solve; the front is reserved up front (stable warm-start addresses).
  if (points < 2 || points > 1000) throw InputError("points", "must lie in [2, 1000], got " + std::to_string(points));

  Task anchor = task;
  anchor.weights.Q.setZero();
  anchor.weights.delta = 0;

  anchor.weights.U.setZero();
  anchor.weights.w_t = 1;
  const PlanResult min_time = plan(model, anchor);
  const double t_star = min_time.duration;
  if (!usable_normaliser(t_star)) return failed_front(min_time, "minimum-time", points);

  anchor.weights.U.setOnes();
  anchor.weights.w_t = 0;
  const PlanResult min_energy = plan(model, anchor, PlanOptions{&min_time});
  const double e_star = knot_energy(min_energy);
  if (!usable_normaliser(e_star)) return failed_front(min_energy, "minimum-energy", points);

  std::vector<ParetoPoint> front;
  front.reserve(points);
  Task sweep = task;
  const PlanResult* warm = &min_time;
  for (int i = 0; i < points; ++i) {
    const double alpha = i == points - 1 ? 0.0 : 1.0 - static_cast<double>(i) / (points - 1);
    sweep.weights.w_t = alpha / t_star;
    sweep.weights.U.setConstant((1 - alpha) / e_star);
    ParetoPoint p;
    p.weight_time = alpha;
    p.weight_energy = 1 - alpha;
    PlanOptions options;
    options.warm_start = warm;
    p.result = plan(model, sweep, options);
    p.duration = p.result.duration;
    p.energy = knot_energy(p.result);
    p.status = p.result.status;
    front.push_back(std::move(p));
    if (front.back().status == "converged") warm = &front.back().result;  // reserve(): stable address
  }
  return front;
}

}  // namespace mpm::planning
