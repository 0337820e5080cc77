// The flow's per-step volume sums (flow::slot_sums) are the same bits for every thread count and every
// run: they feed the volume correction, so a schedule-dependent sum moved vertices differently from run
// to run.
#include <hewmesh/flow/flow_arrays.h>

#include <catch2/catch.hpp>
#include <tbb/global_control.h>

#include <cstring>
#include <random>
#include <vector>

using namespace hewmesh;

namespace {

// A large random "surface": far more faces and vertices than one chunk of the sums, so the sum is split.
flow::FlowArrays random_arrays(std::size_t nv, std::size_t nf, std::vector<std::array<float, 4>>& pos,
                               std::vector<std::array<float, 4>>& geo) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  std::uniform_int_distribution<uint32_t> vertex(0, static_cast<uint32_t>(nv - 1)), slot(0, 5);
  flow::FlowArrays a;
  a.n_slots = 5;  // slot 5 = none
  pos.resize(nv);
  geo.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    pos[i] = {u(rng), u(rng), u(rng), 0.f};
    geo[i] = {0.f, 0.f, 0.f, std::abs(u(rng))};
  }
  a.tri.resize(3 * nf);
  for (auto& t : a.tri) t = vertex(rng);
  a.face_slot.resize(nf);
  for (auto& s : a.face_slot) {
    const uint32_t x = slot(rng), y = slot(rng);
    s = {x < 5 ? x : ~0u, y < 5 ? y : ~0u};
  }
  a.vertex_slot.resize(nv);
  for (auto& s : a.vertex_slot) {
    const uint32_t x = slot(rng);
    s = x < 5 ? x : ~0u;
  }
  a.centre = Eigen::Vector3d(1.5, -2.25, 0.125);
  return a;
}

bool same_bits(const std::vector<double>& x, const std::vector<double>& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
}

}  // namespace

TEST_CASE("the flow's volume sums are the same bits for 1, 2 and 4 threads and over 20 runs", "[flow][determinism]") {
  std::vector<std::array<float, 4>> pos, geo;
  const flow::FlowArrays a = random_arrays(200000, 400000, pos, geo);
  std::vector<double> ref;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    ref = flow::slot_sums(a, pos, geo);
  }
  REQUIRE(ref.size() == 5);
  for (int threads : {2, 4}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    for (int run = 0; run < 10; ++run) {
      INFO("threads " << threads << ", run " << run);
      CHECK(same_bits(flow::slot_sums(a, pos, geo), ref));
    }
  }
}
