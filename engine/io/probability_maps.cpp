#include <hewmesh/error.h>
#include <hewmesh/io/probability_maps.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace hewmesh::io {

ProbabilitySpec parse_probability_spec(std::string_view s) {
  ProbabilitySpec spec;
  if (s.empty()) fail(ErrorKind::InvalidInput, "--prob: expected NAME=FILE,NAME=FILE,... or one 4D FILE");
  std::vector<std::string_view> items;
  for (std::size_t pos = 0; pos <= s.size();) {
    const std::size_t comma = std::min(s.find(',', pos), s.size());
    items.push_back(s.substr(pos, comma - pos));
    pos = comma + 1;
  }
  if (items.size() == 1 && items[0].find('=') == std::string_view::npos) {
    spec.single = std::string(items[0]);
    return spec;
  }
  std::set<std::string> seen;
  for (std::string_view item : items) {
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos || eq == 0 || eq + 1 == item.size())
      fail(ErrorKind::InvalidInput, fmt::format("--prob: '{}': expected NAME=FILE (several maps) or one 4D FILE", item));
    std::string name(item.substr(0, eq));
    if (!seen.insert(name).second) fail(ErrorKind::InvalidInput, fmt::format("--prob: '{}' is given twice", name));
    spec.named.emplace_back(std::move(name), std::string(item.substr(eq + 1)));
  }
  return spec;
}

namespace {

std::vector<ProbabilityMap> named_maps(const ProbabilitySpec& spec, core::TissueTable& table) {
  std::vector<ProbabilityMap> maps;
  const bool make_table = table.empty();
  if (make_table) table.source = "--prob";
  for (std::size_t i = 0; i < spec.named.size(); ++i) {
    const auto& [name, file] = spec.named[i];
    uint16_t label = static_cast<uint16_t>(i + 1);
    if (make_table) {
      core::Tissue t;
      t.label = label;
      t.name = name;
      t.sources = {label};
      table.tissues.push_back(std::move(t));
    } else {
      const core::Tissue* t = table.find_name(name);
      if (!t) fail(ErrorKind::InvalidInput, fmt::format("--prob {}={}: the tissue table {} has no tissue named '{}'", name,
                                                        file.string(), table.source, name));
      label = t->label;
    }
    maps.push_back({file, std::nullopt, label});
  }
  if (make_table) core::finish_tissue_table(table);
  return maps;
}

}  // namespace

std::vector<ProbabilityMap> resolve_probability_maps(const ProbabilitySpec& spec, core::TissueTable& table,
                                                     const ReadOptions& opts) {
  if (!spec.named.empty()) return named_maps(spec, table);
  if (table.empty())
    fail(ErrorKind::InvalidInput, fmt::format("--prob {}: one 4D file needs --tissues FILE naming its volumes in order",
                                              spec.single.string()));
  ReadOptions first = opts;
  first.volume_index = 0;
  VolumeFileInfo info;
  read_volume(spec.single, first, &info);
  if (info.volumes != static_cast<int64_t>(table.tissues.size()))
    fail(ErrorKind::InvalidInput,
         fmt::format("--prob {}: the file has {} volume{} but the tissue table {} has {} tissues; expected one volume per "
                     "tissue, in ascending label order",
                     spec.single.string(), info.volumes, info.volumes == 1 ? "" : "s", table.source, table.tissues.size()));
  std::vector<ProbabilityMap> maps;
  for (std::size_t k = 0; k < table.tissues.size(); ++k)
    maps.push_back({spec.single, static_cast<int>(k), table.tissues[k].label});
  return maps;
}

namespace {

std::string map_name(const ProbabilityMap& m) {
  return m.volume ? fmt::format("{} (volume {})", m.file.string(), *m.volume) : m.file.string();
}

Volume read_map(const ProbabilityMap& m, const ReadOptions& opts) {
  ReadOptions o = opts;
  o.volume_index = m.volume;
  Volume v = read_volume(m.file, o);
  constexpr double kRounding = 1e-3;
  const auto [lo, hi] = std::minmax_element(v.data.begin(), v.data.end());
  if (!v.data.empty() && (*lo < -kRounding || *hi > 1 + kRounding))
    fail(ErrorKind::InvalidInput, fmt::format("{}: values {:g}..{:g}; expected probabilities in 0..1 (scale the map, e.g. "
                                              "by its NIfTI scl_slope)",
                                              map_name(m), *lo, *hi));
  return v;
}

}  // namespace

LabelVolume labels_from_probability_maps(const std::vector<ProbabilityMap>& maps, double threshold, const ReadOptions& opts,
                                         ProbabilityLabelsReport* report) {
  if (maps.empty()) fail(ErrorKind::InvalidInput, "no probability maps given");
  if (!(threshold >= 0 && threshold <= 1))
    fail(ErrorKind::InvalidInput, fmt::format("--prob-threshold {}: expected a probability in 0..1", threshold));
  LabelVolume labels;
  std::vector<float> best;
  std::vector<int32_t> which;  // index of the most probable map so far
  for (std::size_t k = 0; k < maps.size(); ++k) {
    const Volume v = read_map(maps[k], opts);
    if (k == 0) {
      labels = LabelVolume(v.grid);
      best.assign(v.data.size(), -1.0f);
      which.assign(v.data.size(), 0);
    } else if (!v.grid.same_geometry(labels.grid)) {
      fail(ErrorKind::InvalidInput, fmt::format("{}: its grid ({}x{}x{}) differs from {}'s; expected maps on one grid",
                                                map_name(maps[k]), v.grid.dims[0], v.grid.dims[1], v.grid.dims[2],
                                                map_name(maps[0])));
    }
    for (std::size_t i = 0; i < v.data.size(); ++i)
      if (v.data[i] > best[i]) best[i] = v.data[i], which[i] = static_cast<int32_t>(k);
  }
  ProbabilityLabelsReport r;
  r.voxels.assign(maps.size(), 0);
  for (std::size_t i = 0; i < best.size(); ++i) {
    if (best[i] < threshold) {
      labels.data[i] = 0;
      ++r.background;
    } else {
      labels.data[i] = maps[static_cast<std::size_t>(which[i])].label;
      ++r.voxels[static_cast<std::size_t>(which[i])];
    }
  }
  if (report) *report = std::move(r);
  return labels;
}

}  // namespace hewmesh::io
