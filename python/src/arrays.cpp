#include "arrays.h"

#include <hewmesh/error.h>

#include <Eigen/LU>
#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <utility>

namespace hewmesh::python {

namespace {

// The array's voxel type and whether its bytes must be swapped into the machine's order.
// The voxel types of arrays: those the readers store, and 64-bit integers (numpy's default int).
enum class Elem { U8, I8, U16, I16, U32, I32, U64, I64, F32, F64 };

DataType source_type(Elem e) {
  switch (e) {
    case Elem::U8: return DataType::UInt8;
    case Elem::I8: return DataType::Int8;
    case Elem::U16: return DataType::UInt16;
    case Elem::I16: return DataType::Int16;
    case Elem::U32: return DataType::UInt32;
    case Elem::I32: return DataType::Int32;
    case Elem::F32: return DataType::Float32;
    case Elem::U64:
    case Elem::I64:
    case Elem::F64: break;
  }
  return DataType::Float64;
}

struct Layout {
  Elem type = Elem::F32;
  bool swap = false;
  std::array<int64_t, 3> dims{};
  std::array<int64_t, 3> strides{};  // bytes
  const unsigned char* data = nullptr;
};

Layout layout_of(const py::array& a, const std::string& name) {
  if (a.ndim() != 3)
    fail(ErrorKind::InvalidInput, fmt::format("{}: expected a 3-D array (x, y, z), got {} dimensions", name, a.ndim()));
  Layout l;
  for (int d = 0; d < 3; ++d) {
    l.dims[static_cast<std::size_t>(d)] = static_cast<int64_t>(a.shape(d));
    l.strides[static_cast<std::size_t>(d)] = static_cast<int64_t>(a.strides(d));
    if (a.shape(d) < 1) fail(ErrorKind::InvalidInput, name + ": the array has no voxels");
  }
  const py::dtype dt = a.dtype();
  const char kind = dt.kind();
  const auto size = dt.itemsize();
  if (kind == 'u' && size == 1) l.type = Elem::U8;
  else if (kind == 'i' && size == 1) l.type = Elem::I8;
  else if (kind == 'u' && size == 2) l.type = Elem::U16;
  else if (kind == 'i' && size == 2) l.type = Elem::I16;
  else if (kind == 'u' && size == 4) l.type = Elem::U32;
  else if (kind == 'i' && size == 4) l.type = Elem::I32;
  else if (kind == 'u' && size == 8) l.type = Elem::U64;
  else if (kind == 'i' && size == 8) l.type = Elem::I64;
  else if (kind == 'f' && size == 4) l.type = Elem::F32;
  else if (kind == 'f' && size == 8) l.type = Elem::F64;
  else if (kind == 'b') l.type = Elem::U8;  // numpy bool: one byte, 0 or 1
  else
    fail(ErrorKind::Unsupported, fmt::format("{}: voxel type {} is not supported; expected uint8, int8, uint16, int16, uint32, "
                                             "int32, uint64, int64, float32 or float64",
                                             name, static_cast<std::string>(py::str(py::handle(dt)))));
  const char order = dt.attr("byteorder").cast<std::string>()[0];
  const bool little = std::endian::native == std::endian::little;
  l.swap = size > 1 && ((order == '>' && little) || (order == '<' && !little));
  l.data = static_cast<const unsigned char*>(a.data());
  return l;
}

template <class T>
T load(const unsigned char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if constexpr (sizeof(T) > 1) {
    if (swap) {
      unsigned char b[sizeof(T)];
      std::memcpy(b, &v, sizeof(T));
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
      std::memcpy(&v, b, sizeof(T));
    }
  }
  return v;
}

// Calls f(linear index, value) for every voxel, x fastest, with the value in the array's own type.
template <class T, class F>
void visit_typed(const Layout& l, F&& f) {
  const auto [nx, ny, nz] = l.dims;
  const auto [sx, sy, sz] = l.strides;
  int64_t i = 0;
  for (int64_t z = 0; z < nz; ++z)
    for (int64_t y = 0; y < ny; ++y) {
      const unsigned char* row = l.data + y * sy + z * sz;
      for (int64_t x = 0; x < nx; ++x, ++i) f(i, load<T>(row + x * sx, l.swap));
    }
}

template <class F>
void visit(const Layout& l, F&& f) {
  switch (l.type) {
    case Elem::U8: return visit_typed<uint8_t>(l, f);
    case Elem::I8: return visit_typed<int8_t>(l, f);
    case Elem::U16: return visit_typed<uint16_t>(l, f);
    case Elem::I16: return visit_typed<int16_t>(l, f);
    case Elem::U32: return visit_typed<uint32_t>(l, f);
    case Elem::I32: return visit_typed<int32_t>(l, f);
    case Elem::U64: return visit_typed<uint64_t>(l, f);
    case Elem::I64: return visit_typed<int64_t>(l, f);
    case Elem::F32: return visit_typed<float>(l, f);
    case Elem::F64: return visit_typed<double>(l, f);
  }
}

// The NIfTI reader's conversion (io byte_reader): float64 saturates to ±inf, the others are cast.
template <class T>
float as_float(T v) {
  if constexpr (std::is_same_v<T, double>) {
    constexpr double m = std::numeric_limits<float>::max();
    if (v > m) return std::numeric_limits<float>::infinity();
    if (v < -m) return -std::numeric_limits<float>::infinity();
  }
  return static_cast<float>(v);
}

float scaled(float v, double slope, double inter) {
  const double s = v * slope + inter;
  constexpr double m = std::numeric_limits<float>::max();
  if (s > m) return std::numeric_limits<float>::infinity();
  if (s < -m) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(s);
}

template <class T>
py::capsule owner(T&& value) {
  auto* p = new T(std::forward<T>(value));
  return py::capsule(p, [](void* q) { delete static_cast<T*>(q); });
}

template <class T>
py::array fortran_view(const Grid& g, T* data, const py::capsule& base) {
  const auto nx = static_cast<py::ssize_t>(g.dims[0]), ny = static_cast<py::ssize_t>(g.dims[1]);
  const auto nz = static_cast<py::ssize_t>(g.dims[2]);
  const auto s = static_cast<py::ssize_t>(sizeof(T));
  return py::array_t<T>({nx, ny, nz}, {s, s * nx, s * nx * ny}, data, base);
}

template <class Cell>
void check_cells(const py::array_t<int64_t>& c, std::size_t corners, std::size_t points, const std::string& name) {
  const auto r = c.unchecked<2>();
  for (py::ssize_t i = 0; i < r.shape(0); ++i)
    for (py::ssize_t k = 0; k < static_cast<py::ssize_t>(corners); ++k)
      if (r(i, k) < 0 || static_cast<uint64_t>(r(i, k)) >= points)
        fail(ErrorKind::InvalidInput, fmt::format("{}: cell {} has vertex index {}, outside 0..{}", name, i, r(i, k),
                                                  static_cast<int64_t>(points) - 1));
}

// The checked, copied arrays of a mesh with `corners` vertices per cell.
template <class Mesh, std::size_t N>
Mesh mesh_from(const py::array& points, const py::array& cells, const py::object& materials, const std::string& name,
               std::vector<std::array<int32_t, N>> Mesh::*cells_member) {
  if (points.ndim() != 2 || points.shape(1) != 3)
    fail(ErrorKind::InvalidInput, name + ": points must be a (#points, 3) array");
  if (cells.ndim() != 2 || cells.shape(1) != static_cast<py::ssize_t>(N))
    fail(ErrorKind::InvalidInput, fmt::format("{}: cells must be a (#cells, {}) array", name, N));
  const char ck = cells.dtype().kind();
  if (ck != 'i' && ck != 'u') fail(ErrorKind::InvalidInput, name + ": cells must hold integer vertex indices");
  if (points.shape(0) >= std::numeric_limits<int32_t>::max())
    fail(ErrorKind::InvalidInput, name + ": more points than 32-bit cell indices can address");
  const auto p = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
  const auto c = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(cells);
  if (!p || !c) fail(ErrorKind::InvalidInput, name + ": points must be numbers and cells integers");
  Mesh m;
  const auto np = static_cast<std::size_t>(points.shape(0)), nc = static_cast<std::size_t>(cells.shape(0));
  m.vertices.resize(np);
  const double* pd = p.data();
  for (std::size_t i = 0; i < np; ++i) {
    m.vertices[i] = {pd[3 * i], pd[3 * i + 1], pd[3 * i + 2]};
    if (!m.vertices[i].allFinite()) fail(ErrorKind::InvalidInput, fmt::format("{}: point {} is not finite", name, i));
  }
  check_cells<std::array<int32_t, N>>(c, N, np, name);
  auto& out = m.*cells_member;
  out.resize(nc);
  const int64_t* cd = c.data();
  for (std::size_t i = 0; i < nc; ++i)
    for (std::size_t k = 0; k < N; ++k) out[i][k] = static_cast<int32_t>(cd[N * i + k]);
  if (materials.is_none()) {
    m.materials.assign(nc, 1);
    return m;
  }
  const auto mat = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(materials);
  if (!mat || mat.ndim() != 1 || static_cast<std::size_t>(mat.shape(0)) != nc)
    fail(ErrorKind::InvalidInput, fmt::format("{}: materials must be a ({},) array, one per cell", name, nc));
  m.materials.resize(nc);
  for (std::size_t i = 0; i < nc; ++i) {
    const int64_t v = mat.data()[i];
    if (v < 0 || v > 65535) fail(ErrorKind::InvalidInput, fmt::format("{}: cell {} has material {}, outside 0..65535", name, i, v));
    m.materials[i] = static_cast<uint16_t>(v);
  }
  return m;
}

template <class Mesh, std::size_t N>
py::tuple mesh_arrays(Mesh&& m, std::vector<std::array<int32_t, N>> Mesh::*cells_member) {
  auto holder = std::make_unique<Mesh>(std::move(m));
  Mesh* mesh = holder.get();
  const py::capsule base = owner(std::move(holder));
  const auto nv = static_cast<py::ssize_t>(mesh->vertices.size());
  const auto& cells = mesh->*cells_member;
  const auto nc = static_cast<py::ssize_t>(cells.size());
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "points are packed xyz triples");
  const auto n = static_cast<py::ssize_t>(N);
  py::array points = py::array_t<double>({nv, py::ssize_t(3)}, {py::ssize_t(3 * sizeof(double)), py::ssize_t(sizeof(double))},
                                         nv ? mesh->vertices.front().data() : nullptr, base);
  py::array cell_array = py::array_t<int32_t>({nc, n}, {py::ssize_t(N * sizeof(int32_t)), py::ssize_t(sizeof(int32_t))},
                                              nc ? cells.front().data() : nullptr, base);
  py::array materials = py::array_t<uint16_t>({nc}, {py::ssize_t(sizeof(uint16_t))}, nc ? mesh->materials.data() : nullptr, base);
  return py::make_tuple(points, cell_array, materials);
}

}  // namespace

