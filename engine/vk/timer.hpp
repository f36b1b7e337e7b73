// GPU timing through scoped sections identified by the caller's enum:
// `{ auto s = timer.scope(cmd, Pass::Composite); ... }` writes a timestamp when the scope opens and
// one when it closes. The section names (for traces) come from a table given once. Results in
// milliseconds, using the device's timestampPeriod. On lavapipe a timestamp is the CPU time at which
// the command runs.
#pragma once
#include "vk/context.hpp"
#include <span>
#include <string_view>
#include <vector>

namespace sc::gpu {

class GpuTimer {
  public:
    // names[i]: the name of section id i; maxScopes: scopes per submission.
    GpuTimer(const Context& ctx, std::span<const std::string_view> names, std::uint32_t maxScopes);

    class Scope {
      public:
        Scope(GpuTimer& timer, vk::CommandBuffer cmd, std::uint32_t index);
        Scope(const Scope&) = delete;
        Scope& operator=(const Scope&) = delete;
        ~Scope();

      private:
        GpuTimer& timer_;
        vk::CommandBuffer cmd_;
        std::uint32_t index_;
    };

    // Resets the query pool; record before the first scope of a submission.
    void reset(vk::CommandBuffer cmd);
    template <class Id> [[nodiscard]] Scope scope(vk::CommandBuffer cmd, Id id) {
        return open(cmd, static_cast<std::uint32_t>(id));
    }
    struct Section {
        std::uint32_t id;
        std::string_view name;
        double beginMs, endMs; // relative to the first timestamp of the submission
    };
    // Waits for and returns the sections recorded since reset().
    std::vector<Section> sections();

  private:
    Scope open(vk::CommandBuffer cmd, std::uint32_t id);
    const Context& ctx_;
    std::vector<std::string_view> names_;
    vk::raii::QueryPool pool_{nullptr};
    std::uint32_t capacity_;
    std::vector<std::uint32_t> recorded_; // section id of each scope, in order
    double periodNs_;
};

} // namespace sc::gpu
