// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/runners/auth.hpp"

#include <stdexcept>

#include "svfc/hal/secoc/key_file.hpp"
#include "svsim/config/sim_config.hpp"

namespace svsim {

namespace sc = svfc::hal::secoc;
namespace can = svfc::hal::can;

AuthOptions load_auth(const std::string& key_path, const std::string& epoch_dir, bool firmware_in_process) {
  AuthOptions a;
  sc::FileReport rep;
  if (sc::load_key_file(key_path.c_str(), a.key, &rep) != svfc::Status::ok) {
    throw ConfigError(std::string("--auth-key: ") + rep.message);
  }
  const auto epoch = [&rep](const std::string& path) {
    std::uint32_t e = 0;
    if (sc::next_boot_epoch(path.c_str(), e, &rep) != svfc::Status::ok) {
      throw ConfigError(std::string("--auth-epoch-dir: ") + rep.message +
                        " (scripts/auth-provision.sh DIR makes a key and both epoch files)");
    }
    return e;
  };
  a.enabled = true;
  a.key_path = key_path;
  a.firmware_epoch_path = epoch_dir + "/svfc.epoch";
  if (!firmware_in_process) {
    // svfc advances its own file: refuse one it would refuse before anything starts (not a dead peer later).
    std::uint32_t counter = 0;
    if (sc::read_boot_epoch(a.firmware_epoch_path.c_str(), counter, &rep) != svfc::Status::ok) {
      throw ConfigError(std::string("--auth-epoch-dir: ") + rep.message +
                        " (scripts/auth-provision.sh DIR makes a key and both epoch files)");
    }
  }
  a.nodes_epoch = epoch(epoch_dir + "/svsim.epoch");
  if (firmware_in_process) a.firmware_epoch = epoch(a.firmware_epoch_path);
  return a;
}

NodeAuth::NodeAuth(const AuthOptions& a, bool can_fd) {
  if (!a.enabled) return;
  // The baseline's frames are only sized and counted, never sent: a key of its own, so no MAC is ever made
  // under the bus key for a (data ID, freshness) pair the firmware may use.
  svfc::hal::secoc::Key baseline_key{};
  for (std::size_t i = 0; i < baseline_key.size(); ++i) baseline_key[i] = static_cast<std::uint8_t>(0xB0 + i);
  if (cmac_.set_key(a.key) != svfc::Status::ok || baseline_cmac_.set_key(baseline_key) != svfc::Status::ok) {
    throw std::runtime_error("the AES-CMAC engine refused the key");
  }
  link_.emplace(cmac_, can::SecureLinkConfig{can::LinkRole::nodes, can_fd, a.nodes_epoch, 100000});
  // Only for the baseline's frame sizes and bytes: never on the bus, so its freshness is its own.
  baseline_link_.emplace(baseline_cmac_, can::SecureLinkConfig{can::LinkRole::firmware, can_fd, 1, 100000});
}

std::size_t NodeAuth::secure(const svfc::hal::CanFrame& f, svfc::hal::CanFrame (&out)[2]) {
  out[0] = f;
  if (!link_) return 1;
  bool has_auth = false;
  const svfc::Status s = link_->protect(out[0], out[1], has_auth);
  if (s != svfc::Status::ok) {
    throw std::logic_error(std::string("the nodes' secure link refused a frame: ") + svfc::to_string(s));
  }
  return has_auth ? 2 : 1;
}

svfc::hal::CanFrame NodeAuth::secure_baseline(const svfc::hal::CanFrame& f) {
  svfc::hal::CanFrame g = f, unused;
  bool has_auth = false;
  if (baseline_link_) (void)baseline_link_->protect(g, unused, has_auth);
  return g;
}

svfc::Status NodeAuth::accept(const svfc::hal::CanFrame& f, can::SecureLink::Delivery& d) {
  if (!link_) {
    d.frames[0] = f;
    d.n = 1;
    return svfc::Status::ok;
  }
  return link_->accept(f, d);
}

std::size_t NodeAuth::sync_frames(std::uint64_t now_us, svfc::hal::CanFrame* out, std::size_t capacity) {
  if (!link_) return 0;
  std::size_t n = link_->sync_requests(now_us, out, capacity);
  n += link_->take_outbox(out + n, capacity - n);
  return n;
}

nlohmann::json auth_counters_json(const can::SecureLink& l) {
  const can::SecureLinkCounters& c = l.counters();
  nlohmann::json rejected = nlohmann::json::object();
  for (std::size_t i = 0; i < svfc::kFrameRejections.size(); ++i) {
    if (c.rejects.count[i] != 0) rejected[svfc::to_string(svfc::kFrameRejections[i])] = c.rejects.count[i];
  }
  return {{"protected_frames", c.protected_frames},
          {"verified", c.verified_frames},
          {"rejected", rejected},
          {"rejected_total", c.rejects.total()},
          {"sync_requests", c.sync_requests},
          {"sync_answers", c.sync_answers},
          {"syncs_accepted", c.syncs_accepted},
          {"unauthenticated_dropped", c.unauthenticated_dropped}};
}

nlohmann::json NodeAuth::json() const {
  if (!link_) return nullptr;
  nlohmann::json j = auth_counters_json(*link_);
  j["scheme"] =
      "AES-128-CMAC (hal/can/secured.hpp): commands and reports 24-bit MAC, sample 48-bit (classic) or "
      "80-bit (CAN FD)";
  return j;
}

}  // namespace svsim
