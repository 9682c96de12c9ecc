// libFuzzer target: the result-file reader, mpm::read_plan_result_file (what `mpm view`,
// `mpm simulate --trajectory` and, through the Python package, `mpm plot` read: a
// DIR/trajectory.json of `mpm plan --out DIR` or `mpm online --out DIR`), followed by what its
// readers do next: the tracker's checks, validate_plan_for_tracking (linear in the knots), and
// the viewer's scene, viewer_scene_json at 1 frame/s (which samples the plan with sample_plan),
// skipped only for a last knot time in (20 s, 6e7 s]: frames that are many but legitimate.
// Accepted: plan_result_to_json of the result reads back. Rejected: mpm::InputError naming the
// file. Anything else aborts (fuzz_common.hpp). The input is written to a private scratch file.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "mpm/control/tracking.hpp"
#include "mpm/io/plan_json.hpp"
#include "mpm/io/viewer.hpp"
#include "mpm/model/model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = mpm_fuzz::write_input("trajectory.json", nullptr, 0);
  mpm_fuzz::write_input("trajectory.json", data, size);
  const auto loaded = mpm_fuzz::load_or_refuse("read_plan_result_file", path, mpm::read_plan_result_file);
  if (!loaded) return 0;
  const mpm::planning::PlanResult& result = *loaded;
  // What the reader accepted, written again, is accepted again.
  mpm_fuzz::must_read_back("plan_result_to_json",
                           [&] { return mpm::plan_result_from_json(mpm::plan_result_to_json(result), "round trip"); });
  try {
    mpm::validate_plan_for_tracking(mpm::default_model(), result, path);
  } catch (const mpm::InputError& e) {
    mpm_fuzz::check_names_input("validate_plan_for_tracking", e, path);
  } catch (const std::exception& e) {
    mpm_fuzz::fail_unexpected("validate_plan_for_tracking", e);
  }
  // What `mpm view` computes (it names the file in front of the scene's messages).
  const double T = result.knots.empty() ? 0.0 : result.knots.back().t;
  if (!(T > 20 && T <= 6e7)) {
    mpm::ViewerOptions vo;
    vo.rate = 1;
    vo.source = path;
    try {
      (void)mpm::viewer_scene_json(mpm::default_model(), result, vo);
    } catch (const mpm::InputError&) {
    } catch (const std::exception& e) {
      mpm_fuzz::fail_unexpected("viewer_scene_json", e);
    }
  }
  return 0;
}
