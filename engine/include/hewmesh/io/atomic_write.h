// Writing a file so that it is either complete or absent: the content goes to a temporary file in the
// target's folder (".<name>.hewmesh-tmp-<pid>-<n>"), is flushed, and is renamed over the target only on
// success. A failure (exception, full disk) removes the temporary and leaves any existing target as it
// was. Interrupts: temporaries in flight are listed so that the tool's SIGINT/SIGTERM handler can
// remove them (remove_pending_temporaries(), async-signal-safe) before exiting.
#pragma once
#include <filesystem>
#include <functional>
#include <ostream>

namespace hewmesh::io {

// Calls write(out) with a binary stream on the temporary; renames it to `target` when write returns and
// the stream is good. Throws Error(Io) naming `target` on any failure.
void write_atomic(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write);

// For writers that need a path (e.g. a C library): returns a temporary path beside `target`; call
// commit_temporary() to rename it into place, or discard_temporary() on failure.
std::filesystem::path make_temporary(const std::filesystem::path& target);
void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& target);
void discard_temporary(const std::filesystem::path& temporary) noexcept;

// Unlinks every temporary still in flight. Async-signal-safe (unlink on a fixed-size table).
void remove_pending_temporaries() noexcept;

}  // namespace hewmesh::io
