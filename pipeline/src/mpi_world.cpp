// The communicator: the single-process one's conveniences, the launcher's environment, on_every_rank, and
// (HEWMESH_MPI only) the MPI world on MPI_COMM_WORLD with non-blocking collectives polled with a sleep.
#include <hewmesh/pipeline/mpi_world.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <optional>
#include <thread>

#if HEWMESH_MPI
#define OMPI_SKIP_MPICXX 1  // the C API only: the deprecated C++ bindings need libmpi_cxx
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace hewmesh::pipeline {

namespace {

// The environment variable's value as a non-negative int, or -1 when absent or not a number.
int env_int(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return -1;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  return *end == '\0' && n >= 0 && n <= std::numeric_limits<int>::max() ? static_cast<int>(n) : -1;
}

#if HEWMESH_MPI

// Waits for r, sleeping between tests (50 µs, doubling to 1 ms) rather than spinning in MPI_Wait, so that
// a waiting rank leaves its core to the ranks that compute.
void wait_for(MPI_Request& r) {
  auto pause = std::chrono::microseconds(50);
  for (int done = 0;;) {
    MPI_Test(&r, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::microseconds(1000));
  }
}

class MpiWorld final : public Communicator {
 public:
  MpiWorld() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    MPI_Comm local;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &local);
    MPI_Comm_size(local, &local_size_);
    MPI_Comm_free(&local);
  }
  ~MpiWorld() override { MPI_Finalize(); }
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int local_size() const override { return local_size_; }
  void barrier() override {
    MPI_Request r;
    MPI_Ibarrier(MPI_COMM_WORLD, &r);
    wait_for(r);
  }
  void broadcast(std::vector<std::byte>& bytes, int root) override {
    int64_t n = static_cast<int64_t>(bytes.size());
    MPI_Request r;
    MPI_Ibcast(&n, 1, MPI_INT64_T, root, MPI_COMM_WORLD, &r);
    wait_for(r);
    bytes.resize(static_cast<std::size_t>(n));
    // In pieces of at most 1 GiB: MPI counts are int.
    for (int64_t at = 0; at < n; at += int64_t{1} << 30) {
      const int piece = static_cast<int>(std::min<int64_t>(n - at, int64_t{1} << 30));
      MPI_Ibcast(bytes.data() + at, piece, MPI_BYTE, root, MPI_COMM_WORLD, &r);
      wait_for(r);
    }
  }
  void allreduce_sum(std::span<int64_t> v) override { allreduce(v, MPI_SUM); }
  void allreduce_max(std::span<int64_t> v) override { allreduce(v, MPI_MAX); }

 private:
  void allreduce(std::span<int64_t> v, MPI_Op op) {
    if (v.empty()) return;
    MPI_Request r;
    MPI_Iallreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_INT64_T, op, MPI_COMM_WORLD, &r);
    wait_for(r);
  }
  int rank_ = 0, size_ = 1, local_size_ = 1;
};

#endif

}  // namespace

std::string Communicator::broadcast(const std::string& s, int root) {
  std::vector<std::byte> b(s.size());
  std::memcpy(b.data(), s.data(), s.size());
  broadcast(b, root);
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

int64_t Communicator::sum(int64_t v) {
  allreduce_sum(std::span<int64_t>(&v, 1));
  return v;
}

int64_t Communicator::max(int64_t v) {
  allreduce_max(std::span<int64_t>(&v, 1));
  return v;
}

int64_t Communicator::min(int64_t v) { return -max(-v); }

bool mpi_built_in() {
#if HEWMESH_MPI
  return true;
#else
  return false;
#endif
}

std::string mpi_library_version() {
#if HEWMESH_MPI
  char text[MPI_MAX_LIBRARY_VERSION_STRING];
  int n = 0;
  MPI_Get_library_version(text, &n);  // callable before MPI_Init
  std::string s(text, static_cast<std::size_t>(std::max(n, 0)));
  return s.substr(0, s.find_first_of(",\n"));
#else
  return "";
#endif
}

bool started_by_launcher() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_SIZE");
}

int launcher_world_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const int n = env_int(name); n >= 1) return n;
  return 1;
}

int launcher_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const int r = env_int(name); r >= 0) return r;
  return 0;
}

std::unique_ptr<Communicator> open_world() {
#if HEWMESH_MPI
  if (started_by_launcher()) return std::make_unique<MpiWorld>();
#endif
  return std::make_unique<SingleProcess>();
}

void on_every_rank(Communicator& world, const std::function<void()>& step) {
  if (world.size() == 1) return step();
  std::optional<std::pair<ErrorKind, std::string>> mine;
  try {
    step();
  } catch (const Error& e) {
    mine.emplace(e.kind(), e.what());
  } catch (const std::bad_alloc&) {
    mine.emplace(ErrorKind::InvalidInput, "out of memory");
  } catch (const std::exception& e) {
    mine.emplace(ErrorKind::Internal, std::string("internal error: ") + e.what());
  }
  // The lowest failing rank r, as size − r (0: none failed).
  const int64_t first = world.max(mine ? world.size() - world.rank() : 0);
  if (first == 0) return;
  const int root = world.size() - static_cast<int>(first);
  std::string said;
  if (world.rank() == root) said = std::string(1, static_cast<char>('0' + static_cast<int>(mine->first))) + mine->second;
  said = world.broadcast(said, root);
  const auto kind = static_cast<ErrorKind>(said.empty() ? int(ErrorKind::Internal) : said[0] - '0');
  const std::string where = root == 0 ? "" : "rank " + std::to_string(root) + " of " + std::to_string(world.size()) + ": ";
  throw AgreedError(kind, where + (said.empty() ? "" : said.substr(1)));
}

}  // namespace hewmesh::pipeline
