// SPDX-License-Identifier: BSD-3-Clause
// The product image: the control node (core + CAN protocol) over the board's CAN path (board_can.hpp: SLCAN
// on UART0), watched by a 10 kHz SysTick. The loop sleeps until an interrupt (the tick, or a UART byte),
// drains the bus, and runs a step when a new sample is complete or the watchdog has expired (SamplePacer,
// docs/model.md 5.6: the same rules as svfc --mode realtime). It runs until reset. Built with
// SVFC_PRODUCT_SECURED (svfc_m7_product_secured), the node speaks through a SecuredBus with the portable
// AES-128-CMAC and the key and boot epoch of board_keys.hpp (authenticated frames, docs/model.md 5.4).
//
// Built with SVFC_PIL_LOCKSTEP (svfc_m7_pil), the same node, bus and drivers run the lockstep loop instead of
// the pacer: each step waits for the simulator's tick, runs lockstep_step() as the Linux svfc does, and
// answers with the acknowledgement (svfc/app/lockstep.hpp as a byte stream). The tick and acknowledgement
// travel over the debug channel, semihosting (two host files, svfc-tick and svfc-ack, FIFOs that svsim makes
// in qemu's working directory), so that the CAN path carries the protocol's frames only and each message costs
// one call, not a UART interrupt per byte. The end message ends the run with its figures (steps, the stack's
// high-water mark, the bus counters) on the console.
#include <cstdint>

#include "board_can.hpp"
#include "svfc/app/control_node.hpp"
#include "svfc/app/pacer.hpp"
#if defined(SVFC_PRODUCT_SECURED) || defined(SVFC_PIL_LOCKSTEP)
#include "svfc/hal/can/secured.hpp"
#endif
#if defined(SVFC_PRODUCT_SECURED)
#include "board_keys.hpp"
#endif
#if defined(SVFC_PIL_LOCKSTEP)
#include "semihosting.hpp"
#include "svfc/app/lockstep.hpp"
#include "svfc/app/lockstep_step.hpp"
#endif

extern "C" std::uint32_t _sstack[], _estack[];

namespace {
constexpr std::uint32_t kCoreClockHz = 25'000'000U;  // MPS2 AN500
#if defined(SVFC_PIL_LOCKSTEP)
constexpr std::uint32_t kTickHz = 1'000U;  // lockstep: the clock only bounds the grace time (1 ms resolution)
#else
constexpr std::uint32_t kTickHz = 10'000U;                    // the pacer's clock: 100 us resolution
#endif
constexpr std::uint64_t kTickNs = 1'000'000'000ULL / kTickHz;
constexpr std::uint64_t kPeriodNs = 1'000'000ULL;  // the control period of ControllerConfig{} (1 ms)
constexpr std::uintptr_t kSysTickCtrl = 0xE000E010U, kSysTickLoad = 0xE000E014U, kSysTickVal = 0xE000E018U;
constexpr std::uint32_t kStackPaint = 0x5EEDC0DEU;
volatile std::uint32_t g_ticks = 0;

/// g_ticks extended to 64 bits (it wraps after 119 hours at 10 kHz); main loop only.
std::uint64_t ticks64() noexcept {
  static std::uint64_t ticks = 0;
  static std::uint32_t seen = 0;
  const std::uint32_t now = g_ticks;
  ticks += now - seen;
  seen = now;
  return ticks;
}

volatile std::uint32_t& mmio(std::uintptr_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);  // NOLINT(performance-no-int-to-ptr): MMIO
}

/// Fill the unused stack below the current frame with a pattern; stack_high_water() finds the deepest word
/// the run overwrote.
void paint_stack() noexcept {
  std::uintptr_t sp = 0;
  asm volatile("mov %0, sp" : "=r"(sp));
  const std::uintptr_t below_frame = sp - 256U;  // (this function's own frame and its caller's stay)
  for (std::uint32_t* p = _sstack; reinterpret_cast<std::uintptr_t>(p) < below_frame; ++p) *p = kStackPaint;
}

