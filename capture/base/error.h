// Errors that carry the process exit code the CLI returns for them.
//   1 usage error, 2 bad or missing input, 3 numerical failure (design.md), 4 the work needs
//   more memory (or GPU texture space) than the machine has (capture/base/memory.h).
#pragma once

#include <stdexcept>
#include <string>

namespace ptm {

enum ExitCode : int { kExitOk = 0, kExitUsage = 1, kExitBadInput = 2, kExitNumerical = 3, kExitResources = 4 };

class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// Bad, missing or unreadable input; the message names the file and the problem.
class InputError : public Error {
 public:
  explicit InputError(const std::string& message) : Error(kExitBadInput, message) {}
  InputError(const std::string& path, const std::string& problem)
      : Error(kExitBadInput, path + ": " + problem) {}
};

// The numbers cannot be trusted (rank-deficient lights, non-finite results, ...).
class NumericalError : public Error {
 public:
  explicit NumericalError(const std::string& message) : Error(kExitNumerical, message) {}
};

// The input is fine but too big for this machine: the message names the file and the numbers
// (what it needs, what there is). Raised before the memory is allocated.
class ResourceError : public Error {
 public:
  explicit ResourceError(const std::string& message) : Error(kExitResources, message) {}
};

// Text quoted from a file, safe for a terminal: printable ASCII kept, every other byte as \xNN,
// at most `limit` bytes of it (then "...").
inline std::string EscapeForMessage(const std::string& text, size_t limit = 200) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < text.size() && i < limit; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (text.size() > limit) out += "...";
  return out;
}

// A wrong or inconsistent command line.
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& message) : Error(kExitUsage, message) {}
};

}  // namespace ptm
