// Step-count image: SVFC_STEPS controller steps (float) on a slowly varying measurement. Run it twice with
// different SVFC_STEPS under the instruction-counting plugin; the difference over the step difference is
// the guest instructions per Controller::step().
#include "semihosting.hpp"
#include "svfc/core/controller.hpp"

extern "C" int svfc_image_main() {
  using namespace svfc::core;
  Controller<float> ctl(ControllerConfig{});
  const SinusoidReference<float> ref(kPaperReference);
  Measurement<float> m;
  m.euler_rad = Vec3<float>(0.1f, 0.02f, -0.01f);
  m.omega_body_rad_s = Vec3<float>(0.3f, -0.1f, 0.05f);
  m.w_body_m_s = 0.5f;
  float acc = 0.0f;
  for (long k = 0; k < SVFC_STEPS; ++k) {
    m.euler_rad.x() = 0.1f + 1e-6f * static_cast<float>(k % 1000);
    acc += ctl.step(m, ref.at(static_cast<double>(k) * 1e-3)).u_rad(0);
  }
  svfc::board::semihost_write("steps ");
  svfc::board::semihost_write_int(SVFC_STEPS);
  svfc::board::semihost_write(" done\n");
  return acc == 12345.678f ? 1 : 0;
}
