// Writes the fuzzers' seed corpus: small valid files of every format, encoding and voxel type, made by
// code with hewmesh's own writers (plus a few hand-written headers for encodings we read but do not write).
// Usage: make_fuzz_seeds OUT_DIR  (creates OUT_DIR/{nifti,nrrd,metaimage,raw}/)
#include <hewmesh/io/nifti_io.h>
#include <hewmesh/io/volume_io.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fs = std::filesystem;
using namespace hewmesh;

namespace {

Volume sample(DataType t, std::array<int64_t, 3> dims) {
  Grid g = Grid::axis_aligned(dims, {0.9, 1.2, 2.0}, {-10, 5, 3});
  g.voxel_to_world(0, 1) = 0.2;  // a little shear/obliqueness
  Volume v(g);
  v.source_type = t;
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = static_cast<float>((i * 37) % 100);
  return v;
}

void copy_into(const fs::path& from, const fs::path& dir, const std::string& name) {
  fs::copy_file(from, dir / name, fs::copy_options::overwrite_existing);
}

void text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  for (const char* d : {"nifti", "nrrd", "metaimage", "raw", "work"}) fs::create_directories(out / d);
  const fs::path work = out / "work";
  const DataType types[] = {DataType::UInt8, DataType::Int16, DataType::Float32, DataType::Float64, DataType::UInt32};
  int n = 0;
  try {
    for (DataType t : types) {
      Volume v = sample(t, {3, 2, 2});
      const std::string tag = std::string(to_string(t)) + "_" + std::to_string(n++);
      io::write_nifti(v, work / "a.nii");
      copy_into(work / "a.nii", out / "nifti", tag + "_n1.nii");
      io::write_nifti(v, work / "a.nii.gz");
      copy_into(work / "a.nii.gz", out / "nifti", tag + "_n1.nii.gz");
      io::write_nifti(v, work / "b.nii", {2, std::nullopt});
      copy_into(work / "b.nii", out / "nifti", tag + "_n2.nii");
      io::write_volume(v, work / "a.nrrd");
      copy_into(work / "a.nrrd", out / "nrrd", tag + ".nrrd");
      io::write_volume(v, work / "a.mha");
      copy_into(work / "a.mha", out / "metaimage", tag + ".mha");
    }
    text(out / "nrrd" / "raw_big_endian.nrrd",
         "NRRD0005\n# hand-made\ntype: short\ndimension: 3\nspace: right-anterior-superior\nsizes: 2 1 1\n"
         "space directions: (1,0,0) (0,1,0) (0,0,1)\nspace origin: (1,2,3)\nendian: big\nencoding: raw\n\n\x01\x02\x03\x04");
    text(out / "nrrd" / "ascii.nrrd", "NRRD0004\ntype: float\ndimension: 2\nsizes: 3 2\nspacings: 0.5 2\nencoding: ascii\n\n1 2 3\n4 5 6\n");
    text(out / "nrrd" / "4d.nrrd",
         "NRRD0004\ntype: uint8\ndimension: 4\nsizes: 2 1 1 2\nspace: LPS\nspace directions: (1,0,0) (0,1,0) (0,0,1) none\n"
         "encoding: raw\n\nabcd");
    text(out / "metaimage" / "msb.mha",
         "ObjectType = Image\nNDims = 3\nBinaryDataByteOrderMSB = True\nDimSize = 2 1 1\nElementSpacing = 1 1 1\n"
         "Offset = 0 0 0\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nElementType = MET_SHORT\nElementDataFile = LOCAL\n\x01\x02\x03\x04");
    // Raw: 4 bytes of dims/type selectors (see fuzz_reader.cpp), then the voxels.
    text(out / "raw" / "u8_2x2x1", std::string("\x01\x01\x00\x00", 4) + "abcd");
    text(out / "raw" / "i16_2x1x1", std::string("\x01\x00\x00\x03", 4) + "abcd");
  } catch (const Error& e) {
    std::fprintf(stderr, "make_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  fs::remove_all(work);
  return 0;
}
