#include <hewmesh/io/atomic_write.h>

#include <hewmesh/error.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <dirent.h>
#include <fcntl.h>
#include <set>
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
std::atomic<int> g_committing{0};
std::atomic<bool> g_aborting{false};
thread_local OutputSet* t_current = nullptr;
constexpr int kTreeDepth = 8;  // how deep a temporary folder is removed (a store: group/level/chunk folders)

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

// Counts a rename in progress for committing(); refuses to start one once abort_renames() was called
// (the count is raised before the flag is read, so abort_renames() either sees this rename or stops it).
struct RenameGuard {
  RenameGuard() {
    ++g_committing;
    if (g_aborting.load()) {
      --g_committing;
      fail(ErrorKind::Cancelled, "interrupted");
    }
  }
  ~RenameGuard() { --g_committing; }
  RenameGuard(const RenameGuard&) = delete;
  RenameGuard& operator=(const RenameGuard&) = delete;
};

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

namespace {

// What a failed write says: a full disk and a file-size limit by name, else the system's message.
std::string write_failure(const std::filesystem::path& target, int err) {
  if (err == ENOSPC || err == EDQUOT) return target.string() + ": cannot write: disk full (" + std::strerror(err) + ")";
  if (err == EFBIG) return target.string() + ": cannot write: file too large (" + std::strerror(err) + ")";
  if (err == 0) return target.string() + ": cannot write: the write failed";
  return target.string() + ": cannot write: " + std::strerror(err);
}

// fsync of a file or folder by path; returns errno, 0 on success.
int sync_path(const std::filesystem::path& p, int flags) {
  const int fd = ::open(p.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return errno;
  int err = ::fsync(fd) == 0 ? 0 : errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  return err == EINVAL || err == EROFS ? 0 : err;  // a folder or file system that cannot be synced
}

void sync_folder(const std::filesystem::path& target) {
  auto dir = target.parent_path();
  if (dir.empty()) dir = ".";
  sync_path(dir, O_RDONLY | O_DIRECTORY);  // best effort: the rename itself has succeeded
}

void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& target) {
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    int err = errno;
    discard_temporary(tmp);
    fail(ErrorKind::Io, write_failure(target, err));
  }
  unregister_temporary(tmp.string());
}

// Puts a complete temporary folder at `target`: an existing folder there is moved aside first and
// removed only once the new one is in place; when the second rename fails the old one is put back.
void place_folder(const std::filesystem::path& tmp, const std::filesystem::path& target) {
  std::error_code ec;
  if (!std::filesystem::exists(target, ec)) {
    rename_into_place(tmp, target);
    return;
  }
  const auto old = make_temporary(target.parent_path() / (target.filename().string() + ".old"));
  if (std::rename(target.c_str(), old.c_str()) != 0) {
    const int err = errno;
    unregister_temporary(old.string());
    discard_temporary(tmp);
    fail(ErrorKind::Io, target.string() + ": cannot replace the existing folder: " + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    if (std::rename(old.c_str(), target.c_str()) == 0) unregister_temporary(old.string());
    discard_temporary(tmp);
    fail(ErrorKind::Io, write_failure(target, err));
  }
  unregister_temporary(tmp.string());
  discard_temporary(old);
}

// Removes a file, or a folder with its contents up to `depth` levels, by path; for the interrupt path
// (fixed buffers, no locks of ours).
void remove_tree(const char* path, int depth) noexcept {
  if (::unlink(path) == 0 || (errno != EISDIR && errno != EPERM) || depth <= 0) return;
  if (DIR* dir = ::opendir(path)) {
    char child[kPathMax];
    const std::size_t n = std::strlen(path);
    while (const dirent* e = ::readdir(dir)) {
      if (std::strcmp(e->d_name, ".") == 0 || std::strcmp(e->d_name, "..") == 0) continue;
      const std::size_t m = std::strlen(e->d_name);
      if (n + 1 + m >= kPathMax) continue;
      std::memcpy(child, path, n);
      child[n] = '/';
      std::memcpy(child + n + 1, e->d_name, m + 1);
      remove_tree(child, depth - 1);
    }
    ::closedir(dir);
  }
  ::rmdir(path);
}

// Writes, flushes, syncs and closes the temporary; any failure throws naming the target.
void write_temporary(const std::filesystem::path& tmp, const std::filesystem::path& target,
                     const std::function<void(std::ostream&)>& write) {
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) fail(ErrorKind::Io, write_failure(target, errno));
  errno = 0;
  write(out);
  out.flush();
  if (!out) fail(ErrorKind::Io, write_failure(target, errno));
  if (const int err = sync_path(tmp, O_WRONLY)) fail(ErrorKind::Io, write_failure(target, err));
  errno = 0;
  out.close();
  if (out.fail()) fail(ErrorKind::Io, write_failure(target, errno));
}

}  // namespace

