// libFuzzer target: the learned-model loaders, each on the same input written to a private
// scratch file: learning::load_anfis (an ANFIS, docs/anfis.md), learning::load_nefik (what
// `mpm nefik eval|ik --model` read) and planning::load_online_model (what `mpm online --model`
// reads; its "anfis" object goes through the same anfis_from_json).
// Accepted: the model's JSON form reads back; the ANFIS evaluates at its domain's centre; a NeFIK
// or online model made for the embedded robot answers one query (nefik_ik; online_plan when
// N <= 50, so that the precomputed maps stay small). Rejected: mpm::InputError naming the file.
// Anything else aborts (fuzz_common.hpp).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "mpm/io/json.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/learning/anfis.hpp"
#include "mpm/learning/nefik.hpp"
#include "mpm/model/model.hpp"
#include "mpm/planning/online.hpp"
#include "mpm/planning/task.hpp"

namespace {

namespace ln = mpm::learning;
namespace pl = mpm::planning;

void check_anfis(const ln::Anfis& a, const char* what) {
  try {
    (void)ln::anfis_from_json(ln::anfis_to_json(a), "round trip");
  } catch (const std::exception& e) {
    mpm_fuzz::fail(std::string(what) + ": anfis_to_json of an accepted ANFIS does not read back: " + e.what());
  }
  mpm_fuzz::require(a.inputs() >= 1 && a.outputs() >= 1 && a.rules() >= 1,
                    std::string(what) + ": empty ANFIS accepted");
  ln::AnfisWorkspace ws(a);
  const Eigen::VectorXd x = 0.5 * (a.domain_min + a.domain_max);
  const Eigen::VectorXd& y = ln::evaluate(a, ws, x);
  mpm_fuzz::require(y.size() == a.outputs(), std::string(what) + ": evaluate gives the wrong number of outputs");
  (void)ln::in_domain(a, x);
}

void anfis(const std::string& path) {
  const auto a = mpm_fuzz::load_or_refuse("load_anfis", path, ln::load_anfis);
  if (a) check_anfis(*a, "load_anfis");
}

void nefik(const std::string& path) {
  const auto loaded =
      mpm_fuzz::load_or_refuse("load_nefik", path, [](const std::string& p) { return ln::load_nefik(p); });
  if (!loaded) return;
  const ln::NefikModel& m = *loaded;
  check_anfis(m.anfis, "load_nefik");
  mpm_fuzz::must_read_back("nefik_to_json", [&] { return ln::nefik_from_json(ln::nefik_to_json(m), "round trip"); });
  const mpm::Model& model = mpm::default_model();
  try {
    ln::check_nefik_robot(model, m, path);
  } catch (const mpm::InputError& e) {
    mpm_fuzz::check_names_input("check_nefik_robot", e, path);
    return;
  }
  // One query at the thesis start's platform position (what `mpm nefik ik` does).
  mpm::Data data(model);
  if (mpm::forward_kinematics(model, data, mpm::BasePose{}, pl::thesis_case(pl::ThesisCase::time_energy).start_q) !=
      mpm::FkFailure::none)
    mpm_fuzz::fail("the thesis start does not assemble");
  ln::NefikWorkspace ws(m);
  (void)ln::nefik_ik(model, m, ws, data.platform);
  (void)ln::nefik_in_domain(model, m, data.platform);
}

void online(const std::string& path) {
  const auto loaded = mpm_fuzz::load_or_refuse("load_online_model", path, pl::load_online_model);
  if (!loaded) return;
  const pl::OnlineModel& om = *loaded;
  check_anfis(om.anfis, "load_online_model");
  mpm_fuzz::must_read_back("online_model_to_json",
                           [&] { return pl::online_model_from_json(pl::online_model_to_json(om), "round trip"); });
  const mpm::Model& model = mpm::default_model();
  if (om.robot_digest != mpm::model_digest(model) || om.N > 50) return;
  // One query: the thesis's case (what `mpm online --from ... --to ...` does).
  const pl::Task task = pl::thesis_case(pl::ThesisCase::time_energy);
  pl::OnlineWorkspace ws(om);
  try {
    const pl::OnlineResult r = pl::online_plan(model, om, ws, task.start_q, task.goal.q);
    (void)pl::online_result_to_json(r, path);
  } catch (const mpm::InputError&) {
  } catch (const std::exception& e) {
    mpm_fuzz::fail_unexpected("online_plan", e);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = mpm_fuzz::write_input("model.json", data, size);
  anfis(path);
  nefik(path);
  online(path);
  return 0;
}
