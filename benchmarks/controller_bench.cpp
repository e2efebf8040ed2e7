// Controller cost: one Controller::step() in float and double, and a whole 10 s paper-4.1 closed loop.
#include <benchmark/benchmark.h>

#include "svfc/core/controller.hpp"
#include "svsim/runners/closed_loop.hpp"

namespace {

template <typename T> void BM_ControllerStep(benchmark::State& st) {
  svfc::core::Controller<T> ctl(svfc::core::ControllerConfig{});
  const svfc::core::SinusoidReference<T> ref(svfc::core::kPaperReference);
  svfc::core::Measurement<T> m;
  m.euler_rad = svfc::core::Vec3<T>(T(0.1), T(0.02), T(-0.01));
  m.omega_body_rad_s = svfc::core::Vec3<T>(T(0.3), T(-0.1), T(0.05));
  m.w_body_m_s = T(0.5);
  long k = 0;
  for (auto _ : st) {
    // A slowly changing measurement keeps the trigger and observer on realistic paths.
    m.euler_rad.x() = T(0.1) + T(1e-6) * T(k % 1000);
    const svfc::core::StepResult<T> r = ctl.step(m, ref.at(static_cast<double>(k % 10000) * 1e-3));
    benchmark::DoNotOptimize(r);
    ++k;
  }
}
BENCHMARK(BM_ControllerStep<float>);
BENCHMARK(BM_ControllerStep<double>);

void BM_ClosedLoopPaper41(benchmark::State& st) {
  const svsim::Scenario& sc = svsim::find_scenario("paper-4.1");
  svsim::SimConfig cfg{};
  svsim::finalize(cfg);
  for (auto _ : st) benchmark::DoNotOptimize(svsim::run_closed_loop(cfg, sc, {}));
  st.SetLabel("10 s, dt 1 ms, plant 0.1 ms");
}
BENCHMARK(BM_ClosedLoopPaper41)->Unit(benchmark::kMillisecond);

}  // namespace
