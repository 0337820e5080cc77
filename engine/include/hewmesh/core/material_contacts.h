// material_contacts: which materials touch which, in a label volume and in a cell mesh, and the
// contacts a set of rules forbids (a head model for a field solver: grey matter never touching the
// skull, CSF never touching the scalp, ...).
//   label volume: the voxel pairs with different labels that are face neighbours (6-connectivity) or,
//                 with Connectivity::Full, that share a face, an edge or a corner (26-connectivity);
//                 background (0) counts like any label.
//   tet / hex mesh: the interface faces, i.e. faces shared by two cells of different materials; faces on
//                 the mesh boundary count as a contact with material kMeshOutside.
// Returns one entry per unordered pair that occurs (a < b), sorted by (a, b), with its count.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::core {

// The material a mesh-boundary face touches (the outside of the mesh).
inline constexpr uint32_t kMeshOutside = 65536;

struct MaterialPair {
  uint32_t a = 0, b = 0;  // any order on input; a < b in results
};

struct MaterialContact {
  uint32_t a = 0, b = 0;  // a < b
  int64_t count = 0;      // voxel pairs or interface faces
};

enum class ContactConnectivity { Face, Full };

std::vector<MaterialContact> label_contacts(const LabelVolume& labels, ContactConnectivity c = ContactConnectivity::Face);
std::vector<MaterialContact> material_contacts(const TetMesh& mesh);
std::vector<MaterialContact> material_contacts(const HexMesh& mesh);

// The entries of `contacts` whose pair (in either order) is in `forbidden`.
std::vector<MaterialContact> forbidden_contacts(const std::vector<MaterialContact>& contacts,
                                                std::span<const MaterialPair> forbidden);

}  // namespace hewmesh::core
