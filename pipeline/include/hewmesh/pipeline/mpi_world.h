// The ranks of a run started by an MPI launcher (`mpirun -np N hewmesh ...`): a tiny communicator
// interface (rank, size, barrier, broadcast of bytes and strings, allreduce of int64 sum and max) that
// the streamed segmentation distributes its blocks with (streamed_segmentation.h), a single-process
// implementation that is always there, and an MPI one compiled only when hewmesh is built with
// HEWMESH_MPI (CMake option, on when an MPI C library is found).
//
// open_world() calls MPI_Init only when the process was started by a launcher (one of the environment
// variables OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_SIZE is set); the world it returns calls
// MPI_Finalize when destroyed, so the CLI holds it for the life of the process. A rank that waits in a
// collective sleeps between polls (a millisecond at most) instead of spinning, so that ranks
// oversubscribing a machine (more ranks than cores, or ranks waiting while rank 0 merges) leave the cores
// to the ranks that compute. Only the thread that opened the world calls it (MPI_THREAD_FUNNELED); the
// TBB threads never do.
//
// on_every_rank(world, step) is how a collective run stays in step when a rank fails: every rank runs
// its part of the step, then all learn whether any threw, and if one did, every rank throws the same
// AgreedError (the lowest failing rank's kind and message), so that all exit alike and none waits in a
// later collective for a rank that left.
#pragma once
#include <hewmesh/error.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace hewmesh::pipeline {

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;        // 0 .. size() − 1
  virtual int size() const = 0;        // ≥ 1
  virtual int local_size() const = 0;  // ranks on this machine (sharing its memory), ≥ 1
  virtual void barrier() = 0;
  // Root's bytes to every rank: the others' `bytes` are replaced (any size).
  virtual void broadcast(std::vector<std::byte>& bytes, int root) = 0;
  // Element-wise over the ranks, in place; every rank passes as many values.
  virtual void allreduce_sum(std::span<int64_t> values) = 0;
  virtual void allreduce_max(std::span<int64_t> values) = 0;

  std::string broadcast(const std::string& s, int root);  // root's s, on every rank
  int64_t sum(int64_t v);                                  // exact, over the ranks
  int64_t max(int64_t v);
  int64_t min(int64_t v);  // v > INT64_MIN
};

// One process: rank 0 of 1; every collective returns at once with the values given.
class SingleProcess final : public Communicator {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  int local_size() const override { return 1; }
  void barrier() override {}
  void broadcast(std::vector<std::byte>&, int) override {}
  void allreduce_sum(std::span<int64_t>) override {}
  void allreduce_max(std::span<int64_t>) override {}
};

// An error every rank of a collective step throws alike (see on_every_rank): the CLI prints it on rank 0
// only.
class AgreedError : public Error {
 public:
  using Error::Error;
};

// Whether this hewmesh has the MPI communicator (built with HEWMESH_MPI).
bool mpi_built_in();
// The MPI library's name and version ("Open MPI v4.1.4"), "" without HEWMESH_MPI.
std::string mpi_library_version();
// Whether an MPI launcher started this process (OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_SIZE set).
bool started_by_launcher();
// The launcher's world size and this process's rank from the environment (OMPI_COMM_WORLD_SIZE or
// PMI_SIZE; OMPI_COMM_WORLD_RANK, PMIX_RANK or PMI_RANK): 1 and 0 when not started by one, or when they
// are not given.
int launcher_world_size();
int launcher_rank();

// The MPI world (MPI_Init now, MPI_Finalize when it is destroyed) when built with HEWMESH_MPI and started
// by a launcher; a SingleProcess otherwise. At most one per process.
std::unique_ptr<Communicator> open_world();

// Runs step on this rank, then agrees with every other rank on whether any threw (an allreduce, so no
// rank is left waiting): when none did, returns; when some did, every rank throws AgreedError with the
// lowest failing rank's kind and message (prefixed "rank R of N: " for R ≠ 0). A std::bad_alloc becomes
// InvalidInput ("out of memory"), another std::exception Internal, as the CLI maps them. With one rank,
// step runs and what it throws passes through unchanged.
void on_every_rank(Communicator& world, const std::function<void()>& step);

}  // namespace hewmesh::pipeline
