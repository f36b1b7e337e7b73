// GPU timing through named, scoped sections: `{ auto s = timer.scope(cmd, "composite"); ... }` writes a
// timestamp when the scope opens and one when it closes. Results in milliseconds, using the device's
// timestampPeriod. On lavapipe a timestamp is the CPU time at which the command runs.
#pragma once
#include "vk/context.hpp"
#include <map>
#include <string>
#include <vector>

namespace sc::gpu {

class GpuTimer {
public:
    GpuTimer(const Context& ctx, std::uint32_t maxSections);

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
    [[nodiscard]] Scope scope(vk::CommandBuffer cmd, const std::string& name);
    struct Section {
        std::string name;
        double beginMs, endMs; // relative to the first timestamp of the submission
    };
    // Waits for and returns the sections recorded since reset(), in milliseconds.
    std::map<std::string, double> results();
    // The same, with start and end times (for traces).
    std::vector<Section> sections();

private:
    const Context& ctx_;
    vk::raii::QueryPool pool_{nullptr};
    std::uint32_t capacity_;
    std::vector<std::string> names_;
    double periodNs_;
};

} // namespace sc::gpu
