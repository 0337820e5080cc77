// The targets on the BrainWeb phantom (CSF 1, GM 2+8, WM 3, others 0). About 30 s, so hidden
// from ctest ("[.]"): run by hand, `test_engine "[brainweb_hex]" -s`, to measure.
#include <hewmesh/io/volume_io.h>
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/core/hex_topology.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <test_support.h>

using namespace hewmesh;

TEST_CASE("BrainWeb CSF/GM/WM hex mesh meets the issue's quality and volume targets", "[.][brainweb_hex]") {
  const auto file = test::shared_data_file("brainweb/phantom_1.0mm_normal_crisp.rawb.gz");
  io::ReadOptions ro;
  ro.raw.dims = std::array<int64_t, 3>{181, 217, 181};
  LabelVolume l = io::read_labels(file, ro);
  for (auto& x : l.data) x = x == 1 ? 1 : (x == 2 || x == 8) ? 2 : x == 3 ? 3 : 0;
  mesh::MeshHexParams p;
  if (const char* w = std::getenv("HEX_W")) p.mass_centre_weight = std::atof(w);
  if (const char* t = std::getenv("HEX_T")) p.pillowing.thickness = std::atof(t);
  if (const char* s = std::getenv("HEX_SWEEPS")) p.contour.max_repair_sweeps = std::atoi(s);
  if (const char* s = std::getenv("HEX_TARGET")) p.optimization.target = std::atof(s);
  if (const char* s = std::getenv("HEX_PASSES")) p.optimization.max_passes = std::atoi(s);
  if (const char* s = std::getenv("HEX_OPT")) p.optimize = std::atoi(s) != 0;
  if (const char* s = std::getenv("HEX_TWISTS")) p.contour.repair_twists = std::atoi(s) != 0;
  mesh::MeshHexReport r;
  const HexMesh m = mesh::mesh_hex(l, p, &r);
  const auto& q = r.quality;
  WARN("hexes " << q.elements << " vertices " << q.vertices << " repaired voxels " << r.contour.repaired_voxels
       << " | contour " << r.contour.seconds << " s, pillow " << r.pillowing.seconds << " s ("
       << r.pillowing.pillowed_faces << " faces, doublets " << r.pillowing.doublets_before << " -> "
       << r.pillowing.doublets_after << ", adjusted " << r.pillowing.adjusted_vertices << ", non-positive "
       << r.pillowing.non_positive_hexes << "), move " << r.move.seconds << " s (" << r.move.reached << "/"
       << r.move.targets << " reached, " << r.move.partly << " partly), optimise " << r.optimization.seconds
       << " s (" << r.optimization.moves << " moves, " << r.optimization.passes << " passes, min "
       << r.optimization.scaled_jacobian_min_before << " -> " << r.optimization.scaled_jacobian_min_after
       << ") | total " << r.seconds << " s");
  WARN("inverted " << q.inverted << " SJ min " << q.scaled_jacobian_min << " mean " << q.scaled_jacobian_mean
       << " condition max " << q.condition_max);
  for (std::size_t i = 0; i < r.contour.materials.size(); ++i) {
    const auto& s = r.contour.materials[i];
    const double vol = q.materials[i].volume;
    WARN("material " << s.material << " voxels " << s.voxels << " volume " << vol << " error "
         << 100 * (vol - s.voxel_volume) / s.voxel_volume << " %");
    CHECK(std::abs(vol - s.voxel_volume) <= 0.02 * s.voxel_volume);
  }
  const auto c = core::check_hex_mesh(m);
  WARN("check: " << (c.ok() ? "ok" : c.summary()) << " doublets " << c.doublets);
  CHECK(c.ok());
  CHECK(q.inverted == 0);
  CHECK(q.scaled_jacobian_min >= 0.3);
  CHECK(q.condition_max <= 10);
  CHECK(r.seconds <= 30);
}
