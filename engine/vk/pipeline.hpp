// Compute pipelines: a PipelineLayout (one descriptor-set layout and a push-constant range, built from
// one binding list) shared by every variant of a program, pipelines created against it from SPIR-V
// (checked by reflection against the list), a descriptor pool sized from the layouts it serves, and a
// writer that checks every write against the layout.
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

class PipelineLayout {
  public:
    // `stages` see the bindings and the push constants (compute, or a graphics pipeline's stages).
    PipelineLayout(const Context& ctx, const std::string& name, std::span<const Binding> bindings,
                   std::uint32_t pushConstantBytes,
                   vk::ShaderStageFlags stages = vk::ShaderStageFlagBits::eCompute);
    vk::PipelineLayout handle() const { return *layout_; }
    vk::DescriptorSetLayout setLayout() const { return *setLayout_; }
    std::span<const Binding> bindings() const { return bindings_; }
    const Binding* find(std::uint32_t binding) const;
    const std::string& name() const { return name_; }

  private:
    std::string name_;
    std::vector<Binding> bindings_;
    vk::raii::DescriptorSetLayout setLayout_{nullptr};
    vk::raii::PipelineLayout layout_{nullptr};
};

// How the compute stage's invocations form subgroups (subgroup size control, Vulkan 1.3): 0 leaves
// the size to the device; fullSubgroups also asks that every subgroup be full (the workgroup's x
// size a multiple of the size).
struct SubgroupRequest {
    std::uint32_t size = 0;
    bool fullSubgroups = false;
};

class ComputePipeline {
  public:
    // specialization: values of constant_id 0, 1, ... (32-bit ints). A binding that `code` declares
    // and `layout` lacks, or declares with another type, is an internal error.
    ComputePipeline(const Context& ctx, const std::string& name, std::span<const std::uint32_t> code,
                    const PipelineLayout& layout, std::span<const std::int32_t> specialization = {},
                    SubgroupRequest subgroups = {});
    vk::Pipeline handle() const { return *pipeline_; }
    const PipelineLayout& layout() const { return layout_; }

  private:
    const PipelineLayout& layout_;
    vk::raii::Pipeline pipeline_{nullptr};
};

// A graphics pipeline drawing triangle lists into colour and depth attachments with dynamic
// rendering (Vulkan 1.3 core), for `viewMask` views at once (multiview, 1.1 core: gl_ViewIndex).
// Viewport and scissor are dynamic; culling off (surfaces are seen from both sides); with a depth
// format, depth test LESS with writes. Each stage's bindings are checked by reflection against the
// layout.
enum class Blend {
    None,          // written as is
    Premultiplied, // colour = src + (1 - src.a) dst
    Straight,      // colour = src.a src + (1 - src.a) dst, alpha as Premultiplied (premultiplied result)
};

struct GraphicsDesc {
    std::span<const std::uint32_t> vertexCode, fragmentCode;
    std::span<const vk::VertexInputAttributeDescription> attributes; // binding 0
    std::uint32_t vertexStride = 0;                                  // 0: no vertex buffer
    std::span<const vk::Format> colorFormats;
    vk::Format depthFormat = vk::Format::eUndefined; // undefined: no depth attachment, no test
    std::uint32_t viewMask = 0;
    Blend blend = Blend::None;
};

class GraphicsPipeline {
  public:
    GraphicsPipeline(const Context& ctx, const std::string& name, const GraphicsDesc& desc,
                     const PipelineLayout& layout);
    vk::Pipeline handle() const { return *pipeline_; }
    const PipelineLayout& layout() const { return layout_; }

  private:
    const PipelineLayout& layout_;
    vk::raii::Pipeline pipeline_{nullptr};
};

// Descriptor sets, from a pool sized for one set of each listed layout (a layout listed twice: two).
class DescriptorPool {
  public:
    DescriptorPool(const Context& ctx, std::span<const PipelineLayout* const> sets, const std::string& name);
    vk::DescriptorSet allocate(const PipelineLayout& layout, const std::string& name);

  private:
    const Context& ctx_;
    vk::raii::DescriptorPool pool_{nullptr};
    std::vector<vk::raii::DescriptorSet> sets_;
};

// Collects the writes of one set and commits them together. Each write must name a binding of the
// set's layout with that descriptor type, and commit() requires every binding written exactly once.
class DescriptorWriter {
  public:
    DescriptorWriter(vk::DescriptorSet set, const PipelineLayout& layout) : set_(set), layout_(layout) {}
    DescriptorWriter& uniform(std::uint32_t binding, const Buffer& buffer);
    DescriptorWriter& storageBuffer(std::uint32_t binding, const Buffer& buffer);
    DescriptorWriter& sampled(std::uint32_t binding, const Image& image, vk::Sampler sampler);
    DescriptorWriter& storageImage(std::uint32_t binding, const Image& image);
    void commit(const Context& ctx);

  private:
    void add(std::uint32_t binding, vk::DescriptorType type, bool isBuffer);
    vk::DescriptorSet set_;
    const PipelineLayout& layout_;
    std::vector<vk::DescriptorBufferInfo> buffers_;
    std::vector<vk::DescriptorImageInfo> images_;
    struct Pending {
        std::uint32_t binding;
        vk::DescriptorType type;
        bool isBuffer;
        std::size_t index;
    };
    std::vector<Pending> pending_;
};

} // namespace sc::gpu
