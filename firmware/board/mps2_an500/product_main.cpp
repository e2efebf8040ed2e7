// SPDX-License-Identifier: BSD-3-Clause
// The product image: the control node (core + CAN protocol) over the board's CAN driver (board_can.hpp),
// paced by the sensor samples and watched by a 10 kHz SysTick (SamplePacer, docs/model.md 5.6: the same rules
// as svfc --mode realtime). The loop sleeps until an interrupt (the tick, or the CAN controller's receive
// interrupt of a port's driver), drains the bus, and runs a step when a new sample is complete or the watchdog
// has expired. This is the flash/RAM budget image; it runs until reset. Built with SVFC_PRODUCT_SECURED
// (svfc_m7_product_secured), the node speaks through a SecuredBus (authenticated frames, docs/model.md 5.4)
// with the portable AES-128-CMAC and the key and boot epoch of board_keys.hpp; the same budget holds.
#include <cstdint>

#include "board_can.hpp"
#include "svfc/app/control_node.hpp"
#include "svfc/app/pacer.hpp"
#if defined(SVFC_PRODUCT_SECURED)
#include "board_keys.hpp"
#include "svfc/hal/can/secured.hpp"
#endif

namespace {
constexpr std::uint32_t kCoreClockHz = 25'000'000U;  // MPS2 AN500
constexpr std::uint32_t kTickHz = 10'000U;           // the pacer's clock: 100 us resolution
constexpr std::uint64_t kTickNs = 1'000'000'000ULL / kTickHz;
constexpr std::uint64_t kPeriodNs = 1'000'000ULL;  // the control period of ControllerConfig{} (1 ms)
constexpr std::uintptr_t kSysTickCtrl = 0xE000E010U, kSysTickLoad = 0xE000E014U, kSysTickVal = 0xE000E018U;
volatile std::uint32_t g_ticks = 0;

svfc::board::BoardCanBus g_bus;
}  // namespace

extern "C" void SysTick_Handler() { g_ticks = g_ticks + 1; }

extern "C" int svfc_image_main() {
#if defined(SVFC_PRODUCT_SECURED)
  static svfc::hal::secoc::PortableCmac cmac;
  if (cmac.set_key(svfc::board::bus_key()) != svfc::Status::ok) return 1;
  static svfc::hal::can::SecureLink link(cmac, svfc::hal::can::SecureLinkConfig{svfc::hal::can::LinkRole::firmware,
                                                                                false, svfc::board::next_boot_epoch()});
  static svfc::hal::can::SecuredBus bus(g_bus, &link);
  static svfc::app::ControlNode<float> node(svfc::core::ControllerConfig{}, svfc::app::NodeConfig{}, bus);
  node.set_extra_rejects(&link.counters().rejects);
#else
  static svfc::app::ControlNode<float> node(svfc::core::ControllerConfig{}, svfc::app::NodeConfig{}, g_bus);
#endif
  static svfc::app::SamplePacer pacer(kPeriodNs, 0);
  *reinterpret_cast<volatile std::uint32_t*>(kSysTickLoad) = kCoreClockHz / kTickHz - 1U;
  *reinterpret_cast<volatile std::uint32_t*>(kSysTickVal) = 0;
  *reinterpret_cast<volatile std::uint32_t*>(kSysTickCtrl) = 0x7;  // core clock, interrupt, enable
  std::uint64_t ticks = 0;  // g_ticks extended to 64 bits (it wraps after 119 hours at 10 kHz)
  std::uint32_t seen = 0;
  for (;;) {
    asm volatile("wfi");
    const std::uint32_t now_ticks = g_ticks;
    ticks += now_ticks - seen;
    seen = now_ticks;
    const std::uint64_t now_ns = ticks * kTickNs;
#if defined(SVFC_PRODUCT_SECURED)
    (void)bus.service();  // sync requests while a receiver has no freshness
#endif
    if (node.poll_bus()) {
      const svfc::app::SamplePacer::Decision d =
          pacer.on_sample(static_cast<std::uint8_t>(node.last_sample_seq()), now_ns);
      if (d.run) {
        node.stamp_sample(d.k);
        node.set_reference_origin(d.origin);
        (void)node.step(d.k);
      }
    } else if (now_ns >= pacer.watchdog_ns()) {
      (void)node.step(pacer.on_watchdog(now_ns).k);
    }
  }
}
