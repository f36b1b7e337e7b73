#include "vk/spirv_reflect.hpp"
#include "core/error.hpp"
#include <map>
#include <optional>

namespace sc::gpu {
namespace {

// Opcodes, decorations and storage classes of the SPIR-V specification (unified, 1.6).
enum Op : std::uint32_t {
    OpTypeSampler = 26,
    OpTypeImage = 25,
    OpTypeSampledImage = 27,
    OpTypeArray = 28,
    OpTypeRuntimeArray = 29,
    OpTypeStruct = 30,
    OpTypePointer = 32,
    OpVariable = 59,
    OpDecorate = 71,
};
enum Decoration : std::uint32_t { Block = 2, BufferBlock = 3, Binding = 33, DescriptorSet = 34 };
enum StorageClass : std::uint32_t { UniformConstant = 0, Uniform = 2, StorageBuffer = 12 };
constexpr std::uint32_t kMagic = 0x07230203u;

struct Id {
    std::uint32_t op = 0;
    std::uint32_t storageClass = 0;
    std::uint32_t type = 0;    // pointee, element or image type
    std::uint32_t sampled = 0; // OpTypeImage: 1 sampled, 2 storage
    std::optional<std::uint32_t> set, binding;
    bool block = false, bufferBlock = false;
};

} // namespace

std::vector<ReflectedBinding> reflectBindings(std::span<const std::uint32_t> code, const std::string& what) {
    auto fail = [&](const std::string& why) -> std::vector<ReflectedBinding> {
        throw Error(ErrorKind::Internal, "SPIR-V of " + what + ": " + why);
    };
    if (code.size() < 5 || code[0] != kMagic) return fail("not a SPIR-V module");
    std::uint32_t bound = code[3];
    if (bound > (1u << 22)) return fail("id bound too large");
    std::vector<Id> ids(bound);
    for (std::size_t i = 5; i < code.size();) {
        std::uint32_t op = code[i] & 0xFFFFu, count = code[i] >> 16;
        if (count == 0 || i + count > code.size()) return fail("truncated instruction");
        const std::uint32_t* w = &code[i];
        auto id = [&](std::size_t k) -> Id& {
            if (k >= count || w[k] >= bound) fail("operand out of range");
            return ids[w[k]];
        };
        switch (op) {
        case OpDecorate:
            if (count >= 3 && w[2] == Binding && count >= 4) id(1).binding = w[3];
            if (count >= 3 && w[2] == DescriptorSet && count >= 4) id(1).set = w[3];
            if (count >= 3 && w[2] == Block) id(1).block = true;
            if (count >= 3 && w[2] == BufferBlock) id(1).bufferBlock = true;
            break;
        case OpTypeSampler:
        case OpTypeStruct:
            id(1).op = op;
            break;
        case OpTypeImage:
            if (count < 9) return fail("short OpTypeImage");
            id(1).op = op;
            id(1).sampled = w[7];
            break;
        case OpTypeSampledImage:
        case OpTypeArray:
        case OpTypeRuntimeArray:
            if (count < 3) return fail("short type instruction");
            id(1).op = op;
            id(1).type = w[2];
            break;
        case OpTypePointer:
            if (count < 4) return fail("short OpTypePointer");
            id(1).op = op;
            id(1).storageClass = w[2];
            id(1).type = w[3];
            break;
        case OpVariable:
            if (count < 4) return fail("short OpVariable");
            id(2).op = op;
            id(2).type = w[1];
            id(2).storageClass = w[3];
            break;
        default:
            break;
        }
        i += count;
    }
    std::vector<ReflectedBinding> out;
    for (const Id& v : ids) {
        if (v.op != OpVariable || !v.binding) continue;
        if (v.type >= bound || ids[v.type].op != OpTypePointer)
            return fail("resource without a pointer type");
        std::uint32_t t = ids[v.type].type;
        for (int depth = 0; t < bound && (ids[t].op == OpTypeArray || ids[t].op == OpTypeRuntimeArray);
             ++depth) {
            if (depth > 8) return fail("array types nested too deep (or cyclic)");
            t = ids[t].type;
        }
        if (t >= bound) return fail("resource type out of range");
        const Id& type = ids[t];
        ReflectedBinding b{.set = v.set.value_or(0), .binding = *v.binding};
        if (type.op == OpTypeSampledImage)
            b.type = vk::DescriptorType::eCombinedImageSampler;
        else if (type.op == OpTypeImage)
            b.type =
                type.sampled == 2 ? vk::DescriptorType::eStorageImage : vk::DescriptorType::eSampledImage;
        else if (type.op == OpTypeSampler)
            b.type = vk::DescriptorType::eSampler;
        else if (type.op == OpTypeStruct && v.storageClass == StorageBuffer)
            b.type = vk::DescriptorType::eStorageBuffer;
        else if (type.op == OpTypeStruct && v.storageClass == Uniform)
            b.type =
                type.bufferBlock ? vk::DescriptorType::eStorageBuffer : vk::DescriptorType::eUniformBuffer;
        else
            return fail("binding " + std::to_string(b.binding) +
                        " has a resource type the engine does not use");
        out.push_back(b);
    }
    return out;
}

} // namespace sc::gpu
