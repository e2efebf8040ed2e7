// SPDX-License-Identifier: BSD-3-Clause
// One lockstep step of the firmware's side (svfc/app/lockstep.hpp, step 2), without an OS: the Linux svfc
// and the board's processor-in-the-loop image run the same function, each with its own clock and its own
// way to wait for the bus. Receive until every frame the tick names has been seen (draining everything else
// too, at most kPollBudget frames beyond them) or the grace time passes (checked after every frame, so a flood
// cannot stall the step: what is still missing was lost on the bus), run the step, and fill the
// acknowledgement: the frames as they went on the wire and the controller's internals. No heap; O(frames).
#pragma once

#include <cstddef>
#include <cstdint>

#include "svfc/app/control_node.hpp"
#include "svfc/app/lockstep.hpp"
#include "svfc/hal/can/secured.hpp"

namespace svfc::app {

/// The frames a lockstep tick names, matched against every frame taken from the bus (before verification:
/// the tick names what is on the wire). Installed as the SecuredBus's observer.
struct TickMatch {
  const LockstepTick* tick = nullptr;
  bool seen[kMaxTickFrames] = {};
  std::uint32_t pending = 0;
  static void observe(void* self, const hal::CanFrame& f) noexcept {
    auto* m = static_cast<TickMatch*>(self);
    if (m->tick == nullptr) return;
    const FrameTag t = tag_of(f);
    for (std::uint32_t i = 0; i < m->tick->frames; ++i) {
      if (!m->seen[i] && m->tick->tag[i] == t) {
        m->seen[i] = true;
        --m->pending;
        return;
      }
    }
  }
};

/// Rejections of the node and of the authentication layer together.
[[nodiscard]] inline std::uint32_t rejected_total(const NodeCounters& c, const hal::can::SecuredBus& bus) noexcept {
  return c.rejects.total() + (bus.link() != nullptr ? bus.link()->counters().rejects.total() : 0U);
}

/// Step k of a lockstep run: `tick` is the simulator's (already checked: kind tick, step k, its tags
/// complete), `match` the observer installed on `bus`. `now_ns()` is the firmware's clock; `wait()` idles
/// until the bus may have a frame (a bounded wait: wait_readable on Linux, wfi on the board). Returns the
/// acknowledgement to send.
template <typename T, typename Now, typename Wait>
LockstepAck lockstep_step(ControlNode<T>& node, hal::can::SecuredBus& bus, const LockstepTick& tick, std::uint64_t k,
                          TickMatch& match, std::uint64_t grace_ns, Now now_ns, Wait wait) noexcept {
  match = TickMatch{};
  match.tick = &tick;
  match.pending = tick.frames;
  const std::uint64_t give_up = now_ns() + grace_ns;
  std::size_t after_match = 0;
  while (true) {
    hal::CanFrame f;
    const Status s = bus.receive(f);
    if (s == Status::ok) {
      if (node.on_frame(f)) node.stamp_sample(k);
      if (match.pending == 0 && ++after_match >= kPollBudget) break;  // the rest: next step
      if (now_ns() > give_up) break;
      continue;
    }
    if (match.pending == 0 || now_ns() > give_up) break;
    wait();
  }
  const std::uint32_t pending = match.pending;
  (void)bus.service();  // a receiver that lost its freshness (faults) asks for a sync
  bus.clear_wire_log();
  const StepOutcome out = node.step(k);
  const core::StepResult<T>& r = node.last_result();
  LockstepAck ack;
  ack.step = static_cast<std::uint32_t>(k);
  ack.status = static_cast<std::uint8_t>(out.status);
  ack.event = out.event ? 1 : 0;
  ack.mode = static_cast<std::uint8_t>(out.mode);
  ack.tx_failures = out.tx_failures;
  ack.sample_seq = node.last_sample_seq();
  ack.missing = static_cast<std::uint16_t>(pending > 0xFFFF ? 0xFFFF : pending);
  // The frames as they went on the wire (secured when authentication is on).
  ack.frames = static_cast<std::uint32_t>(bus.wire_log_count());
  for (std::size_t i = 0; i < bus.wire_log_count() && i < kMaxAckFrames; ++i) ack.tag[i] = tag_of(bus.wire_log()[i]);
  ack.rx_rejected = rejected_total(node.counters(), bus);
  for (int i = 0; i < 3; ++i) {
    ack.tau[i] = static_cast<double>(r.tau(i));
    ack.eta[i] = static_cast<double>(r.eta(i));
    ack.z2[i] = static_cast<double>(r.z2(i));
  }
  for (int i = 0; i < 5; ++i) ack.u_demand[i] = static_cast<double>(r.u_demand_rad(i));
  for (int i = 0; i < 4; ++i) ack.achieved[i] = static_cast<double>(r.achieved(i));
  for (int i = 0; i < 3; ++i) ack.x1r[i] = static_cast<double>(r.x1r_rad(i));
  return ack;
}

}  // namespace svfc::app
