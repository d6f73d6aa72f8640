// The one exception type: every bad input names the problem and, where there is one, the file.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace eigenpack {

class Error : public std::runtime_error {
  public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
    // "<path>: <message>", so the CLI can print what() as is.
    Error(const std::filesystem::path& file, const std::string& message)
        : std::runtime_error(file.string() + ": " + message), mFile(file) {}

    const std::filesystem::path& file() const { return mFile; }

  private:
    std::filesystem::path mFile;
};

} // namespace eigenpack
