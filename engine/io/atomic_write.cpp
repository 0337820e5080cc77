#include <hewmesh/io/atomic_write.h>

#include <hewmesh/error.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <unistd.h>

namespace hewmesh::io {

namespace {

// The only process-wide state in the engine: the table of temporaries in flight, needed because a
// signal handler cannot reach any object. Fixed size. Threads register and unregister under a mutex;
// a slot's path is written only while the slot is not marked ready, and the signal handler reads only
// ready slots (lock-free, as a handler must).
constexpr int kSlots = 64;
constexpr std::size_t kPathMax = 4096;
char g_paths[kSlots][kPathMax];
std::atomic<bool> g_ready[kSlots];
std::mutex g_slots;
std::atomic<unsigned> g_counter{0};

int register_temporary(const std::string& p) {
  if (p.size() >= kPathMax) return -1;
  const std::lock_guard<std::mutex> lock(g_slots);
  for (int i = 0; i < kSlots; ++i)
    if (!g_ready[i].load(std::memory_order_relaxed)) {
      std::memcpy(g_paths[i], p.c_str(), p.size() + 1);
      g_ready[i].store(true, std::memory_order_release);
      return i;
    }
  return -1;
}

void unregister_temporary(const std::string& p) noexcept {
  const std::lock_guard<std::mutex> lock(g_slots);
  for (int i = 0; i < kSlots; ++i)
    if (g_ready[i].load(std::memory_order_relaxed) && p == g_paths[i]) {
      g_ready[i].store(false, std::memory_order_release);
      return;
    }
}

}  // namespace

std::filesystem::path make_temporary(const std::filesystem::path& target) {
  auto dir = target.parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    fail(ErrorKind::Io, target.string() + ": cannot write: folder " + dir.string() + " does not exist");
  if (std::filesystem::is_directory(target, ec))
    fail(ErrorKind::Io, target.string() + ": cannot write: it is a directory");
  std::string name = ".";
  name.append(target.filename().string()).append(".hewmesh-tmp-").append(std::to_string(::getpid()));
  name.append("-").append(std::to_string(g_counter++));
  auto tmp = dir / name;
  register_temporary(tmp.string());
  return tmp;
}

void commit_temporary(const std::filesystem::path& tmp, const std::filesystem::path& target) {
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    int err = errno;
    discard_temporary(tmp);
    fail(ErrorKind::Io, target.string() + ": cannot write: " + std::strerror(err));
  }
  unregister_temporary(tmp.string());
}

void discard_temporary(const std::filesystem::path& tmp) noexcept {
  ::unlink(tmp.c_str());
  unregister_temporary(tmp.string());
}

void write_atomic(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write) {
  auto tmp = make_temporary(target);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) fail(ErrorKind::Io, target.string() + ": cannot write: " + std::strerror(errno));
      write(out);
      out.flush();
      if (!out) fail(ErrorKind::Io, target.string() + ": write failed (disk full?)");
    }
    commit_temporary(tmp, target);
  } catch (...) {
    discard_temporary(tmp);
    throw;
  }
}

void remove_pending_temporaries() noexcept {
  for (int i = 0; i < kSlots; ++i)
    if (g_ready[i].load(std::memory_order_acquire)) ::unlink(g_paths[i]);
}

}  // namespace hewmesh::io
