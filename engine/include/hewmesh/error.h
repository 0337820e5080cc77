// hewmesh::Error: the one exception type library code throws. It carries a kind (what class of
// failure, which the tool maps to an exit code) and a one-line message that names the input and what
// was expected. Library code never prints and never calls exit().
#pragma once
#include <stdexcept>
#include <string>

namespace hewmesh {

enum class ErrorKind {
  InvalidInput,  // bad user input: file contents, parameters, dimensions (exit 2)
  Io,            // file system: missing, unreadable, cannot write (exit 2)
  Unsupported,   // valid but not supported: a datatype, an encoding (exit 2)
  Device,        // no usable compute device or a device failure (exit 3)
  Cancelled,     // interrupted by the user (exit 130)
  Internal,      // a broken invariant: a bug in hewmesh (exit 70)
};

const char* to_string(ErrorKind k) noexcept;

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const noexcept { return kind_; }

 private:
  ErrorKind kind_;
};

// The process exit code the hewmesh tool uses for an error of this kind.
int exit_code(ErrorKind k) noexcept;

[[noreturn]] inline void fail(ErrorKind kind, const std::string& message) { throw Error(kind, message); }

// Throws Error(Internal) with "internal error: MSG (COND) at FILE:LINE"; out of line, so that the string
// building stays off every check's inlined fast path.
[[noreturn]] void assert_failed(const std::string& msg, const char* cond, const char* file, int line);

// Internal invariant check that stays on in every build type (cheap checks only).
#define HEWMESH_ASSERT(cond, msg)                                                \
  do {                                                                            \
    if (!(cond)) ::hewmesh::assert_failed((msg), #cond, __FILE__, __LINE__);      \
  } while (0)

}  // namespace hewmesh
