// SPDX-License-Identifier: BSD-3-Clause
// 10,000 closed-loop steps with every heap entry point counted and Eigen's run-time malloc check armed
// around Controller::step(): any allocation in the control step fails the test.
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cstdlib>

#include "counting_allocator.hpp"

#include "svfc/core/controller.hpp"
#include "svsim/plant/plant.hpp"

using svfc::test::g_allocations;
using svfc::test::g_armed;

namespace {

template <typename T> void run_closed_loop_without_allocation(bool conditioned = false) {
  svfc::core::ControllerConfig cfg{};
  if (conditioned) {  // a declared sensor noise: the measurement conditioning runs in every step
    cfg.sensing.rate_noise_rad_s = {2e-3, 2e-3, 2e-3};
    cfg.sensing.attitude_noise_rad = {1.7e-4, 1.7e-4, 1.7e-4};
    cfg.sensing.velocity_noise_m_s = 1e-2;
  }
  svfc::core::Controller<T> ctl(cfg);
  ASSERT_EQ(ctl.conditioner().active(), conditioned);
  const svfc::core::SinusoidReference<T> ref(svfc::core::kPaperReference);
  svsim::PlantConfig pc{};
  const svsim::Plant plant(pc);
  svsim::State x = svsim::initial_state(pc, svsim::Vec3(0.1, 0.0, 0.0));
  svsim::Vec5 u = svsim::Vec5::Zero();
  long sends = 0;
  // The counter works: an allocation while armed is seen.
  g_armed = true;
  void* volatile probe = std::malloc(16);  // volatile: the compiler may not elide the pair
  g_armed = false;
  std::free(probe);
  ASSERT_EQ(g_allocations.exchange(0), 1) << "the allocation counter does not see malloc";

  for (int k = 0; k < 10000; ++k) {
    svfc::core::Measurement<T> m;
    m.euler_rad = x.template segment<3>(svsim::kPhi).template cast<T>();
    m.omega_body_rad_s = x.template segment<3>(svsim::kP).template cast<T>();
    m.v_body_m_s = T(x(svsim::kV));
    m.w_body_m_s = T(x(svsim::kW));
    const svfc::core::Reference<T> r = ref.at(k * 1e-3);
    Eigen::internal::set_is_malloc_allowed(false);
    g_armed = true;
    const svfc::core::StepResult<T>& out = ctl.step(m, r);
    g_armed = false;
    Eigen::internal::set_is_malloc_allowed(true);
    ASSERT_EQ(out.status, svfc::Status::ok) << "step " << k;
    if (out.send) {
      u = out.u_rad.template cast<double>();
      ++sends;
    }
    plant.advance(k * 1e-3, x, u, 1e-3);
  }
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(sends, 100);
}

TEST(NoAllocation, TenThousandClosedLoopStepsDouble) { run_closed_loop_without_allocation<double>(); }
TEST(NoAllocation, TenThousandClosedLoopStepsFloat) { run_closed_loop_without_allocation<float>(); }
TEST(NoAllocation, TenThousandConditionedClosedLoopStepsDouble) { run_closed_loop_without_allocation<double>(true); }
TEST(NoAllocation, TenThousandConditionedClosedLoopStepsFloat) { run_closed_loop_without_allocation<float>(true); }

}  // namespace