Grid grid_from(const py::array& data, const py::object& affine, int sform_code, int qform_code, const std::string& name) {
  Grid g;
  if (data.ndim() != 3)
    fail(ErrorKind::InvalidInput, fmt::format("{}: expected a 3-D array (x, y, z), got {} dimensions", name, data.ndim()));
  for (int d = 0; d < 3; ++d) g.dims[static_cast<std::size_t>(d)] = static_cast<int64_t>(data.shape(d));
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(affine);
  const std::string bad = name + ": the affine must be a finite 4x4 voxel-to-world matrix (mm) with an invertible 3x3 part";
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) fail(ErrorKind::InvalidInput, bad);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) g.voxel_to_world(r, c) = a.at(r, c);
  if (!g.voxel_to_world.allFinite() || std::abs(g.voxel_to_world.topLeftCorner<3, 3>().determinant()) < 1e-12)
    fail(ErrorKind::InvalidInput, bad);
  for (int c = 0; c < 3; ++c) g.spacing[static_cast<std::size_t>(c)] = g.voxel_to_world.col(c).head<3>().norm();
  g.sform_code = sform_code;
  g.qform_code = qform_code;
  return g;
}

Volume volume_from_array(const py::array& data, const Grid& grid, double slope, double inter, const std::string& name) {
  const Layout l = layout_of(data, name);
  if (l.dims != grid.dims) fail(ErrorKind::Internal, "internal error: " + name + ": grid and array dims differ");
  Volume v(grid);
  const bool scale = slope != 1.0 || inter != 0.0;
  v.source_type = scale ? DataType::Float32 : source_type(l.type);
  float* out = v.data.data();
  visit(l, [&](int64_t i, auto value) { out[i] = scale ? scaled(as_float(value), slope, inter) : as_float(value); });
  return v;
}

