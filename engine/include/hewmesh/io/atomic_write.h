// Writing files so that they are either complete or absent: the content goes to a temporary file in the
// target's folder (".<name>.hewmesh-tmp-<pid>-<n>"), is flushed, synced to disk (fsync) and closed, each
// step checked, and is renamed over the target only on success; the folder is synced after the rename.
// A failure (exception, full disk, file-size limit) removes the temporary and leaves any existing target
// as it was. Interrupts: temporaries in flight are listed so that the tool's SIGINT/SIGTERM handler can
// remove them (remove_pending_temporaries(), async-signal-safe) before exiting.
//
// OutputSet makes every file a command writes one transaction: while a set is open on a thread, each
// write_atomic() on that thread leaves its complete temporary in place and the set renames them all, in
// the order written (a detached pair's data file before its header), only at commit(); a set destroyed
// without commit() removes them, so the previous files at those paths stay intact.
#pragma once
#include <filesystem>
#include <functional>
#include <ostream>
#include <vector>

namespace hewmesh::io {

// Calls write(out) with a binary stream on the temporary; renames it to `target` when write returns and
// the stream is good (or queues it in the thread's open OutputSet). Throws Error(Io) naming `target` on
// any failure; a full disk says "disk full" and a file-size limit (EFBIG) "file too large".
void write_atomic(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write);

// For writers that need a path (e.g. a C library, a folder): returns a temporary path beside `target`;
// call commit_temporary() to rename it into place (immediately, whether or not a set is open), or
// discard_temporary() on failure.
std::filesystem::path make_temporary(const std::filesystem::path& target);
void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& target);
void discard_temporary(const std::filesystem::path& temporary) noexcept;

// For a folder built complete at `temporary` (from make_temporary; e.g. a Zarr store): queued in the
// thread's open OutputSet, or put in place now when none is open. Putting it in place moves an existing
// folder at `target` aside, renames the new one in and only then removes the old one (restored when the
// rename fails). A folder not committed is removed with its contents.
void commit_folder(const std::filesystem::path& temporary, const std::filesystem::path& target);

// Unlinks every temporary still in flight; a temporary folder is removed with its contents (a few
// levels deep, as a store is). Meant for the interrupt path: no allocation, no locks (a fixed-size table,
// unlink/rmdir and directory streams).
void remove_pending_temporaries() noexcept;
// True while temporaries are being renamed into place (a signal handler waits for that to end, so that a
// set is not left half renamed).
bool committing() noexcept;
// From the interrupt path, before waiting for committing() to end: no rename starts after this (a
// commit that would start throws Error(Cancelled)), so that writers on other threads cannot keep the
// wait going or put files in place while the temporaries are removed.
void abort_renames() noexcept;

// The files one command (or one pipeline stage) writes, renamed together. Opening a set makes it the
// thread's current one; a Joined set opened inside another hands its files to the outer set at commit()
// (so that a writer of a pair can use a set of its own), an Independent one renames them itself.
class OutputSet {
 public:
  enum class Mode { Joined, Independent };
  explicit OutputSet(Mode mode = Mode::Joined);
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();  // removes the temporaries of a set not committed
  // Renames every queued temporary over its target in order, then syncs their folders. Throws Error(Io)
  // when a rename fails (the remaining temporaries are removed).
  void commit();
  // The current set of the calling thread, or nullptr.
  static OutputSet* current() noexcept;
  void add(const std::filesystem::path& temporary, const std::filesystem::path& target, bool folder = false);

 private:
  struct Entry {
    std::filesystem::path temporary, target;
    bool folder = false;
  };
  std::vector<Entry> entries_;
  OutputSet* outer_;
  Mode mode_;
  bool done_ = false;
};

}  // namespace hewmesh::io
