// nibabel (Debian's python3-nibabel) reads our label NIfTI output with the voxels and affine we wrote,
// as uint8 and as uint16 (skipped when python3 or nibabel is missing).
#include <hewmesh/io/volume_io.h>

#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "test_support.h"
#include "volume_io_fixtures.h"

using namespace hewmesh;
using namespace hewmesh::test;

namespace {

std::string python() {
  const char* p = std::getenv("HEWMESH_PYTHON");
  return p && *p ? p : "python3";
}

// The script checks the file against labels computed the same way, and the affine against argv.
const char* kScript = R"PY(
import sys
import numpy as np
import nibabel as nib
path, dtype, maxlabel = sys.argv[1], sys.argv[2], int(sys.argv[3])
expect_aff = np.array([float(x) for x in sys.argv[4:20]]).reshape(4, 4)
img = nib.load(path)
data = np.asanyarray(img.dataobj)
assert str(data.dtype) == dtype, f"dtype {data.dtype}, expected {dtype}"
nx, ny, nz = data.shape
x, y, z = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
lin = x + nx * (y + ny * z)
expect = (lin * 7919) % (maxlabel + 1)
assert np.array_equal(data, expect), f"{np.count_nonzero(data != expect)} voxels differ"
assert np.allclose(img.affine, expect_aff, atol=1e-4), f"affine\n{img.affine}\nexpected\n{expect_aff}"
# The qform we write is the same transform, so viewers preferring it agree.
assert np.allclose(img.header.get_qform(), expect_aff, atol=1e-4), "qform differs"
assert nib.aff2axcodes(img.affine) == tuple(sys.argv[20]), f"axcodes {nib.aff2axcodes(img.affine)}"
print("ok", data.shape, data.dtype)
)PY";

}  // namespace

TEST_CASE("nibabel reads our label NIfTI with the same voxels, dtype and affine", "[io][labels][nibabel]") {
  if (std::system((python() + " -c 'import nibabel' > /dev/null 2>&1").c_str()) != 0)
    HEWMESH_SKIP("python3 with nibabel not available (apt install python3-nibabel)");
  auto dir = scratch_dir("nibabel_labels");
  const auto script = dir / "check.py";
  std::ofstream(script) << kScript;
  for (uint16_t max_label : {uint16_t{9}, uint16_t{400}}) {
    for (const char* name : {"labels.nii", "labels.nii.gz"}) {
      DYNAMIC_SECTION(name << " max " << max_label) {
        LabelVolume l(oblique_grid({11, 9, 6}));
        for (std::size_t i = 0; i < l.data.size(); ++i) l.data[i] = static_cast<uint16_t>(i * 7919 % (max_label + 1u));
        io::write_labels(l, dir / name);
        std::ostringstream cmd;
        cmd.precision(17);
        cmd << python() << ' ' << script.string() << ' ' << (dir / name).string() << ' '
            << (max_label <= 255 ? "uint8" : "uint16") << ' ' << max_label;
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j) cmd << ' ' << l.grid.voxel_to_world(i, j);
        cmd << ' ' << io::orientation_codes(l.grid.voxel_to_world) << " > " << (dir / "out.txt").string() << " 2>&1";
        int rc = std::system(cmd.str().c_str());
        INFO(slurp(dir / "out.txt"));
        CHECK(rc == 0);
      }
    }
  }
}
