// Tissue tables: hewmesh's rows, FreeSurfer's colour table and ITK-SNAP's label file read as written,
// merges resolved, bad tables refused with the file and line, label volumes relabelled by a table, and
// SimNIBS's numbering.
#include <hewmesh/core/relabel_tissues.h>
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/error.h>
#include <hewmesh/io/tissue_table_io.h>

#include <catch2/catch.hpp>
#include <fstream>

#include "test_support.h"

using namespace hewmesh;

namespace {

std::vector<uint16_t> sources(const core::TissueTable& t, const std::string& name) {
  const core::Tissue* x = t.find_name(name);
  REQUIRE(x != nullptr);
  return x->sources;
}

// The message of the InvalidInput error that parsing `text` throws.
std::string refusal(const std::string& text) {
  try {
    io::parse_tissue_table(text, "t.txt");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidInput);
    return e.what();
  }
  FAIL("no error for:\n" << text);
  return "";
}

}  // namespace

TEST_CASE("a FreeSurfer colour table subset is read as written, rows of one name merging", "[tissues]") {
  const auto t = io::parse_tissue_table(
      "#$Id: FreeSurferColorLUT.txt,v 1.105 $\n"
      "#No. Label Name:                            R   G   B   A\n"
      "\n"
      "0   Unknown                                 0   0   0   0\n"
      "2   WM                                      245 245 245 0\n"
      "41  WM                                      245 245 245 0\n"
      "3   Left-Cerebral-Cortex                    205 62  78  0\n"
      "24  CSF                                     60  60  60  0\n",
      "lut.txt");
  REQUIRE(t.tissues.size() == 4);
  CHECK(t.tissues[0].name == "Unknown");
  CHECK(t.find(2)->name == "WM");
  CHECK(sources(t, "WM") == std::vector<uint16_t>{2, 41});
  CHECK(t.find(41) == nullptr);
  CHECK(t.find(3)->colour == std::array<uint8_t, 3>{205, 62, 78});
  CHECK(t.find(3)->line == 7);
  CHECK(t.simnibs_tag(2) == 1);
  CHECK(t.simnibs_tag(24) == 3);
  CHECK_FALSE(t.simnibs_tag(3).has_value());
}

TEST_CASE("an ITK-SNAP label description file is read with its quoted names", "[tissues]") {
  const auto t = io::parse_tissue_table(
      "################################################\n"
      "# ITK-SnAP Label Description File\n"
      "# File format: \n"
      "# IDX   -R-  -G-  -B-  -A--  VIS MSH  LABEL\n"
      "################################################\n"
      "    0     0    0    0        0  0  0    \"Clear Label\"\n"
      "    1   255    0    0        1  1  1    \"White Matter\"\n"
      "    2     0  255    0      0.5  1  1    \"Grey matter\"\n",
      "itk.txt");
  REQUIRE(t.tissues.size() == 3);
  CHECK(t.find(1)->name == "White Matter");
  CHECK(t.find(1)->colour == std::array<uint8_t, 3>{255, 0, 0});
  CHECK(t.simnibs_tag(1) == 1);
  CHECK(t.simnibs_tag(2) == 2);
}

TEST_CASE("hewmesh rows merge input labels and take over rows by number or by name", "[tissues]") {
  const auto t = io::parse_tissue_table(
      "2   Left-Cerebral-White-Matter   245 245 245 0\n"
      "41  Right-Cerebral-White-Matter  245 245 245 0\n"
      "3   Left-Cerebral-Cortex         205 62 78 0\n"
      "1 WM merge: 2, 41                 # rows 2 and 41 become WM\n"
      "2000 GM #cd3e4e simnibs=2 merge: Left-Cerebral-Cortex, 42\n"
      "5 \"Cerebro spinal\" merge:4,43, 24\n"
      "0 background\n",
      "tissues.txt");
  REQUIRE(t.tissues.size() == 4);
  CHECK(sources(t, "WM") == std::vector<uint16_t>{2, 41});
  CHECK(t.find(1)->colour == std::array<uint8_t, 3>{245, 245, 245});  // from the rows it took over
  CHECK(sources(t, "GM") == std::vector<uint16_t>{3, 42});
  CHECK(t.find(2000)->colour == std::array<uint8_t, 3>{0xcd, 0x3e, 0x4e});
  CHECK(t.find(2000)->simnibs == 2);
  CHECK(sources(t, "Cerebro spinal") == std::vector<uint16_t>{4, 24, 43});
  CHECK(sources(t, "background") == std::vector<uint16_t>{0});
  CHECK(t.find_name("Left-Cerebral-Cortex") == nullptr);
}

TEST_CASE("the JSON form gives the same table", "[tissues]") {
  const auto t = io::parse_tissue_table(
      R"({"tissues": [{"label": 1, "name": "WM", "colour": "#f5f5f5", "merge": [2, 41]},
                      {"label": 2, "name": "GM", "colour": [205, 62, 78], "merge": [3, 42]},
                      {"label": 3, "name": "CSF", "simnibs": 3, "merge": [24]}]})",
      "t.json");
  REQUIRE(t.tissues.size() == 3);
  CHECK(sources(t, "WM") == std::vector<uint16_t>{2, 41});
  CHECK(t.find(2)->colour == std::array<uint8_t, 3>{205, 62, 78});
  CHECK(sources(t, "CSF") == std::vector<uint16_t>{24});
  // A hewmesh row is no colour-table row: its number in another's merge list is an input label.
  CHECK_THROWS_WITH(io::parse_tissue_table("3 CSF\n2 GM merge: 3, 42\n", "t.txt"),
                    Catch::Contains("input label 3 is merged into both 'GM'"));
  CHECK_THROWS_WITH(io::parse_tissue_table(R"([{"label": 1, "name": "WM", "colour": [1, 2, 300]}])", "t.json"),
                    Catch::Contains("t.json: tissues[0]: colour"));
  CHECK_THROWS_WITH(io::parse_tissue_table(R"({"tissues": [{"label": 1}]})", "t.json"), Catch::Contains("name"));
}

