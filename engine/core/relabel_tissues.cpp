#include <hewmesh/core/relabel_tissues.h>
#include <hewmesh/error.h>

#include <fmt/format.h>

#include <array>
#include <memory>

namespace hewmesh::core {

UnlistedLabels parse_unlisted_labels(std::string_view s) {
  if (s == "error") return UnlistedLabels::Error;
  if (s == "background") return UnlistedLabels::Background;
  fail(ErrorKind::InvalidInput, "--unlisted " + std::string(s) + ": expected error or background");
}

const char* to_string(UnlistedLabels u) noexcept { return u == UnlistedLabels::Error ? "error" : "background"; }

namespace {

constexpr int32_t kUnlisted = -1;

// Input label -> tissue label (kUnlisted where the table has no source).
std::unique_ptr<std::array<int32_t, 65536>> lookup(const TissueTable& table) {
  auto map = std::make_unique<std::array<int32_t, 65536>>();
  map->fill(kUnlisted);
  (*map)[0] = 0;
  for (const Tissue& t : table.tissues)
    for (uint16_t s : t.sources) (*map)[s] = t.label;
  return map;
}

[[noreturn]] void refuse_unlisted(const std::string& what, const TissueTable& table, const std::vector<uint16_t>& labels,
                                  const std::vector<int64_t>& voxels) {
  std::string list;
  const std::size_t shown = std::min<std::size_t>(labels.size(), 8);
  for (std::size_t i = 0; i < shown; ++i)
    list += fmt::format("{}{} ({} voxels)", i ? ", " : "", labels[i], voxels[labels[i]]);
  if (labels.size() > shown) list += fmt::format(" and {} more", labels.size() - shown);
  fail(ErrorKind::InvalidInput,
       fmt::format("{}: label{} {} {} not in the tissue table {}; add {} to the table or pass --unlisted background", what,
                   labels.size() > 1 ? "s" : "", list, labels.size() > 1 ? "are" : "is",
                   table.source.empty() ? std::string("given") : table.source, labels.size() > 1 ? "them" : "it"));
}

}  // namespace

LabelVolume relabel_tissues(const LabelVolume& labels, const TissueTable& table, UnlistedLabels unlisted,
                            const std::string& what, RelabelReport* report) {
  const auto map = lookup(table);
  std::vector<int64_t> missing(65536, 0);
  LabelVolume out(labels.grid);
  for (std::size_t i = 0; i < labels.data.size(); ++i) {
    const int32_t m = (*map)[labels.data[i]];
    if (m == kUnlisted) ++missing[labels.data[i]];
    out.data[i] = static_cast<uint16_t>(m == kUnlisted ? 0 : m);
  }
  RelabelReport r;
  for (std::size_t l = 0; l < missing.size(); ++l)
    if (missing[l] > 0) {
      r.unlisted.push_back(static_cast<uint16_t>(l));
      r.unlisted_voxels += missing[l];
    }
  if (!r.unlisted.empty() && unlisted == UnlistedLabels::Error) refuse_unlisted(what, table, r.unlisted, missing);
  if (report) *report = std::move(r);
  return out;
}

}  // namespace hewmesh::core
