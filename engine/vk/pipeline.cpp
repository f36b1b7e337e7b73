#include "vk/pipeline.hpp"
#include "shaders/spirv.hpp"

namespace sc::gpu {

ComputePipeline::ComputePipeline(const Context& ctx, const std::string& shaderName,
                                 std::span<const Binding> bindings, std::uint32_t pushConstantBytes,
                                 std::span<const std::int32_t> specialization)
    : bindings_(bindings.begin(), bindings.end()) {
    auto code = shaders::spirv(shaderName);
    if (code.empty()) throw Error(ErrorKind::Internal, "no embedded SPIR-V named '" + shaderName + "'");
    if (pushConstantBytes > ctx.limits().maxPushConstantsSize)
        deviceLimitError(shaderName + " needs " + std::to_string(pushConstantBytes) + " bytes of push constants; " +
                         ctx.deviceName() + " offers " + std::to_string(ctx.limits().maxPushConstantsSize));
    std::vector<vk::DescriptorSetLayoutBinding> layoutBindings;
    for (const auto& b : bindings)
        layoutBindings.push_back({.binding = b.binding, .descriptorType = b.type, .descriptorCount = 1,
                                  .stageFlags = vk::ShaderStageFlagBits::eCompute});
    setLayout_ = SC_VK(ctx.device().createDescriptorSetLayout(
        {.bindingCount = std::uint32_t(layoutBindings.size()), .pBindings = layoutBindings.data()}));
    vk::PushConstantRange range{.stageFlags = vk::ShaderStageFlagBits::eCompute, .offset = 0,
                                .size = pushConstantBytes};
    vk::DescriptorSetLayout setLayout = *setLayout_;
    layout_ = SC_VK(ctx.device().createPipelineLayout({.setLayoutCount = 1,
                                                       .pSetLayouts = &setLayout,
                                                       .pushConstantRangeCount = pushConstantBytes ? 1u : 0u,
                                                       .pPushConstantRanges = &range}));
    vk::raii::ShaderModule module = SC_VK(ctx.device().createShaderModule(
        {.codeSize = code.size_bytes(), .pCode = code.data()}));
    std::vector<vk::SpecializationMapEntry> entries;
    for (std::uint32_t i = 0; i < specialization.size(); ++i)
        entries.push_back({.constantID = i, .offset = 4 * i, .size = 4});
    vk::SpecializationInfo spec{.mapEntryCount = std::uint32_t(entries.size()),
                                .pMapEntries = entries.data(),
                                .dataSize = specialization.size_bytes(),
                                .pData = specialization.data()};
    vk::ComputePipelineCreateInfo info{
        .stage = {.stage = vk::ShaderStageFlagBits::eCompute,
                  .module = *module,
                  .pName = "main",
                  .pSpecializationInfo = specialization.empty() ? nullptr : &spec},
        .layout = *layout_};
    pipeline_ = SC_VK(ctx.device().createComputePipeline(nullptr, info));
    ctx.name(*pipeline_, shaderName);
    ctx.name(*layout_, shaderName + "-layout");
    ctx.name(*setLayout_, shaderName + "-set-layout");
}

DescriptorPool::DescriptorPool(const Context& ctx, std::uint32_t maxSets) : ctx_(ctx) {
    std::vector<vk::DescriptorPoolSize> sizes = {
        {vk::DescriptorType::eUniformBuffer, 4 * maxSets},
        {vk::DescriptorType::eStorageBuffer, 4 * maxSets},
        {vk::DescriptorType::eCombinedImageSampler, 4 * maxSets},
        {vk::DescriptorType::eStorageImage, 4 * maxSets},
    };
    pool_ = SC_VK(ctx.device().createDescriptorPool({.flags = vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet,
                                                     .maxSets = maxSets,
                                                     .poolSizeCount = std::uint32_t(sizes.size()),
                                                     .pPoolSizes = sizes.data()}));
    ctx.name(*pool_, "descriptor-pool");
}

vk::DescriptorSet DescriptorPool::allocate(const ComputePipeline& pipeline, const std::string& name) {
    vk::DescriptorSetLayout layout = pipeline.setLayout();
    auto sets = SC_VK(ctx_.device().allocateDescriptorSets(
        {.descriptorPool = *pool_, .descriptorSetCount = 1, .pSetLayouts = &layout}));
    sets_.push_back(std::move(sets.front()));
    ctx_.name(*sets_.back(), name);
    return *sets_.back();
}

DescriptorWriter& DescriptorWriter::uniform(std::uint32_t binding, const Buffer& buffer) {
    buffers_.push_back({buffer.handle(), 0, VK_WHOLE_SIZE});
    pending_.push_back({binding, vk::DescriptorType::eUniformBuffer, buffers_.size() - 1});
    return *this;
}

DescriptorWriter& DescriptorWriter::storageBuffer(std::uint32_t binding, const Buffer& buffer) {
    buffers_.push_back({buffer.handle(), 0, VK_WHOLE_SIZE});
    pending_.push_back({binding, vk::DescriptorType::eStorageBuffer, buffers_.size() - 1});
    return *this;
}

DescriptorWriter& DescriptorWriter::sampled(std::uint32_t binding, const Image& image, vk::Sampler sampler) {
    images_.push_back({sampler, image.view(), vk::ImageLayout::eShaderReadOnlyOptimal});
    pending_.push_back({binding, vk::DescriptorType::eCombinedImageSampler, images_.size() - 1});
    return *this;
}

DescriptorWriter& DescriptorWriter::storageImage(std::uint32_t binding, const Image& image) {
    images_.push_back({nullptr, image.view(), vk::ImageLayout::eGeneral});
    pending_.push_back({binding, vk::DescriptorType::eStorageImage, images_.size() - 1});
    return *this;
}

void DescriptorWriter::commit(const Context& ctx) {
    std::vector<vk::WriteDescriptorSet> writes;
    for (const auto& p : pending_) {
        vk::WriteDescriptorSet w{.dstSet = set_, .dstBinding = p.binding, .descriptorCount = 1, .descriptorType = p.type};
        bool isBuffer = p.type == vk::DescriptorType::eUniformBuffer || p.type == vk::DescriptorType::eStorageBuffer;
        if (isBuffer)
            w.pBufferInfo = &buffers_[p.index];
        else
            w.pImageInfo = &images_[p.index];
        writes.push_back(w);
    }
    ctx.device().updateDescriptorSets(writes, {});
}

} // namespace sc::gpu
