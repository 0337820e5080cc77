// hewmesh convert IN OUT: reads any supported volume and writes it as NIfTI (.nii, .nii.gz), NRRD (.nrrd,
// .nhdr), MetaImage (.mha, .mhd) or OME-Zarr (.zarr), keeping its geometry, its voxel type and every value
// exactly (integers of every width, float64 as float64; a .zarr output up to 24-bit integers), or stored as
// --output-type when every value fits that type.
#include <hewmesh/io/volume_io.h>

#include <fmt/format.h>

#include <memory>
#include <optional>

#include "commands.h"
#include "terminal.h"
#include "volume_options.h"

namespace hewmesh::tool {

namespace {

struct ConvertArgs {
  std::string in, out;
  io::ReadOptions read;
  io::WriteOptions write;
  std::optional<DataType> out_type;
};

void run_convert(const GlobalOptions& g, ConvertArgs& a) {
  a.read.allow_nonfinite = true;  // a conversion copies NaN/Inf as they are
  io::VolumeFileInfo info;
  const io::TypedVolume v = io::read_volume_typed(a.in, a.read, &info);
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  io::write_volume(v, a.out, a.out_type, a.write);
  notice(g, fmt::format("{} ({}, {} {}, {}) -> {} ({})", a.in, info.format, v.grid.dims[0], v.grid.dims[1],
                        v.grid.dims[2], to_string(info.type), a.out, to_string(a.out_type.value_or(v.type))));
}

}  // namespace

void register_convert(CLI::App& app, GlobalOptions& g) {
  auto a = std::make_shared<ConvertArgs>();
  auto* cmd = app.add_subcommand("convert", "Convert a volume between NIfTI, NRRD, MetaImage, OME-Zarr and raw (to .nii, .nii.gz, .nrrd, .nhdr, .mha, .mhd, .zarr)");
  cmd->add_option("IN", a->in, "input volume")->required();
  cmd->add_option("OUT", a->out, "output volume; format from the extension")->required();
  add_read_options(cmd, a->read);
  add_write_options(cmd, a->write);
  cmd->add_option_function<std::string>(
         "--output-type",
         [a](const std::string& s) {
           io::RawOptions t;
           try {
             io::parse_raw_type(s, t);
           } catch (const Error& e) {
             throw CLI::ValidationError(std::string(e.what()).replace(0, 6, "--output-type"));
           }
           if (t.big_endian) throw CLI::ValidationError("--output-type '" + s + "': outputs are little-endian; drop 'be'");
           a->out_type = t.type;
         },
         "stored voxel type of OUT (uint8, int8, uint16, int16, uint32, int32, float32, float64); default: the "
         "input's, so that every value is kept exactly; refused when a value does not fit")
      ->type_name("TYPE");
  cmd->callback([&g, a] { run_convert(g, *a); });
}

}  // namespace hewmesh::tool
