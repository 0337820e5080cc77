// --size specs (engine/mesh/tissue_sizes.h): tissue names from the table (exact or ignoring case), label
// numbers and a default, each sized once; anything else is refused naming the offending item.
#include <hewmesh/error.h>
#include <hewmesh/mesh/tissue_sizes.h>

#include <catch2/catch.hpp>

using namespace hewmesh;

namespace {

core::TissueTable head_names() {
  core::TissueTable t;
  const char* names[] = {"scalp", "skull", "CSF", "GM", "WM"};
  for (uint16_t l = 1; l <= 5; ++l) t.tissues.push_back({l, names[l - 1], {}, {}, {l}, 0});
  return t;
}

}  // namespace

TEST_CASE("tissue sizes: names, numbers and a default give one size per material, ascending", "[tissue_sizes]") {
  const auto s = mesh::parse_tissue_sizes("GM=1, WM=3,scalp=4.5, default=6 ,7=2", head_names());
  REQUIRE(s.sizes.size() == 4);
  CHECK(s.sizes[0].material == 1);
  CHECK(s.sizes[0].mm == 4.5);
  CHECK(s.sizes[1].material == 4);
  CHECK(s.sizes[1].mm == 1);
  CHECK(s.sizes[2].material == 5);
  CHECK(s.sizes[2].mm == 3);
  CHECK(s.sizes[3].material == 7);
  CHECK(s.default_size == 6);
  const auto c = mesh::parse_tissue_sizes("csf=0.5,gm=2e0", head_names());
  REQUIRE(c.sizes.size() == 2);
  CHECK(c.sizes[0].material == 3);
  CHECK(c.sizes[0].mm == 0.5);  // below a voxel is the mesher's to clamp
  CHECK(c.default_size == 0);
  const auto n = mesh::parse_tissue_sizes("2=1,default=3");  // no table: numbers only
  REQUIRE(n.sizes.size() == 1);
  CHECK(n.sizes[0].material == 2);
  CHECK_FALSE(n.empty());
}

TEST_CASE("tissue sizes: unknown names, bad sizes and repeats are refused naming the value", "[tissue_sizes]") {
  const auto t = head_names();
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=1,brain=2", t), Catch::Contains("'brain'") && Catch::Contains("scalp, skull"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=1", {}), Catch::Contains("unknown tissue 'GM'"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=-1", t), Catch::Contains("'-1'"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=0", t), Catch::Contains("positive"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=nan", t), Catch::Contains("'nan'"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=inf", t), Catch::Contains("'inf'"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=1mm", t), Catch::Contains("'1mm'"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM", t), Catch::Contains("expected NAME=MM, got 'GM'"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=1,,WM=2", t), Catch::Contains("got ''"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("", t), Catch::Contains("empty"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("GM=1,4=2", t), Catch::Contains("already has a size"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("default=1,default=2", t), Catch::Contains("default is given twice"));
  CHECK_THROWS_WITH(mesh::parse_tissue_sizes("70000=1", t), Catch::Contains("'70000'"));
  try {
    mesh::parse_tissue_sizes("GM=x", t);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidInput);
  }
}
