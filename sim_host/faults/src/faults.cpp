// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/faults/faults.hpp"

#include <cmath>
#include <map>

#include "svfc/hal/can/protocol.hpp"
#include "svsim/config/sim_config.hpp"

namespace svsim {
namespace {

namespace can = svfc::hal::can;
using svfc::hal::CanFrame;

[[noreturn]] void bad(const std::string& text, const std::string& why) {
  throw ConfigError("--fault '" + text + "': " + why);
}

double number(const std::string& text, const std::string& key, const std::string& v, double lo, double hi) {
  double x = 0.0;
  const std::string why = svfc::config::parse_number(v, {lo, hi, true, true}, x);
  if (!why.empty()) bad(text, key + " " + why);
  return x;
}

}  // namespace

FaultSpec parse_fault(const std::string& text) {
  static const std::map<std::string, FaultKind> kinds{
      {"loss", FaultKind::loss},     {"burst", FaultKind::burst},     {"delay", FaultKind::delay},
      {"dup", FaultKind::dup},       {"reorder", FaultKind::reorder}, {"corrupt", FaultKind::corrupt},
      {"babble", FaultKind::babble}, {"silence", FaultKind::silence}, {"death", FaultKind::death},
      {"link", FaultKind::link},     {"stuck", FaultKind::stuck}};
  FaultSpec s;
  s.text = text;
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const auto it = kinds.find(kind);
  if (it == kinds.end()) {
    bad(text,
        "unknown fault kind '" + kind + "' (loss|burst|delay|dup|reorder|corrupt|babble|silence|death|link|stuck)");
  }
  s.kind = it->second;
  std::string rest = colon == std::string::npos ? std::string() : text.substr(colon + 1);
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string item = rest.substr(0, comma);
    rest = comma == std::string::npos ? std::string() : rest.substr(comma + 1);
    const auto eq = item.find('=');
    if (eq == std::string::npos) bad(text, "expected key=value, got '" + item + "'");
    const std::string k = item.substr(0, eq), v = item.substr(eq + 1);
    if (k == "dir") {
      if (v == "sensor") s.direction = FaultDirection::sensor;
      else if (v == "actuator") s.direction = FaultDirection::actuator;
      else if (v == "both") s.direction = FaultDirection::both;
      else bad(text, "dir must be sensor|actuator|both, got '" + v + "'");
    } else if (k == "ids") {
      if (v == "all") s.ids = FaultIds::all;
      else if (v == "sensor") s.ids = FaultIds::sensor;
      else if (v == "actuator") s.ids = FaultIds::actuator;
      else if (v == "status") s.ids = FaultIds::status;
      else bad(text, "ids must be all|sensor|actuator|status, got '" + v + "'");
    } else if (k == "p") {
      s.p = number(text, k, v, 0.0, 1.0);
    } else if (k == "p_gb") {
      s.p_gb = number(text, k, v, 0.0, 1.0);
    } else if (k == "p_bg") {
      s.p_bg = number(text, k, v, 0.0, 1.0);
    } else if (k == "loss_good") {
      s.loss_good = number(text, k, v, 0.0, 1.0);
    } else if (k == "loss_bad") {
      s.loss_bad = number(text, k, v, 0.0, 1.0);
    } else if (k == "steps") {
      s.steps = static_cast<long>(number(text, k, v, 0.0, 1e6));
      if (static_cast<double>(s.steps) != std::stod(v)) bad(text, "steps must be a whole number");
    } else if (k == "jitter") {
      s.jitter = static_cast<long>(number(text, k, v, 0.0, 1e6));
      if (static_cast<double>(s.jitter) != std::stod(v)) bad(text, "jitter must be a whole number");
    } else if (k == "rate") {
      s.rate = number(text, k, v, 0.0, 32.0);
    } else if (k == "id_lo") {
      s.id_lo = static_cast<std::uint32_t>(number(text, k, v, 0.0, 2047.0));
    } else if (k == "id_hi") {
      s.id_hi = static_cast<std::uint32_t>(number(text, k, v, 0.0, 2047.0));
    } else if (k == "at") {
      s.at_s = number(text, k, v, 0.0, 1e9);
    } else if (k == "for") {
      s.for_s = number(text, k, v, 0.0, 1e9);
    } else if (k == "node") {
      s.node = static_cast<int>(number(text, k, v, 0.0, 4.0));
      if (static_cast<double>(s.node) != std::stod(v)) bad(text, "node must be a whole number (0 cavitator, 1-4 fins)");
    } else if (k == "pos") {
      if (v == "last") s.neutral = false;
      else if (v == "neutral") s.neutral = true;
      else bad(text, "pos must be last|neutral, got '" + v + "'");
    } else {
      bad(text, "unknown key '" + k + "'");
    }
  }
  if (s.id_lo > s.id_hi) bad(text, "id_lo must not exceed id_hi");
  return s;
}

FaultInjector::FaultInjector(std::vector<FaultSpec> specs, std::uint64_t seed, double dt_s)
    : specs_(std::move(specs)), state_(seed), dt_s_(dt_s), bad_state_(specs_.size(), false) {}