LabelVolume labels_from_array(const py::array& data, const Grid& grid, const std::string& name) {
  const Layout l = layout_of(data, name);
  if (l.dims != grid.dims) fail(ErrorKind::Internal, "internal error: " + name + ": grid and array dims differ");
  LabelVolume v(grid);
  int64_t bad_int = 0, negative = 0, too_big = 0, first = -1;
  double first_value = 0;
  uint16_t* out = v.data.data();
  visit(l, [&](int64_t i, auto value) {
    const double x = static_cast<double>(value);
    bool ok = true;
    if (!std::isfinite(x) || x != std::floor(x)) ++bad_int, ok = false;
    else if (x < 0) ++negative, ok = false;
    else if (x > 65535) ++too_big, ok = false;
    if (ok) out[i] = static_cast<uint16_t>(x);
    else if (first < 0) first = i, first_value = x;
  });
  if (first >= 0) {
    const auto& d = grid.dims;
    const int64_t x = first % d[0], y = (first / d[0]) % d[1], z = first / (d[0] * d[1]);
    std::string what = bad_int ? std::to_string(bad_int) + " non-integer" : "";
    if (negative) what += (what.empty() ? "" : ", ") + std::to_string(negative) + " negative";
    if (too_big) what += (what.empty() ? "" : ", ") + std::to_string(too_big) + " above 65535";
    fail(ErrorKind::InvalidInput, fmt::format("{}: not a label image: {} voxel values (first at voxel {},{},{}: {}); expected integers 0..65535",
                                              name, what, x, y, z, first_value));
  }
  return v;
}

