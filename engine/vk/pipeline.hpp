// Compute pipelines from embedded SPIR-V, with one descriptor-set layout each, and a small writer
// for descriptor sets.
#pragma once
#include "vk/resources.hpp"
#include <span>
#include <string>
#include <vector>

namespace sc::gpu {

struct Binding {
    std::uint32_t binding;
    vk::DescriptorType type;
};

class ComputePipeline {
public:
    // specialization: values of constant_id 0, 1, ... (32-bit ints).
    ComputePipeline(const Context& ctx, const std::string& shaderName, std::span<const Binding> bindings,
                    std::uint32_t pushConstantBytes, std::span<const std::int32_t> specialization = {});
    vk::Pipeline handle() const { return *pipeline_; }
    vk::PipelineLayout layout() const { return *layout_; }
    vk::DescriptorSetLayout setLayout() const { return *setLayout_; }
    const std::vector<Binding>& bindings() const { return bindings_; }

private:
    std::vector<Binding> bindings_;
    vk::raii::DescriptorSetLayout setLayout_{nullptr};
    vk::raii::PipelineLayout layout_{nullptr};
    vk::raii::Pipeline pipeline_{nullptr};
};

// Descriptor sets for a few pipelines, from one pool sized for `maxSets` sets.
class DescriptorPool {
public:
    DescriptorPool(const Context& ctx, std::uint32_t maxSets);
    vk::DescriptorSet allocate(const ComputePipeline& pipeline, const std::string& name);

private:
    const Context& ctx_;
    vk::raii::DescriptorPool pool_{nullptr};
    std::vector<vk::raii::DescriptorSet> sets_;
};

// Collects writes for one set, then commits them together.
class DescriptorWriter {
public:
    explicit DescriptorWriter(vk::DescriptorSet set) : set_(set) {}
    DescriptorWriter& uniform(std::uint32_t binding, const Buffer& buffer);
    DescriptorWriter& storageBuffer(std::uint32_t binding, const Buffer& buffer);
    DescriptorWriter& sampled(std::uint32_t binding, const Image& image, vk::Sampler sampler);
    DescriptorWriter& storageImage(std::uint32_t binding, const Image& image);
    void commit(const Context& ctx);

private:
    vk::DescriptorSet set_;
    std::vector<vk::DescriptorBufferInfo> buffers_;
    std::vector<vk::DescriptorImageInfo> images_;
    struct Pending {
        std::uint32_t binding;
        vk::DescriptorType type;
        std::size_t index;
    };
    std::vector<Pending> pending_;
};

} // namespace sc::gpu
