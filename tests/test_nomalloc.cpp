// The hot paths allocate nothing once Data/DynamicsData exist (the Pinocchio/aligator rule):
// a counting global operator new records every heap allocation while a flag is set.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "mpm/control/task_space.hpp"
#include "mpm/dynamics/dynamics.hpp"
#include "mpm/kinematics/kinematics.hpp"
#include "mpm/kinematics/redundancy.hpp"

#include "count_allocations.hpp"

namespace {

using mpm_test::CountAllocations;

TEST(NoMalloc, KinematicsDynamicsAndControllerDoNotAllocate) {
  const mpm::Model& model = mpm::default_model();
  mpm::Data kin(model);
  mpm::DynamicsData dyn(model);
  mpm::TaskSpaceDynamics ts;
  mpm::Vector5 q, qd, qdd;
  q << 0.1, -0.2, 1.3, 0.8, 1.4;
  qd << 0.5, -0.3, 0.4, 0.2, -0.6;
  qdd << 0.1, 0.2, 0.3, -0.4, 0.5;
  const mpm::BasePose base{0.3, -0.1, 0.7};
  mpm::TaskReference ref;
  long allocations = 0;
  double sink = 0;
  {
    CountAllocations counter;
    for (int k = 0; k < 10; ++k) {
      q[2] = 1.3 + 0.01 * k;
      ASSERT_EQ(mpm::kinematic_analysis(model, kin, base, q), mpm::FkFailure::none);
      mpm::jacobian_derivatives(model, kin, base, q);
      sink += mpm::resolve_redundancy(kin, mpm::Vector4::Ones(), qd).sum();
      sink += mpm::delta_ik(model, kin.platform).theta.sum();
      sink += mpm::inverse_dynamics(model, dyn, q, qd, qdd).sum();
      mpm::inverse_dynamics_derivatives(model, dyn, q, qd, qdd);
      sink += mpm::forward_dynamics(model, dyn, q, qd, dyn.tau).sum();
      mpm::task_space_dynamics(model, kin, dyn, base, q, qd, ts);
      ref.x.head<4>() = kin.pose;
      sink += mpm::task_space_control(ts, kin.pose, 0.0, ref, mpm::ControllerGains{}).sum();
    }
    allocations = counter.count();
  }
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(allocations, 0) << "heap allocations inside the hot paths";
}

TEST(NoMalloc, CounterSeesAllocations) {
  // The counter itself works: a std::vector does allocate.
  long allocations = 0;
  {
    CountAllocations counter;
    std::vector<double>* v = new std::vector<double>(100);
    delete v;
    allocations = counter.count();
  }
  EXPECT_GE(allocations, 2);
}

}  // namespace
