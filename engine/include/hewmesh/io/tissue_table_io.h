// Tissue table files (core/tissue_table.h): hewmesh's own text and JSON forms, the FreeSurfer colour
// table (FreeSurferColorLUT.txt) and the ITK-SNAP label description file, read as those tools write them.
//
// Text files are read line by line; blank lines and lines whose first character is '#' are comments, and
// each other line is one row in whichever of these forms it has:
//   ITK-SNAP    IDX R G B A VIS MSH "LABEL"   (R, G, B 0..255; A 0..1; VIS, MSH 0 or 1; the name quoted)
//   FreeSurfer  No. Label-Name R G B A        (R, G, B, A 0..255; the name one word)
//   hewmesh     NUMBER NAME [#rrggbb] [simnibs=TAG] [merge: ITEM, ITEM, ...]
//               NAME one word or "quoted"; a '#' token that is not a colour starts a comment.
// So a FreeSurfer or ITK-SNAP table can be used as it is, or a subset of it with hewmesh rows added.
// JSON: {"tissues": [{"label": 1, "name": "WM", "colour": "#f5f5f5" or [245, 245, 245], "simnibs": 1,
// "merge": [2, 41, "Left-Cerebral-White-Matter"]}, ...]} (or the array alone).
//
// What a row means: tissue NUMBER (the label in the relabelled volume and the mesh; 0 is background)
// named NAME. Without merge it takes input label NUMBER. With merge it takes the items instead: a number
// that is the No./IDX of a FreeSurfer or ITK-SNAP row takes that row over (its input label; the row is
// no tissue of its own then), any other number is an input label itself; a name must be another row's
// name and takes that row over (with its inputs). Rows with the same name are one tissue (the first row's
// NUMBER, every row's inputs): a FreeSurfer table with "2 WM ..." and "41 WM ..." merges both labels.
// A tissue without a colour takes the first colour of the rows it took over.
//
// Throws Error(Io) when the file cannot be read and Error(InvalidInput) "<file>: line N: ..." naming what
// is wrong: an unreadable row, a number outside 0..65535, a colour component outside 0..255 (or an
// ITK-SNAP opacity outside 0..1), a label defined twice, a merge item naming no row, an input label
// merged into two tissues, conflicting SimNIBS tags, or no rows at all.
#pragma once
#include <hewmesh/core/tissue_table.h>

#include <filesystem>
#include <string>
#include <string_view>

namespace hewmesh::io {

core::TissueTable read_tissue_table(const std::filesystem::path& file);

// The same from the file's text; `name` is the file name messages give.
core::TissueTable parse_tissue_table(std::string_view text, const std::string& name);

}  // namespace hewmesh::io
