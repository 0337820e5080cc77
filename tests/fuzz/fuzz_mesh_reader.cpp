// libFuzzer target for one mesh reader (HEWMESH_FUZZ_FORMAT: vtu, msh, medit, abaqus). The input is
// written to a file with that format's extension and read back with read_volume_mesh, as the tool does; a
// hewmesh::Error is the expected answer to a bad file, anything else (crash, leak, sanitizer report,
// other exception) is a bug. What reads must also round-trip: written in the same format and read again
// it gives the same vertices, cells and materials.
#include <hewmesh/error.h>
#include <hewmesh/io/mesh_io.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

std::string scratch_path(const char* ext) {
  const char* dir = std::getenv("HEWMESH_FUZZ_TMP");
  std::string d = dir && *dir ? dir : (access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
  return d + "/hewmesh-fuzz-mesh-" + std::to_string(::getpid()) + ext;
}

const char* extension() {
  const std::string f = HEWMESH_FUZZ_FORMAT;
  if (f == "vtu") return ".vtu";
  if (f == "msh") return ".msh";
  if (f == "medit") return ".mesh";
  return ".inp";
}

template <class Mesh>
bool same(const Mesh& a, const Mesh& b) {
  return a.vertices == b.vertices && a.materials == b.materials;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hewmesh;
  const std::string path = scratch_path(extension());
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const io::VolumeMeshFile m = io::read_volume_mesh(path);
    const auto nv = m.hexahedral ? m.hexes.vertices.size() : m.tets.vertices.size();
    auto in_range = [nv](const auto& cells) {
      for (const auto& c : cells)
        for (int32_t v : c)
          if (v < 0 || static_cast<std::size_t>(v) >= nv) return false;
      return true;
    };
    if (m.hexahedral ? !in_range(m.hexes.hexes) || m.hexes.materials.size() != m.hexes.hexes.size()
                     : !in_range(m.tets.tets) || m.tets.materials.size() != m.tets.tets.size())
      __builtin_trap();
    const std::string back = scratch_path((std::string(".out") + extension()).c_str());
    if (m.hexahedral) {
      io::write_hex_mesh(m.hexes, back);
      const io::VolumeMeshFile r = io::read_volume_mesh(back);
      if (!r.hexahedral || !same(r.hexes, m.hexes) || r.hexes.hexes != m.hexes.hexes) __builtin_trap();
    } else {
      io::write_tet_mesh(m.tets, back);
      const io::VolumeMeshFile r = io::read_volume_mesh(back);
      if (r.hexahedral || !same(r.tets, m.tets) || r.tets.tets != m.tets.tets) __builtin_trap();
    }
    std::remove(back.c_str());
  } catch (const Error&) {
  }
  std::remove(path.c_str());
  return 0;
}
