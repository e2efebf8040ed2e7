// SPDX-License-Identifier: BSD-3-Clause
// Where the secured product image (svfc_m7_product_secured) gets its pre-shared bus key and its boot epoch
// (docs/model.md 5.4, hal/secoc/README.md). A port replaces both:
//   bus_key()          reads the key from the MCU's secure storage (OTP, a read-protected flash page, a key
//                      slot of the crypto peripheral), provisioned at the factory; a key compiled into the
//                      image is no secret. Placeholder: all zeros.
//   next_boot_epoch()  increments the boot epoch in non-volatile memory (a wear-levelled flash record, backup
//                      RAM with a battery) *before* it is used, so that no freshness value repeats under a key
//                      across resets (secoc::next_boot_epoch() does the same with a file on Linux); > 0.
//                      Placeholder: 1.
// Both run once at start-up, before the first frame. No heap, no exceptions.
#pragma once

#include <cstdint>

#include "svfc/hal/secoc/cmac.hpp"

namespace svfc::board {

[[nodiscard]] inline hal::secoc::Key bus_key() noexcept { return hal::secoc::Key{}; }
[[nodiscard]] inline std::uint32_t next_boot_epoch() noexcept { return 1; }

}  // namespace svfc::board