void commit_temporary(const std::filesystem::path& tmp, const std::filesystem::path& target) {
  {
    const RenameGuard renaming;
    rename_into_place(tmp, target);
  }
  sync_folder(target);
}

void discard_temporary(const std::filesystem::path& tmp) noexcept {
  remove_tree(tmp.c_str(), kTreeDepth);
  unregister_temporary(tmp.string());
}

void commit_folder(const std::filesystem::path& tmp, const std::filesystem::path& target) {
  if (OutputSet* set = OutputSet::current()) {
    set->add(tmp, target, true);
    return;
  }
  {
    const RenameGuard renaming;
    place_folder(tmp, target);
  }
  sync_folder(target);
}

void write_atomic(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write) {
  auto tmp = make_temporary(target);
  try {
    write_temporary(tmp, target, write);
    if (OutputSet* set = OutputSet::current()) set->add(tmp, target);
    else commit_temporary(tmp, target);
  } catch (...) {
    discard_temporary(tmp);
    throw;
  }
}

bool committing() noexcept { return g_committing.load() > 0; }

void abort_renames() noexcept { g_aborting.store(true); }

OutputSet::OutputSet(Mode mode) : outer_(t_current), mode_(mode) { t_current = this; }

OutputSet::~OutputSet() {
  if (t_current == this) t_current = outer_;
  if (!done_)
    for (const auto& e : entries_) discard_temporary(e.temporary);
}

OutputSet* OutputSet::current() noexcept { return t_current; }

void OutputSet::add(const std::filesystem::path& temporary, const std::filesystem::path& target, bool folder) {
  entries_.push_back({temporary, target, folder});
}

void OutputSet::commit() {
  if (t_current == this) t_current = outer_;
  if (mode_ == Mode::Joined && outer_) {
    done_ = true;
    for (auto& e : entries_) outer_->add(e.temporary, e.target, e.folder);
    return;
  }
  std::set<std::filesystem::path> folders;
  {
    const RenameGuard renaming;  // after an abort: throws, and the destructor removes the temporaries
    done_ = true;
    std::size_t i = 0;
    try {
      for (; i < entries_.size(); ++i) {
        if (entries_[i].folder) place_folder(entries_[i].temporary, entries_[i].target);
        else rename_into_place(entries_[i].temporary, entries_[i].target);
        folders.insert(entries_[i].target.parent_path());
      }
    } catch (...) {
      for (std::size_t j = i + 1; j < entries_.size(); ++j) discard_temporary(entries_[j].temporary);
      throw;
    }
  }
  for (const auto& f : folders) sync_folder(f / "x");
}

void remove_pending_temporaries() noexcept {
  for (int i = 0; i < kSlots; ++i)
    if (g_ready[i].load(std::memory_order_acquire))
      for (int pass = 0; pass < 3 && ::access(g_paths[i], F_OK) == 0; ++pass) remove_tree(g_paths[i], kTreeDepth);
}

}  // namespace hewmesh::io