TEST_CASE("bad tables are refused naming the file, the line and what is wrong", "[tissues]") {
  CHECK_THAT(refusal("1 WM\n2 GM\n1 CSF\n"), Catch::Contains("t.txt: line 3: label 1 is defined twice (also at line 1)"));
  CHECK_THAT(refusal("1 WM 256 0 0 0\n"), Catch::Contains("t.txt: line 1: red 256 is outside 0..255"));
  CHECK_THAT(refusal("  1   255 0 0   1.5  1 1  \"A\"\n"), Catch::Contains("line 1: opacity 1.5 is outside 0..1"));
  CHECK_THAT(refusal("1 WM\n2 GM merge: Cortex\n"), Catch::Contains("line 2: merge: 'Cortex' names no row"));
  CHECK_THAT(refusal("1 WM merge: 2, 41\n3 GM merge: 41\n"),
             Catch::Contains("line 2: input label 41 is merged into both 'WM' (t.txt: line 1) and 'GM'"));
  CHECK_THAT(refusal("1 WM\n2 GM\n3 A merge: WM\n4 B merge: WM\n"), Catch::Contains("'WM' is merged into both 'A' and 'B'"));
  CHECK_THAT(refusal("WM 1\n"), Catch::Contains("line 1: 'WM': expected a label number first"));
  CHECK_THAT(refusal("70000 WM\n"), Catch::Contains("label 70000 is outside 0..65535"));
  CHECK_THAT(refusal("1 WM red\n"), Catch::Contains("line 1: unexpected 'red' after the name"));
  CHECK_THAT(refusal("1 #ffffff\n"), Catch::Contains("label 1 has no name"));
  CHECK_THAT(refusal("1 WM simnibs=1\n2 GM simnibs=1\n"), Catch::Contains("SimNIBS tag 1 is given to both"));
  CHECK_THAT(refusal("# nothing\n"), Catch::Contains("no tissues"));
  CHECK_THROWS_AS(io::read_tissue_table(test::scratch_dir("tissues_missing") / "none.txt"), Error);
}

TEST_CASE("a label volume is relabelled by its table, unlisted labels refused or made background", "[tissues]") {
  const auto t = io::parse_tissue_table("1 WM merge: 2, 41\n2 GM merge: 3, 42\n3 CSF merge: 24\n", "t.txt");
  LabelVolume in(Grid::axis_aligned({8, 1, 1}, {1, 1, 1}));
  in.data = {0, 2, 41, 3, 42, 24, 2, 0};
  const LabelVolume out = core::relabel_tissues(in, t, core::UnlistedLabels::Error, "aseg.nii.gz");
  CHECK(out.data == std::vector<uint16_t>{0, 1, 1, 2, 2, 3, 1, 0});
  CHECK(out.grid.same_geometry(in.grid));
  in.data[7] = 77;
  in.data[0] = 5;
  CHECK_THROWS_WITH(core::relabel_tissues(in, t, core::UnlistedLabels::Error, "aseg.nii.gz"),
                    Catch::Contains("aseg.nii.gz: labels 5 (1 voxels), 77 (1 voxels) are not in the tissue table t.txt") &&
                        Catch::Contains("--unlisted background"));
  core::RelabelReport r;
  const LabelVolume bg = core::relabel_tissues(in, t, core::UnlistedLabels::Background, "aseg.nii.gz", &r);
  CHECK(bg.data == std::vector<uint16_t>{0, 1, 1, 2, 2, 3, 1, 0});
  CHECK(r.unlisted == std::vector<uint16_t>{5, 77});
  CHECK(r.unlisted_voxels == 2);
}

TEST_CASE("SimNIBS numbering: tissue tags by name and surface tags by SimNIBS's hierarchy", "[tissues]") {
  CHECK(core::simnibs_tag_for_name("White-Matter") == 1);
  CHECK(core::simnibs_tag_for_name("grey matter") == 2);
  CHECK(core::simnibs_tag_for_name("Skull") == 4);
  CHECK(core::simnibs_tag_for_name("Eye_balls") == 6);
  CHECK(core::simnibs_tag_for_name("Spongy bone") == 8);
  CHECK_FALSE(core::simnibs_tag_for_name("air").has_value());
  CHECK(core::simnibs_surface_tag(2, 1) == 1001);   // WM/GM: the WM surface
  CHECK(core::simnibs_surface_tag(2, 3) == 1002);   // pial
  CHECK(core::simnibs_surface_tag(4, 3) == 1003);   // CSF/skull
  CHECK(core::simnibs_surface_tag(4, 5) == 1004);   // skull/scalp
  CHECK(core::simnibs_surface_tag(5, std::nullopt) == 1005);  // the skin
  CHECK(core::simnibs_surface_tag(3, 9) == 1009);   // blood before CSF
  CHECK(core::simnibs_surface_tag(5, 6) == 1006);   // eyes before scalp
  CHECK(core::simnibs_surface_tag(12, 11) == 1011);  // tags outside the hierarchy: ascending
  const auto s = core::simnibs_tissue_table();
  CHECK(s.tissues.size() == 10);
  CHECK(s.name(7) == "Compact_bone");
  CHECK(s.simnibs_tag(5) == 5);
}
