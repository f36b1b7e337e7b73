#include "vk/pipeline.hpp"
#include "vk/spirv_reflect.hpp"
#include <algorithm>
#include <map>

namespace sc::gpu {

namespace {

// A set past the device's per-stage descriptor limits is refused by name: Vulkan guarantees only 4
// storage images and 4 storage buffers a stage, and the layers cast binds 5 storage images.
void requireDescriptorLimits(const Context& ctx, const std::string& name, std::span<const Binding> bindings) {
    const auto& lim = ctx.limits();
    auto count = [&](std::initializer_list<vk::DescriptorType> types) {
        return std::uint32_t(std::count_if(bindings.begin(), bindings.end(), [&](const Binding& b) {
            return std::find(types.begin(), types.end(), b.type) != types.end();
        }));
    };
    using D = vk::DescriptorType;
    struct Need {
        const char* what;
        std::uint32_t used, limit;
    };
    const Need needs[] = {
        {"storage images", count({D::eStorageImage}), lim.maxPerStageDescriptorStorageImages},
        {"storage buffers", count({D::eStorageBuffer}), lim.maxPerStageDescriptorStorageBuffers},
        {"uniform buffers", count({D::eUniformBuffer}), lim.maxPerStageDescriptorUniformBuffers},
        {"sampled images", count({D::eCombinedImageSampler}), lim.maxPerStageDescriptorSampledImages},
        {"samplers", count({D::eCombinedImageSampler}), lim.maxPerStageDescriptorSamplers},
        {"resources", std::uint32_t(bindings.size()), lim.maxPerStageResources},
    };
    for (const Need& n : needs)
        if (n.used > n.limit)
            deviceLimitError(name + " binds " + std::to_string(n.used) + " " + n.what + " in a stage; " +
                             ctx.deviceName() + " offers " + std::to_string(n.limit) +
                             " (maxPerStageDescriptor limits)");
}

} // namespace

PipelineLayout::PipelineLayout(const Context& ctx, const std::string& name, std::span<const Binding> bindings,
                               std::uint32_t pushConstantBytes, vk::ShaderStageFlags stages)
    : name_(name), bindings_(bindings.begin(), bindings.end()) {
    if (pushConstantBytes > ctx.limits().maxPushConstantsSize)
        deviceLimitError(name + " needs " + std::to_string(pushConstantBytes) + " bytes of push constants; " +
                         ctx.deviceName() + " offers " + std::to_string(ctx.limits().maxPushConstantsSize));
    requireDescriptorLimits(ctx, name, bindings);
    std::vector<vk::DescriptorSetLayoutBinding> layoutBindings;
    for (const auto& b : bindings) {
        if (std::count_if(bindings.begin(), bindings.end(),
                          [&](const Binding& o) { return o.binding == b.binding; }) > 1)
            throw Error(ErrorKind::Internal,
                        name + ": binding " + std::to_string(b.binding) + " listed twice");
        layoutBindings.push_back(
            {.binding = b.binding, .descriptorType = b.type, .descriptorCount = 1, .stageFlags = stages});
    }
    setLayout_ = SC_VK(ctx.device().createDescriptorSetLayout(
        {.bindingCount = std::uint32_t(layoutBindings.size()), .pBindings = layoutBindings.data()}));
    vk::PushConstantRange range{.stageFlags = stages, .offset = 0, .size = pushConstantBytes};
    vk::DescriptorSetLayout setLayout = *setLayout_;
    layout_ = SC_VK(ctx.device().createPipelineLayout({.setLayoutCount = 1,
                                                       .pSetLayouts = &setLayout,
                                                       .pushConstantRangeCount = pushConstantBytes ? 1u : 0u,
                                                       .pPushConstantRanges = &range}));
    ctx.name(*layout_, name + "-layout");
    ctx.name(*setLayout_, name + "-set-layout");
}

const Binding* PipelineLayout::find(std::uint32_t binding) const {
    for (const auto& b : bindings_)
        if (b.binding == binding) return &b;
    return nullptr;
}

namespace {

void checkAgainstLayout(std::span<const std::uint32_t> code, const std::string& name,
                        const PipelineLayout& layout) {
    if (code.empty()) throw Error(ErrorKind::Internal, "no SPIR-V for " + name);
    for (const auto& r : reflectBindings(code, name)) {
        const Binding* b = layout.find(r.binding);
        if (r.set != 0 || !b || b->type != r.type)
            throw Error(ErrorKind::Internal,
                        name + " declares binding " + std::to_string(r.binding) + " (set " +
                            std::to_string(r.set) + ") as " + vk::to_string(r.type) + " but the layout " +
                            layout.name() + " says " + (b ? vk::to_string(b->type) : std::string("nothing")));
    }
}

} // namespace

GraphicsPipeline::GraphicsPipeline(const Context& ctx, const std::string& name, const GraphicsDesc& d,
                                   const PipelineLayout& layout)
    : layout_(layout) {
    ctx.requireDrawing("the " + name + " pipeline");
    checkAgainstLayout(d.vertexCode, name + " (vertex)", layout);
    checkAgainstLayout(d.fragmentCode, name + " (fragment)", layout);
    auto module = [&](std::span<const std::uint32_t> code) {
        return SC_VK(ctx.device().createShaderModule({.codeSize = code.size_bytes(), .pCode = code.data()}));
    };
    vk::raii::ShaderModule vertex = module(d.vertexCode), fragment = module(d.fragmentCode);
    vk::PipelineShaderStageCreateInfo stages[] = {
        {.stage = vk::ShaderStageFlagBits::eVertex, .module = *vertex, .pName = "main"},
        {.stage = vk::ShaderStageFlagBits::eFragment, .module = *fragment, .pName = "main"}};
    vk::VertexInputBindingDescription binding{.binding = 0, .stride = d.vertexStride};
    vk::PipelineVertexInputStateCreateInfo input{.vertexBindingDescriptionCount = d.vertexStride ? 1u : 0u,
                                                 .pVertexBindingDescriptions = &binding,
                                                 .vertexAttributeDescriptionCount =
                                                     std::uint32_t(d.attributes.size()),
                                                 .pVertexAttributeDescriptions = d.attributes.data()};
    vk::PipelineInputAssemblyStateCreateInfo assembly{.topology = vk::PrimitiveTopology::eTriangleList};
    vk::PipelineViewportStateCreateInfo viewport{.viewportCount = 1, .scissorCount = 1};
    vk::PipelineRasterizationStateCreateInfo raster{
        .polygonMode = vk::PolygonMode::eFill, .cullMode = vk::CullModeFlagBits::eNone, .lineWidth = 1.0f};
    vk::PipelineMultisampleStateCreateInfo multisample{.rasterizationSamples = vk::SampleCountFlagBits::e1};
    bool depthTest = d.depthFormat != vk::Format::eUndefined;
    vk::PipelineDepthStencilStateCreateInfo depth{
        .depthTestEnable = depthTest, .depthWriteEnable = depthTest, .depthCompareOp = vk::CompareOp::eLess};
    using F = vk::BlendFactor;
    std::vector<vk::PipelineColorBlendAttachmentState> blends(
        d.colorFormats.size(),
        {.blendEnable = d.blend != Blend::None,
         .srcColorBlendFactor = d.blend == Blend::Straight ? F::eSrcAlpha : F::eOne,
         .dstColorBlendFactor = F::eOneMinusSrcAlpha,
         .colorBlendOp = vk::BlendOp::eAdd,
         .srcAlphaBlendFactor = F::eOne,
         .dstAlphaBlendFactor = F::eOneMinusSrcAlpha,
         .alphaBlendOp = vk::BlendOp::eAdd,
         .colorWriteMask = vk::ColorComponentFlagBits::eR | vk::ColorComponentFlagBits::eG |
                           vk::ColorComponentFlagBits::eB | vk::ColorComponentFlagBits::eA});
    vk::PipelineColorBlendStateCreateInfo blend{.attachmentCount = std::uint32_t(blends.size()),
                                                .pAttachments = blends.data()};
    vk::DynamicState dynamic[] = {vk::DynamicState::eViewport, vk::DynamicState::eScissor};
    vk::PipelineDynamicStateCreateInfo dynamicState{.dynamicStateCount = 2, .pDynamicStates = dynamic};
    vk::PipelineRenderingCreateInfo rendering{.viewMask = d.viewMask,
                                              .colorAttachmentCount = std::uint32_t(d.colorFormats.size()),
                                              .pColorAttachmentFormats = d.colorFormats.data(),
                                              .depthAttachmentFormat = d.depthFormat};
    vk::GraphicsPipelineCreateInfo info{.pNext = &rendering,
                                        .stageCount = 2,
                                        .pStages = stages,
                                        .pVertexInputState = &input,
                                        .pInputAssemblyState = &assembly,
                                        .pViewportState = &viewport,
                                        .pRasterizationState = &raster,
                                        .pMultisampleState = &multisample,
                                        .pDepthStencilState = &depth,
                                        .pColorBlendState = &blend,
                                        .pDynamicState = &dynamicState,
                                        .layout = layout.handle()};
    pipeline_ = SC_VK(ctx.device().createGraphicsPipeline(nullptr, info));
    ctx.name(*pipeline_, name);
}

ComputePipeline::ComputePipeline(const Context& ctx, const std::string& name,
                                 std::span<const std::uint32_t> code, const PipelineLayout& layout,
                                 std::span<const std::int32_t> specialization, SubgroupRequest subgroups)
    : layout_(layout) {
    checkAgainstLayout(code, name, layout);
    vk::raii::ShaderModule module =
        SC_VK(ctx.device().createShaderModule({.codeSize = code.size_bytes(), .pCode = code.data()}));
    std::vector<vk::SpecializationMapEntry> entries;
    for (std::uint32_t i = 0; i < specialization.size(); ++i)
        entries.push_back({.constantID = i, .offset = 4 * i, .size = 4});
    vk::SpecializationInfo spec{.mapEntryCount = std::uint32_t(entries.size()),
                                .pMapEntries = entries.data(),
                                .dataSize = specialization.size_bytes(),
                                .pData = specialization.data()};
    vk::PipelineShaderStageRequiredSubgroupSizeCreateInfo required{.requiredSubgroupSize = subgroups.size};
    vk::PipelineShaderStageCreateFlags stageFlags;
    if (subgroups.fullSubgroups) stageFlags |= vk::PipelineShaderStageCreateFlagBits::eRequireFullSubgroups;
    vk::ComputePipelineCreateInfo info{
        .stage = {.pNext = subgroups.size ? &required : nullptr,
                  .flags = stageFlags,
                  .stage = vk::ShaderStageFlagBits::eCompute,
                  .module = *module,
                  .pName = "main",
                  .pSpecializationInfo = specialization.empty() ? nullptr : &spec},
        .layout = layout.handle()};
    pipeline_ = SC_VK(ctx.device().createComputePipeline(nullptr, info));
    ctx.name(*pipeline_, name);
}

DescriptorPool::DescriptorPool(const Context& ctx, std::span<const PipelineLayout* const> sets,
                               const std::string& name)
    : ctx_(ctx) {
    std::map<vk::DescriptorType, std::uint32_t> count;
    for (const auto* layout : sets)
        for (const auto& b : layout->bindings())
            ++count[b.type];
    std::vector<vk::DescriptorPoolSize> sizes;
    for (auto [type, n] : count)
        sizes.push_back({type, n});
    pool_ = SC_VK(
        ctx.device().createDescriptorPool({.flags = vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet,
                                           .maxSets = std::max<std::uint32_t>(1, std::uint32_t(sets.size())),
                                           .poolSizeCount = std::uint32_t(sizes.size()),
                                           .pPoolSizes = sizes.data()}));
    ctx.name(*pool_, name);
}

vk::DescriptorSet DescriptorPool::allocate(const PipelineLayout& pipelineLayout, const std::string& name) {
    vk::DescriptorSetLayout layout = pipelineLayout.setLayout();
    auto sets = SC_VK(ctx_.device().allocateDescriptorSets(
        {.descriptorPool = *pool_, .descriptorSetCount = 1, .pSetLayouts = &layout}));
    sets_.push_back(std::move(sets.front()));
    ctx_.name(*sets_.back(), name);
    return *sets_.back();
}

void DescriptorWriter::add(std::uint32_t binding, vk::DescriptorType type, bool isBuffer) {
    const Binding* b = layout_.find(binding);
    if (!b || b->type != type)
        throw Error(ErrorKind::Internal,
                    layout_.name() + ": write of " + vk::to_string(type) + " to binding " +
                        std::to_string(binding) + ", which the layout " +
                        (b ? "declares as " + vk::to_string(b->type) : std::string("lacks")));
    for (const auto& p : pending_)
        if (p.binding == binding)
            throw Error(ErrorKind::Internal,
                        layout_.name() + ": binding " + std::to_string(binding) + " written twice");
    pending_.push_back({binding, type, isBuffer, isBuffer ? buffers_.size() - 1 : images_.size() - 1});
}

DescriptorWriter& DescriptorWriter::uniform(std::uint32_t binding, const Buffer& buffer) {
    buffers_.push_back({buffer.handle(), 0, VK_WHOLE_SIZE});
    add(binding, vk::DescriptorType::eUniformBuffer, true);
    return *this;
}

DescriptorWriter& DescriptorWriter::storageBuffer(std::uint32_t binding, const Buffer& buffer) {
    buffers_.push_back({buffer.handle(), 0, VK_WHOLE_SIZE});
    add(binding, vk::DescriptorType::eStorageBuffer, true);
    return *this;
}

DescriptorWriter& DescriptorWriter::sampled(std::uint32_t binding, const Image& image, vk::Sampler sampler) {
    images_.push_back({sampler, image.view(), vk::ImageLayout::eShaderReadOnlyOptimal});
    add(binding, vk::DescriptorType::eCombinedImageSampler, false);
    return *this;
}

DescriptorWriter& DescriptorWriter::storageImage(std::uint32_t binding, const Image& image) {
    images_.push_back({nullptr, image.view(), vk::ImageLayout::eGeneral});
    add(binding, vk::DescriptorType::eStorageImage, false);
    return *this;
}

void DescriptorWriter::commit(const Context& ctx) {
    if (pending_.size() != layout_.bindings().size())
        throw Error(ErrorKind::Internal, layout_.name() + ": " + std::to_string(pending_.size()) + " of " +
                                             std::to_string(layout_.bindings().size()) + " bindings written");
    std::vector<vk::WriteDescriptorSet> writes;
    for (const auto& p : pending_) {
        vk::WriteDescriptorSet w{
            .dstSet = set_, .dstBinding = p.binding, .descriptorCount = 1, .descriptorType = p.type};
        if (p.isBuffer)
            w.pBufferInfo = &buffers_[p.index];
        else
            w.pImageInfo = &images_[p.index];
        writes.push_back(w);
    }
    ctx.device().updateDescriptorSets(writes, {});
}

} // namespace sc::gpu
