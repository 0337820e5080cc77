#include <hewmesh/error.h>

namespace hewmesh {

const char* to_string(ErrorKind k) noexcept {
  switch (k) {
    case ErrorKind::InvalidInput: return "invalid input";
    case ErrorKind::Io: return "i/o error";
    case ErrorKind::Unsupported: return "unsupported";
    case ErrorKind::Device: return "device error";
    case ErrorKind::Cancelled: return "cancelled";
    case ErrorKind::Internal: return "internal error";
  }
  return "error";
}

int exit_code(ErrorKind k) noexcept {
  switch (k) {
    case ErrorKind::InvalidInput:
    case ErrorKind::Io:
    case ErrorKind::Unsupported: return 2;
    case ErrorKind::Device: return 3;
    case ErrorKind::Cancelled: return 130;
    case ErrorKind::Internal: return 70;
  }
  return 1;
}

void assert_failed(const std::string& msg, const char* cond, const char* file, int line) {
  std::string m = "internal error: ";
  m.append(msg).append(" (").append(cond).append(") at ").append(file).append(":").append(std::to_string(line));
  fail(ErrorKind::Internal, m);
}

}  // namespace hewmesh
