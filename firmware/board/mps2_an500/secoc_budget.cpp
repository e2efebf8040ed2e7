// SPDX-License-Identifier: BSD-3-Clause
// Linked into svfc_m7_product_secoc only: the product image plus what the SecOC module costs once it is
// wired in (the engine, a Sender per actuator ID, a Receiver for each sensor frame ID and the sample
// authenticator, and every entry point), so that the 128 KiB / 32 KiB budget and the heap/exception-free
// link are proven with the module inside. The linker keeps svfc_secoc_budget() (-Wl,--undefined); the
// product never calls it.
#include "svfc/hal/secoc/secoc.hpp"

namespace {
namespace secoc = svfc::hal::secoc;
secoc::PortableCmac g_engine;
secoc::Sender g_actuators[5] = {
    {g_engine, 0x0A0, secoc::kActuatorProfile, secoc::FreshnessCounter::for_epoch(1)},
    {g_engine, 0x0A1, secoc::kActuatorProfile, secoc::FreshnessCounter::for_epoch(1)},
    {g_engine, 0x0A2, secoc::kActuatorProfile, secoc::FreshnessCounter::for_epoch(1)},
    {g_engine, 0x0A3, secoc::kActuatorProfile, secoc::FreshnessCounter::for_epoch(1)},
    {g_engine, 0x0A4, secoc::kActuatorProfile, secoc::FreshnessCounter::for_epoch(1)},
};
secoc::Receiver g_sample{g_engine, 0x113, secoc::kSensorSampleProfile};
}  // namespace

extern "C" int svfc_secoc_budget(svfc::hal::CanFrame* f, const std::uint8_t* key) {
  secoc::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = key[i];
  int r = static_cast<int>(g_engine.set_key(k));
  for (auto& s : g_actuators) r += static_cast<int>(s.protect(*f));
  std::uint8_t sync[secoc::kSyncMessageBytes];
  r += static_cast<int>(g_actuators[0].sync_message(key, 8, sync));
  const secoc::Segment seg[3] = {{f[0].data.data(), 8}, {f[1].data.data(), 8}, {f[2].data.data(), 8}};
  r += static_cast<int>(g_sample.verify(seg, 3, f[3].data.data(), 8));
  r += static_cast<int>(g_sample.accept_sync(sync, sizeof sync, key, 8));
  return r;
}
