// mesh_names: what the mesh writers (cell_mesh_writer.h) call each material and each interface, and the
// numbers they give them, from MeshWriteOptions (mesh_io.h describes the result per format). Internal to
// engine/io.
#pragma once
#include <hewmesh/io/mesh_io.h>

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace hewmesh::io::detail {

inline constexpr int kOutside = 65536;  // the "material" beyond the mesh boundary in an interface pair

struct InterfaceName {
  int a = 0, b = kOutside;  // materials, a < b (b = kOutside: a's boundary)
  std::string name;         // "<a>|<b>" or "<a>|outside"
  std::string group;        // its physical group's name: name, or "<tissue>_surface" with SimNIBS tags
  std::string abaqus;       // its *Surface name
  int number = 0;           // dim-2 physical tag and Medit reference (SimNIBS: 1000 + tag)
  int entity = 0;           // its Gmsh surface entity, 1, 2, ... in (a, b) order
};

struct MeshNames {
  bool named = false;  // names and interfaces are written
  bool simnibs = false;
  GmshVersion msh = GmshVersion::V41;
  std::map<uint16_t, int> number;          // written number of each material present
  std::map<uint16_t, std::string> name;    // its name
  std::map<uint16_t, std::string> abaqus;  // its *Elset name
  std::vector<InterfaceName> interfaces;   // ascending (a, b)
  int material_number(uint16_t m) const {
    const auto it = number.find(m);
    return it == number.end() ? m : it->second;
  }
};

// materials: those present, ascending; pairs: the interfaces present (a < b, b = kOutside for a's
// boundary), ascending. `file` names the output in errors (Error(InvalidInput) for a material without a
// SimNIBS tag when options.tags is SimNIBS).
MeshNames mesh_names(const std::vector<uint16_t>& materials, const std::vector<std::pair<int, int>>& pairs,
                     const MeshWriteOptions& options, const std::string& file);

}  // namespace hewmesh::io::detail
