// Bounds the engine puts on what inputs may declare, before any device is asked.
#pragma once
#include <cstdint>

namespace sc {

// The largest image side (per eye) or volume side a file, profile or option may declare: above
// every device's image limits, so a larger value is malformed input rather than a device limit.
inline constexpr std::uint32_t kMaxImageSide = 16384;

} // namespace sc
