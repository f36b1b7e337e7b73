#include "vk/timer.hpp"
#include <algorithm>

namespace sc::gpu {

GpuTimer::GpuTimer(const Context& ctx, std::uint32_t maxSections)
    : ctx_(ctx), capacity_(maxSections), periodNs_(ctx.limits().timestampPeriod) {
    if (ctx.limits().timestampComputeAndGraphics == VK_FALSE)
        deviceLimitError(ctx.deviceName() + " does not support timestamps on its compute queue");
    pool_ = SC_VK(ctx.device().createQueryPool(
        {.queryType = vk::QueryType::eTimestamp, .queryCount = 2 * maxSections}));
    ctx.name(*pool_, "gpu-timer");
}

void GpuTimer::reset(vk::CommandBuffer cmd) {
    cmd.resetQueryPool(*pool_, 0, 2 * capacity_);
    names_.clear();
}

GpuTimer::Scope GpuTimer::scope(vk::CommandBuffer cmd, const std::string& name) {
    if (names_.size() >= capacity_) throw Error(ErrorKind::Internal, "GpuTimer: more sections than " + std::to_string(capacity_));
    names_.push_back(name);
    return Scope(*this, cmd, std::uint32_t(names_.size() - 1));
}

GpuTimer::Scope::Scope(GpuTimer& timer, vk::CommandBuffer cmd, std::uint32_t index)
    : timer_(timer), cmd_(cmd), index_(index) {
    cmd_.writeTimestamp2(vk::PipelineStageFlagBits2::eAllCommands, *timer_.pool_, 2 * index_);
}

GpuTimer::Scope::~Scope() {
    cmd_.writeTimestamp2(vk::PipelineStageFlagBits2::eAllCommands, *timer_.pool_, 2 * index_ + 1);
}

std::map<std::string, double> GpuTimer::results() {
    std::map<std::string, double> out;
    for (const auto& s : sections()) out[s.name] += s.endMs - s.beginMs;
    return out;
}

std::vector<GpuTimer::Section> GpuTimer::sections() {
    std::vector<Section> out;
    if (names_.empty()) return out;
    std::uint32_t count = 2 * std::uint32_t(names_.size());
    std::vector<std::uint64_t> ticks(count);
    SC_VK_CHECK(vkGetQueryPoolResults(*ctx_.device(), *pool_, 0, count, ticks.size() * sizeof(std::uint64_t),
                                      ticks.data(), sizeof(std::uint64_t),
                                      VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    std::uint64_t first = ticks[0];
    for (auto t : ticks) first = std::min(first, t);
    for (std::size_t i = 0; i < names_.size(); ++i)
        out.push_back({names_[i], double(ticks[2 * i] - first) * periodNs_ * 1e-6,
                       double(ticks[2 * i + 1] - first) * periodNs_ * 1e-6});
    return out;
}

} // namespace sc::gpu
