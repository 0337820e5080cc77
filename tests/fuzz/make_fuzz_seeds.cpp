// Writes the fuzzers' seed corpus: small valid files of every format, encoding and voxel type, made by
// code with hewmesh's own writers (plus a few hand-written files for encodings we read but do not write):
// volumes, and tet and hex meshes in every mesh format.
// Usage: make_fuzz_seeds OUT_DIR  (creates OUT_DIR/{nifti,nrrd,metaimage,raw,vtu,msh,medit,abaqus}/)
#include <hewmesh/io/mesh_io.h>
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

// Two tets sharing a face, and two hexes sharing a face, of two materials (0 and 3).
TetMesh two_tets() {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  m.tets = {{0, 1, 2, 3}, {1, 2, 3, 4}};
  m.materials = {0, 3};
  return m;
}

HexMesh two_hexes() {
  HexMesh m;
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 2; ++y)
      for (int z = 0; z < 2; ++z) m.vertices.emplace_back(x * 0.5, y, z);
  auto id = [](int x, int y, int z) { return static_cast<int32_t>(4 * x + 2 * y + z); };
  for (int x = 0; x < 2; ++x)
    m.hexes.push_back({id(x, 0, 0), id(x + 1, 0, 0), id(x + 1, 1, 0), id(x, 1, 0), id(x, 0, 1), id(x + 1, 0, 1),
                       id(x + 1, 1, 1), id(x, 1, 1)});
  m.materials = {3, 65535};
  return m;
}

void mesh_seeds(const fs::path& out) {
  const std::pair<const char*, const char*> formats[] = {{"vtu", ".vtu"}, {"msh", ".msh"}, {"medit", ".mesh"}, {"abaqus", ".inp"}};
  for (const auto& [dir, ext] : formats) {
    fs::create_directories(out / dir);
    io::write_tet_mesh(two_tets(), out / dir / (std::string("tets") + ext));
    io::write_hex_mesh(two_hexes(), out / dir / (std::string("hexes") + ext));
  }
  text(out / "vtu" / "ascii.vtu",
       "<?xml version=\"1.0\"?>\n<VTKFile type='UnstructuredGrid' header_type=\"UInt32\"><UnstructuredGrid>"
       "<Piece NumberOfPoints=\"4\" NumberOfCells=\"1\"><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" "
       "format=\"ascii\">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points><Cells><DataArray type=\"Int32\" Name=\"connectivity\" "
       "format=\"ascii\">0 1 2 3</DataArray><DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">4</DataArray>"
       "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">10</DataArray></Cells><CellData><DataArray "
       "type=\"Int32\" Name=\"gmsh:physical\" format=\"ascii\">65536</DataArray></CellData></Piece></UnstructuredGrid>"
       "</VTKFile>\n");
  std::string appended = "<VTKFile type=\"UnstructuredGrid\" header_type=\"UInt32\"><UnstructuredGrid><Piece NumberOfPoints=\"1\" "
                         "NumberOfCells=\"0\"><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" "
                         "offset=\"0\"/></Points></Piece></UnstructuredGrid><AppendedData encoding=\"raw\">_";
  appended += std::string("\x18\0\0\0", 4) + std::string(24, '\0') + "</AppendedData></VTKFile>";
  text(out / "vtu" / "appended.vtu", appended);
  text(out / "msh" / "v22.msh",
       "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 5 \"m\"\n$EndPhysicalNames\n$Nodes\n4\n4 0 0 1\n"
       "2 1 0 0\n3 0 1 0\n1 0 0 0\n$EndNodes\n$Elements\n2\n1 15 2 0 1 1\n7 4 2 5 1 1 2 3 4\n$EndElements\n");
  text(out / "abaqus" / "generate.inp",
       "*HEADING\nhand-made\n*NODE\n1, 0., 0., 0.\n2, 1., 0., 0.\n3, 0., 1., 0.\n4, 0., 0., 1.\n*ELEMENT, TYPE=C3D4\n"
       "5, 1, 2,\n 3, 4\n*ELSET, ELSET=MAT_2, GENERATE\n5, 5, 1\n");
  text(out / "medit" / "comments.mesh",
       "MeshVersionFormatted 1\n# comment\nDimension\n3\nVertices\n4\n0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n"
       "Triangles\n1\n1 2 3 0\nTetrahedra\n1\n1 2 3 4 9\nEnd\n");
}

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
    mesh_seeds(out);
  } catch (const Error& e) {
    std::fprintf(stderr, "make_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  fs::remove_all(work);
  return 0;
}
