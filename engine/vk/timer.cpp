#include "vk/timer.hpp"
#include <algorithm>

namespace sc::gpu {

GpuTimer::GpuTimer(const Context& ctx, std::span<const std::string_view> names, std::uint32_t maxScopes)
    : ctx_(ctx), names_(names.begin(), names.end()), capacity_(maxScopes),
      periodNs_(ctx.limits().timestampPeriod) {
    if (ctx.limits().timestampComputeAndGraphics == VK_FALSE)
        deviceLimitError(ctx.deviceName() + " does not support timestamps on its compute queue");
    pool_ = SC_VK(
        ctx.device().createQueryPool({.queryType = vk::QueryType::eTimestamp, .queryCount = 2 * maxScopes}));
    ctx.name(*pool_, "gpu-timer");
}

void GpuTimer::reset(vk::CommandBuffer cmd) {
    cmd.resetQueryPool(*pool_, 0, 2 * capacity_);
    recorded_.clear();
}

GpuTimer::Scope GpuTimer::open(vk::CommandBuffer cmd, std::uint32_t id) {
    if (recorded_.size() >= capacity_)
        throw Error(ErrorKind::Internal, "GpuTimer: more scopes than " + std::to_string(capacity_));
    if (id >= names_.size())
        throw Error(ErrorKind::Internal, "GpuTimer: unknown section " + std::to_string(id));
    recorded_.push_back(id);
    return Scope(*this, cmd, std::uint32_t(recorded_.size() - 1));
}

GpuTimer::Scope::Scope(GpuTimer& timer, vk::CommandBuffer cmd, std::uint32_t index)
    : timer_(timer), cmd_(cmd), index_(index) {
    cmd_.writeTimestamp2(vk::PipelineStageFlagBits2::eAllCommands, *timer_.pool_, 2 * index_);
}

GpuTimer::Scope::~Scope() {
    cmd_.writeTimestamp2(vk::PipelineStageFlagBits2::eAllCommands, *timer_.pool_, 2 * index_ + 1);
}

std::vector<GpuTimer::Section> GpuTimer::sections() {
    std::vector<Section> out;
    if (recorded_.empty()) return out;
    std::uint32_t count = 2 * std::uint32_t(recorded_.size());
    std::vector<std::uint64_t> ticks(count);
    SC_VK_CHECK(vkGetQueryPoolResults(*ctx_.device(), *pool_, 0, count, ticks.size() * sizeof(std::uint64_t),
                                      ticks.data(), sizeof(std::uint64_t),
                                      VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    std::uint64_t first = *std::min_element(ticks.begin(), ticks.end());
    for (std::size_t i = 0; i < recorded_.size(); ++i)
        out.push_back({recorded_[i], names_[recorded_[i]], double(ticks[2 * i] - first) * periodNs_ * 1e-6,
                       double(ticks[2 * i + 1] - first) * periodNs_ * 1e-6});
    return out;
}

} // namespace sc::gpu