#if defined(SVFC_PIL_LOCKSTEP)
std::uint32_t stack_high_water() noexcept {
  const std::uint32_t* p = _sstack;
  while (p < _estack && *p == kStackPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(_estack) - reinterpret_cast<std::uintptr_t>(p));
}
#endif

svfc::board::BoardCan g_can;
}  // namespace

std::uint64_t svfc::board::board_now_us() noexcept { return ticks64() * (kTickNs / 1000U); }

extern "C" void SysTick_Handler() { g_ticks = g_ticks + 1; }
extern "C" void UART0RX_Handler() { g_can.uart.on_rx_interrupt(); }
extern "C" void UART0TX_Handler() { g_can.uart.on_tx_interrupt(); }

namespace {

#if defined(SVFC_PIL_LOCKSTEP)
/// The lockstep loop (svfc/app/lockstep.hpp): ready once the host has opened the SLCAN channel, then one
/// lockstep_step() per tick until the end message. Returns the semihosting exit status.
/// The lockstep channel: two host files through semihosting, read and written whole.
struct SyncChannel {
  int tick = -1, ack = -1;
  [[nodiscard]] bool open() noexcept {
    tick = svfc::board::semihost_open("svfc-tick", false);
    ack = svfc::board::semihost_open("svfc-ack", true);
    return tick >= 0 && ack >= 0;
  }
  /// false at the end of the host file (the simulator is gone).
  [[nodiscard]] bool read_all(void* dst, std::size_t n) noexcept {
    auto* p = static_cast<std::uint8_t*>(dst);
    while (n > 0) {
      const std::size_t k = svfc::board::semihost_read(tick, p, n);
      if (k == 0) return false;
      p += k;
      n -= k;
    }
    return true;
  }
  [[nodiscard]] bool write_all(const void* src, std::size_t n) noexcept {
    const auto* p = static_cast<const std::uint8_t*>(src);
    while (n > 0) {
      const std::size_t k = svfc::board::semihost_write_bytes(ack, p, n);
      if (k == 0) return false;
      p += k;
      n -= k;
    }
    return true;
  }
};

template <typename T> int run_lockstep(svfc::app::ControlNode<T>& node, svfc::hal::can::SecuredBus& bus) {
  SyncChannel sync;
  if (!sync.open()) {
    svfc::board::semihost_write("svfc-m7: cannot open the lockstep files svfc-tick and svfc-ack\n");
    return 1;
  }
  while (!g_can.bus.is_open()) {  // the host's O (svsim, as slcand -o)
    g_can.bus.poll();
    (void)bus.service();
    asm volatile("wfi");
  }
  svfc::app::TickMatch match;
  bus.set_observer(&svfc::app::TickMatch::observe, &match);
  svfc::app::LockstepAck ready;
  ready.step = svfc::app::kLockstepReady;
  if (!sync.write_all(&ready, sizeof ready)) return 1;
  static svfc::app::LockstepTick tick;
  const auto now_ns = [] { return svfc::board::board_now_us() * 1000U; };
  const auto wait = [] { asm volatile("wfi"); };
  std::uint64_t k = 0;
  int status = 0;
  for (;; ++k) {
    if (!sync.read_all(&tick, svfc::app::kLockstepHeaderBytes)) {
      svfc::board::semihost_write("svfc-m7: the lockstep channel ended without an end message\n");
      status = 1;
      break;
    }
    if (tick.magic != svfc::app::kLockstepMagic) {
      svfc::board::semihost_write("svfc-m7: malformed lockstep message\n");
      status = 1;
      break;
    }
    if (tick.kind == svfc::app::LockstepKind::end) break;
    if (!sync.read_all(&tick.step, offsetof(svfc::app::LockstepTick, tag) - svfc::app::kLockstepHeaderBytes)) {
      status = 1;
      break;
    }
    if (tick.kind != svfc::app::LockstepKind::tick || tick.step != k || tick.frames > svfc::app::kMaxTickFrames) {
      svfc::board::semihost_write("svfc-m7: lockstep lost\n");
      status = 1;
      break;
    }
    if (!sync.read_all(tick.tag, tick.frames * sizeof(svfc::app::FrameTag))) {
      status = 1;
      break;
    }
    // The grace time of svfc's default (--grace 1 s): a frame the tick named that has not come by then is lost.
    const svfc::app::LockstepAck ack =
        svfc::app::lockstep_step(node, bus, tick, k, match, 1'000'000'000ULL, now_ns, wait);
    if (!sync.write_all(&ack, sizeof ack)) {
      status = 1;
      break;
    }
  }
  const svfc::hal::BusCounters c = g_can.bus.counters();
  const svfc::hal::slcan::SlcanCounters& l = g_can.bus.slcan_counters();
  svfc::board::semihost_write("svfc-m7: steps ");
  svfc::board::semihost_write_int(static_cast<long>(k));
  svfc::board::semihost_write(", stack high-water ");
  svfc::board::semihost_write_int(static_cast<long>(stack_high_water()));
  svfc::board::semihost_write(" bytes; bus: rx ");
  svfc::board::semihost_write_int(static_cast<long>(c.rx_frames));
  svfc::board::semihost_write(", tx ");
  svfc::board::semihost_write_int(static_cast<long>(c.tx_frames));
  svfc::board::semihost_write(", tx dropped ");
  svfc::board::semihost_write_int(static_cast<long>(c.tx_dropped));
  svfc::board::semihost_write(", rx overflow ");
  svfc::board::semihost_write_int(static_cast<long>(c.rx_overflow));
  svfc::board::semihost_write("; serial: lines rejected ");
  svfc::board::semihost_write_int(static_cast<long>(l.lines_rejected));
  svfc::board::semihost_write(", overlong ");
  svfc::board::semihost_write_int(static_cast<long>(l.line_overruns));
  svfc::board::semihost_write(", broken ");
  svfc::board::semihost_write_int(static_cast<long>(l.lines_broken));
  svfc::board::semihost_write(", byte overruns ");
  svfc::board::semihost_write_int(static_cast<long>(g_can.uart.overruns()));
  svfc::board::semihost_write("\n");
  return status;
}
#endif

/// The product's loop: paced by the sensor samples, watched by the SysTick clock. Never returns.
template <typename T, typename Bus> int run_paced(svfc::app::ControlNode<T>& node, Bus& bus) {
  static svfc::app::SamplePacer pacer(kPeriodNs, 0);
  for (;;) {
    asm volatile("wfi");
    const std::uint64_t now_ns = ticks64() * kTickNs;
    if constexpr (requires { bus.service(); }) (void)bus.service();  // sync requests while a receiver has no freshness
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

}  // namespace

extern "C" int svfc_image_main() {
  paint_stack();
#if defined(SVFC_PRODUCT_SECURED)
  static svfc::hal::secoc::PortableCmac cmac;
  if (cmac.set_key(svfc::board::bus_key()) != svfc::Status::ok) return 1;
  static svfc::hal::can::SecureLink link(cmac, svfc::hal::can::SecureLinkConfig{svfc::hal::can::LinkRole::firmware,
                                                                                false, svfc::board::next_boot_epoch()});
  static svfc::hal::can::SecuredBus bus(g_can.bus, &link);
#elif defined(SVFC_PIL_LOCKSTEP)
  static svfc::hal::can::SecuredBus bus(g_can.bus, nullptr);  // plain frames; the wire log the acks name
#else
  svfc::hal::slcan::SlcanBus& bus = g_can.bus;
#endif
  static svfc::app::ControlNode<float> node(svfc::core::ControllerConfig{}, svfc::app::NodeConfig{}, bus);
#if defined(SVFC_PRODUCT_SECURED)
  node.set_extra_rejects(&link.counters().rejects);
#endif
  mmio(kSysTickLoad) = kCoreClockHz / kTickHz - 1U;
  mmio(kSysTickVal) = 0;
  mmio(kSysTickCtrl) = 0x7;  // core clock, interrupt, enable
  g_can.uart.start();
#if defined(SVFC_PIL_LOCKSTEP)
  return run_lockstep(node, bus);
#else
  return run_paced(node, bus);
#endif
}
