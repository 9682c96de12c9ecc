// Downstream user of the installed mpmplan package: forward kinematics of the embedded thesis
// robot at the thesis start configuration, checked against the reference numbers of ERRATA.md.
// With an argument, the robot file at that path (the installed copy of thesis.yaml) must give
// the same numbers. Returns non-zero on any mismatch.
#include <cmath>
#include <cstdio>
#include <exception>

#include "mpm/io/robot_yaml.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/model/model.hpp"

namespace {

// ERRATA.md: platform position in frame B at th = (1.3, 0.8, 1.4).
constexpr double kReference[3] = {-0.1176100603272921, 0.013369270243835036, 0.3332355759827128};

int check(const mpm::Model& model, const char* what) {
  mpm::Data data(model);
  mpm::Vector5 q;
  q << 0, 0, 1.3, 0.8, 1.4;
  const mpm::BasePose base{1.0, 2.0, 0.5};
  const mpm::FkFailure f = mpm::forward_kinematics(model, data, base, q);
  if (f != mpm::FkFailure::none) {
    std::fprintf(stderr, "%s: forward kinematics failed: %s\n", what, mpm::to_string(f));
    return 1;
  }
  int bad = 0;
  for (int i = 0; i < 3; ++i) {
    const double err = std::abs(data.platform[i] - kReference[i]);
    std::printf("%s: platform[%d] = %.17g (reference %.17g, error %.3g)\n", what, i, data.platform[i], kReference[i],
                err);
    if (!(err <= 1e-12)) ++bad;
  }
  // World pose: b + R(phi) p with b = (x_m - l_b cos phi, y_m - l_b sin phi, h), l_b = 0.1, h = 0.2.
  const double c = std::cos(base.phi), s = std::sin(base.phi);
  const double world[3] = {base.x - 0.1 * c + c * kReference[0] - s * kReference[1],
                           base.y - 0.1 * s + s * kReference[0] + c * kReference[1], 0.2 + kReference[2]};
  for (int i = 0; i < 3; ++i) {
    const double err = std::abs(data.pose[i] - world[i]);
    if (!(err <= 1e-12)) {
      std::fprintf(stderr, "%s: pose[%d] = %.17g, expected %.17g\n", what, i, data.pose[i], world[i]);
      ++bad;
    }
  }
  if (bad) std::fprintf(stderr, "%s: %d value(s) differ from the reference\n", what, bad);
  return bad ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    int rc = check(mpm::default_model(), "embedded robot");
    if (argc > 1) rc |= check(mpm::load_model(argv[1]), argv[1]);
    if (rc == 0) std::printf("mpmplan downstream check passed\n");
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