py::array volume_array(Volume&& v) {
  auto holder = std::make_unique<Volume>(std::move(v));
  float* data = holder->data.data();
  const Grid grid = holder->grid;
  return fortran_view(grid, data, owner(std::move(holder)));
}

py::array labels_array(LabelVolume&& v) {
  auto holder = std::make_unique<LabelVolume>(std::move(v));
  uint16_t* data = holder->data.data();
  const Grid grid = holder->grid;
  return fortran_view(grid, data, owner(std::move(holder)));
}

py::array affine_array(const Grid& g) {
  py::array_t<double> a({4, 4});
  auto w = a.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) w(r, c) = g.voxel_to_world(r, c);
  return a;
}

py::tuple tet_mesh_arrays(TetMesh&& m) { return mesh_arrays(std::move(m), &TetMesh::tets); }
py::tuple hex_mesh_arrays(HexMesh&& m) { return mesh_arrays(std::move(m), &HexMesh::hexes); }

TetMesh tet_mesh_from(const py::array& points, const py::array& cells, const py::object& materials, const std::string& name) {
  return mesh_from(points, cells, materials, name, &TetMesh::tets);
}

HexMesh hex_mesh_from(const py::array& points, const py::array& cells, const py::object& materials, const std::string& name) {
  return mesh_from(points, cells, materials, name, &HexMesh::hexes);
}

}  // namespace hewmesh::python
