// The engine's one exception type. Apps catch it in main(): bad input and device limits exit with
// code 2, everything else with 1.
#pragma once
#include <stdexcept>
#include <string>

namespace sc {

enum class ErrorKind {
    Input,       // a file, option or config the user gave is malformed, truncated or unsupported
    DeviceLimit, // the request exceeds what the Vulkan device offers (image size, memory, layers)
    Vulkan,      // a Vulkan call failed for another reason
    Internal,    // a bug: an invariant of the engine does not hold
};

class Error : public std::runtime_error {
  public:
    Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
    ErrorKind kind() const { return kind_; }
    // Exit code convention of every stereocast app.
    int exitCode() const { return kind_ == ErrorKind::Input || kind_ == ErrorKind::DeviceLimit ? 2 : 1; }

  private:
    ErrorKind kind_;
};

[[noreturn]] inline void inputError(const std::string& what) {
    throw Error(ErrorKind::Input, what);
}
[[noreturn]] inline void deviceLimitError(const std::string& what) {
    throw Error(ErrorKind::DeviceLimit, what);
}

} // namespace sc
