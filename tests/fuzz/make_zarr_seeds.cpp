// Writes the Zarr fuzzer's seed corpus: for each compressor and a few dtypes, a small OME-Zarr image made
// by hewmesh's own writer, packed as fuzz_zarr.cpp reads it ("<.zarray>\0<.zattrs>\0<first chunk>").
// Usage: make_zarr_seeds OUT_DIR  (creates OUT_DIR/zarr/)
#include <hewmesh/io/ome_zarr.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fs = std::filesystem;
using namespace hewmesh;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_zarr_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = fs::path(argv[1]) / "zarr";
  fs::create_directories(out);
  const io::ZarrCodec codecs[] = {io::ZarrCodec::None, io::ZarrCodec::Zlib, io::ZarrCodec::Gzip,
                                  io::ZarrCodec::Zstd, io::ZarrCodec::BloscLz4, io::ZarrCodec::BloscZstd};
  int n = 0;
  for (io::ZarrCodec c : codecs)
    for (DataType t : {DataType::UInt8, DataType::Int16, DataType::Float32})
      for (char sep : {'.', '/'}) {
        Volume v(Grid::axis_aligned({6, 5, 4}, {0.5, 0.5, 1.0}, {1, 2, 3}));
        v.source_type = t;
        for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = static_cast<float>((i * 37) % 100);
        io::ZarrWriteOptions o;
        o.chunks = {4, 3, 2};
        o.compressor = c;
        o.dimension_separator = sep;
        o.pyramid_levels = 1;
        const fs::path store = out / "tmp.zarr";
        io::write_ome_zarr_image(v, store, o);
        std::string seed = slurp(store / "0" / ".zarray") + '\0' + slurp(store / ".zattrs") + '\0' +
                           slurp(store / "0" / (sep == '/' ? "0/0/0" : "0.0.0"));
        std::ofstream(out / ("seed" + std::to_string(n++)), std::ios::binary) << seed;
        fs::remove_all(store);
      }
  std::printf("%d zarr seeds in %s\n", n, out.c_str());
  return 0;
}
