#pragma once
/// \file
/// JSON and CSV forms of plan results and of the time–energy Pareto front (SPEC §7 names).
/// The CLI's `mpm plan --json` prints plan_result_to_json; `--out DIR` writes the same object to
/// DIR/trajectory.json plus knots_csv and samples_csv. Tools that read result files back use
/// plan_result_from_json, which validates the object and names the offending field.
#include <nlohmann/json.hpp>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "mpm/io/error.hpp"
#include "mpm/planning/planner.hpp"

namespace mpm {

/// The result contract of SPEC §7: `status`, `duration`, `objective` {`total`, `time`, `energy`,
/// `kinetic`, `singularity`}, `max_violation`, `iterations` {`outer`, `inner`}, `solve_time_ms`,
/// `knots` [{`t`, `h`, `q`[5], `qd`[5], `qdd`[5], `tau`[5], `base`[3], `pose`[4]}], and the
/// extras `message`, `solver`, `discretisation`, `worst_violation`, `max_violation_knots`,
/// `duration_at_max`, `binding` [{`name`, `knots`}] and `history` [{`outer`, `inner`,
/// `objective`, `feasibility`, `stationarity`, `complementarity`, `penalty`}].
/// Non-finite numbers are written as null (JSON has no NaN/inf).
nlohmann::json plan_result_to_json(const planning::PlanResult& result);

/// Reads a result object back (the inverse of plan_result_to_json; null numbers become NaN).
/// The SPEC §7 fields are required, the extras optional; unknown keys are ignored. Throws
/// InputError("<source>: <field>", reason), e.g. "out/trajectory.json: knots[3].q: expected an
/// array of 5 numbers".
planning::PlanResult plan_result_from_json(const nlohmann::json& j, const std::string& source);

/// Column header shared by knots_csv and samples_csv:
/// t,h,q_thL..q_th3,qd_thL..,qdd_thL..,tau_thL..,x_m,y_m,phi_m,x,y,z,phi
std::string plan_csv_header();

/// One row per knot (N+1 rows after the header), numbers with 17 significant digits.
std::string knots_csv(const planning::PlanResult& result);

/// One row per sample of planning::sample_plan (same columns as knots_csv).
std::string samples_csv(const std::vector<planning::Knot>& samples);

/// The normalisers of a front computed by planning::pareto_front: T* (`min_time`) and E*
/// (`min_energy`). They are recovered exactly from the weights the sweep used
/// (w_t = alpha/T*, U = (1 - alpha)/E* I): T* = alpha * duration / objective.time at the
/// alpha = 1 end, E* = (1 - alpha) * energy / objective.energy at the alpha = 0 end.
/// NaN when the front lacks such a point.
double pareto_min_time(const std::vector<planning::ParetoPoint>& points);
double pareto_min_energy(const std::vector<planning::ParetoPoint>& points);

/// {"points": [{`weight_time`, `weight_energy`, `duration`, `energy`, `status`, `message`,
/// `max_violation`}...], "min_time": T*, "min_energy": E*}.
nlohmann::json pareto_to_json(const std::vector<planning::ParetoPoint>& points);

/// weight_time,weight_energy,duration,energy,status,max_violation — one row per point.
std::string pareto_csv(const std::vector<planning::ParetoPoint>& points);

/// Writes several files so that a failure leaves every target as it was: all are written to
/// temporaries next to their targets first and renamed into place only when every one is
/// complete (never half-written; an earlier run's files survive a failed write). If a rename
/// fails (the folder changed under us), the files already renamed are put back as they were
/// (each existing target is kept under a second name until all renames succeed). `files` =
/// (path, contents). `before_rename(i)`, if given, runs just before file i is renamed (tests use
/// it to change the folder at that moment).
void write_files_atomic(const std::vector<std::pair<std::string, std::string>>& files,
                        const std::function<void(size_t)>& before_rename = {});

}  // namespace mpm
