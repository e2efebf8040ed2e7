// Runs N controller steps (argv[1], default 1000) of the given scalar (argv[2]: float|double) so that
// callgrind's instruction count per step is (total(N2) - total(N1)) / (N2 - N1): repeatable, unlike time.
#include <cstdlib>
#include <cstring>

#include "svfc/core/controller.hpp"

namespace {
template <typename T> T run(long n) {
  svfc::core::Controller<T> ctl(svfc::core::ControllerConfig{});
  const svfc::core::SinusoidReference<T> ref(svfc::core::kPaperReference);
  svfc::core::Measurement<T> m;
  m.euler_rad = svfc::core::Vec3<T>(T(0.1), T(0.02), T(-0.01));
  m.omega_body_rad_s = svfc::core::Vec3<T>(T(0.3), T(-0.1), T(0.05));
  m.w_body_m_s = T(0.5);
  T acc = T(0);
  for (long k = 0; k < n; ++k) {
    m.euler_rad.x() = T(0.1) + T(1e-6) * T(k % 1000);
    acc += ctl.step(m, ref.at(static_cast<double>(k) * 1e-3)).u_rad(0);
  }
  return acc;
}
}  // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 1000;
  const bool single = argc > 2 && std::strcmp(argv[2], "float") == 0;
  const double r = single ? static_cast<double>(run<float>(n)) : run<double>(n);
  return r == 12345.678 ? 1 : 0;  // keeps the result alive
}