std::uint64_t FaultInjector::next() {
  // SplitMix64 (Steele, Lea, Flood 2014): fully specified, identical on every platform.
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

double FaultInjector::uniform() { return static_cast<double>(next() >> 11U) * 0x1.0p-53; }

bool FaultInjector::applies(const FaultSpec& s, int d, const CanFrame& f) const {
  if (s.direction == FaultDirection::sensor && d != 0) return false;
  if (s.direction == FaultDirection::actuator && d != 1) return false;
  switch (s.ids) {
    case FaultIds::all:
      return true;
    case FaultIds::sensor:
      return f.id >= can::kSensorAttitudeId && f.id <= can::kSensorSampleFdId;  // the classic three and FD
    case FaultIds::actuator:
      return can::is_command_id(f.id);
    case FaultIds::status:
      return f.id == can::kFirmwareStatusId;
  }
  return true;
}

bool FaultInjector::in_window(const FaultSpec& s, long k) const {
  const double t = static_cast<double>(k) * dt_s_;
  return t + 1e-12 >= s.at_s && t < s.at_s + s.for_s - 1e-12;
}

void FaultInjector::process(int d, const CanFrame& in, long k, std::vector<CanFrame>& out) {
  ++c_.offered[d];
  CanFrame f = in;
  long delay = 0;
  bool dup = false, reorder = false;
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    const FaultSpec& s = specs_[i];
    if (s.kind == FaultKind::link && in_window(s, k)) {
      ++c_.lost[d];
      return;
    }
    if (!applies(s, d, f)) continue;
    switch (s.kind) {
      case FaultKind::loss:
        if (uniform() < s.p) {
          ++c_.lost[d];
          return;
        }
        break;
      case FaultKind::burst: {
        bool state = bad_state_[i];
        state = state ? !(uniform() < s.p_bg) : uniform() < s.p_gb;
        bad_state_[i] = state;
        if (uniform() < (state ? s.loss_bad : s.loss_good)) {
          ++c_.lost[d];
          return;
        }
        break;
      }
      case FaultKind::delay:
        delay += s.steps + (s.jitter > 0 ? static_cast<long>(next() % static_cast<std::uint64_t>(s.jitter + 1)) : 0);
        break;
      case FaultKind::dup:
        dup = dup || uniform() < s.p;
        break;
      case FaultKind::reorder:
        reorder = reorder || uniform() < s.p;
        break;
      case FaultKind::corrupt:
        if (f.len > 0 && uniform() < s.p) {
          const std::uint64_t bit = next() % (8U * f.len);
          f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] ^ (1U << (bit % 8)));
          ++c_.corrupted[d];
        }
        break;
      case FaultKind::babble:
      case FaultKind::silence:
      case FaultKind::death:
      case FaultKind::link:
      case FaultKind::stuck:
        break;
    }
  }
  const auto deliver = [&](const CanFrame& g) {
    if (delay > 0) {
      held_[d].push_back({k + delay, g});
    } else {
      out.push_back(g);
      ++c_.delivered[d];
    }
  };
  if (delay > 0) ++c_.delayed[d];
  if (reorder_pending_[d]) {
    // The held-back frame goes out after this one: the two are swapped.
    deliver(f);
    reorder_pending_[d] = false;
    deliver(reorder_frame_[d]);
  } else if (reorder) {
    reorder_pending_[d] = true;
    reorder_frame_[d] = f;
    ++c_.reordered[d];
    return;
  } else {
    deliver(f);
  }
  if (dup) {
    deliver(f);
    ++c_.duplicated[d];
  }
}

void FaultInjector::release(int d, long k, std::vector<CanFrame>& out) {
  for (auto it = held_[d].begin(); it != held_[d].end();) {
    if (it->due <= k) {
      out.push_back(it->frame);
      ++c_.delivered[d];
      it = held_[d].erase(it);
    } else {
      ++it;
    }
  }
}

void FaultInjector::babble(long k, std::vector<CanFrame>& out) {
  for (const FaultSpec& s : specs_) {
    if (s.kind != FaultKind::babble) continue;
    if (s.for_s > 0.0 && !in_window(s, k)) continue;
    // A Poisson-like count with mean `rate`: whole part always, the fraction with its probability.
    long n = static_cast<long>(s.rate);
    if (uniform() < s.rate - std::floor(s.rate)) ++n;
    for (long i = 0; i < n; ++i) {
      CanFrame f;
      f.id = s.id_lo + static_cast<std::uint32_t>(next() % (s.id_hi - s.id_lo + 1U));
      f.len = static_cast<std::uint8_t>(next() % 9U);
      for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(next() & 0xFFU);
      out.push_back(f);
      ++c_.babbled;
    }
  }
}

bool FaultInjector::sensor_silent(long k) const {
  for (const FaultSpec& s : specs_) {
    if (s.kind == FaultKind::silence && in_window(s, k)) return true;
  }
  return false;
}

bool FaultInjector::actuator_dead(int i, long k) const {
  for (const FaultSpec& s : specs_) {
    if (s.kind == FaultKind::death && s.node == i && static_cast<double>(k) * dt_s_ + 1e-12 >= s.at_s) return true;
  }
  return false;
}

int FaultInjector::actuator_stuck(int i, long k) const {
  for (const FaultSpec& s : specs_) {
    if (s.kind == FaultKind::stuck && s.node == i && static_cast<double>(k) * dt_s_ + 1e-12 >= s.at_s) {
      return s.neutral ? 2 : 1;
    }
  }
  return 0;
}

FaultCounters FaultInjector::counters() const {
  FaultCounters c = c_;
  for (int d = 0; d < 2; ++d) c.pending[d] = held_[d].size() + (reorder_pending_[d] ? 1U : 0U);
  return c;
}

}  // namespace svsim
