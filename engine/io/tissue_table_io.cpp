#include <hewmesh/error.h>
#include <hewmesh/io/tissue_table_io.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace hewmesh::io {

namespace {

using Colour = std::array<uint8_t, 3>;

// One row as written, before merges are resolved.
struct Row {
  int line = 0;
  uint16_t label = 0;
  std::string name;
  std::optional<Colour> colour;
  std::optional<int> simnibs;
  bool merges = false;
  std::vector<std::string> items;  // merge items as written: numbers or row names
  bool colour_table = false;       // a FreeSurfer or ITK-SNAP row (one input label described)
};

struct Token {
  std::string text;
  bool quoted = false;
  std::size_t end = 0;  // offset just past the token in its line
};

class LineParser {
 public:
  LineParser(const std::string& file, int line, std::string_view text) : file_(file), line_(line), text_(text) {}

  [[noreturn]] void bad(const std::string& what) const {
    fail(ErrorKind::InvalidInput, fmt::format("{}: line {}: {}", file_, line_, what));
  }

  Row row() {
    split();
    Row r;
    r.line = line_;
    if (itk_snap()) return itk_snap_row(r);
    if (freesurfer()) return freesurfer_row(r);
    return hewmesh_row(r);
  }

 private:
  // Tokens up to a comment; a quoted token keeps its spaces.
  void split() {
    std::size_t i = 0;
    while (i < text_.size()) {
      while (i < text_.size() && std::isspace(static_cast<unsigned char>(text_[i]))) ++i;
      if (i >= text_.size()) break;
      Token t;
      if (text_[i] == '"') {
        const std::size_t close = text_.find('"', i + 1);
        if (close == std::string_view::npos) bad("a quoted name without its closing quote");
        t.text = std::string(text_.substr(i + 1, close - i - 1));
        t.quoted = true;
        i = close + 1;
      } else {
        const std::size_t b = i;
        while (i < text_.size() && !std::isspace(static_cast<unsigned char>(text_[i]))) ++i;
        t.text = std::string(text_.substr(b, i - b));
        if (t.text[0] == '#' && !is_colour(t.text)) break;  // a comment
      }
      t.end = i;
      tokens_.push_back(std::move(t));
    }
  }

  static bool is_colour(std::string_view s) {
    return s.size() == 7 && s[0] == '#' &&
           std::all_of(s.begin() + 1, s.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
  }

  static std::optional<long long> integer(const Token& t) {
    long long v = 0;
    if (t.quoted || t.text.empty()) return std::nullopt;
    const auto [p, ec] = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
    if (ec != std::errc() || p != t.text.data() + t.text.size()) return std::nullopt;
    return v;
  }

  long long number(std::size_t i, long long lo, long long hi, const char* what) const {
    const auto v = integer(tokens_[i]);
    if (!v) bad(fmt::format("{} '{}' is not a whole number", what, tokens_[i].text));
    if (*v < lo || *v > hi) bad(fmt::format("{} {} is outside {}..{}", what, *v, lo, hi));
    return *v;
  }

  bool all_numbers(std::size_t from, std::size_t to) const {
    for (std::size_t i = from; i < to; ++i) {
      if (tokens_[i].quoted) return false;
      double v = 0;
      const auto& s = tokens_[i].text;
      const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (ec != std::errc() || p != s.data() + s.size()) return false;
    }
    return true;
  }

  bool itk_snap() const { return tokens_.size() == 8 && tokens_[7].quoted && all_numbers(0, 7); }
  bool freesurfer() const {
    return tokens_.size() == 6 && !tokens_[1].quoted && integer(tokens_[0]) && integer(tokens_[2]) &&
           integer(tokens_[3]) && integer(tokens_[4]) && integer(tokens_[5]);
  }

  Colour colour(std::size_t first) const {
    Colour c{};
    static const char* const what[] = {"red", "green", "blue"};
    for (std::size_t k = 0; k < 3; ++k) c[k] = static_cast<uint8_t>(number(first + k, 0, 255, what[k]));
    return c;
  }

  Row& itk_snap_row(Row& r) const {
    r.label = static_cast<uint16_t>(number(0, 0, 65535, "label"));
    r.colour_table = true;
    r.colour = colour(1);
    double alpha = -1;
    std::from_chars(tokens_[4].text.data(), tokens_[4].text.data() + tokens_[4].text.size(), alpha);
    if (!(alpha >= 0 && alpha <= 1)) bad(fmt::format("opacity {} is outside 0..1", tokens_[4].text));
    number(5, 0, 1, "visibility");
    number(6, 0, 1, "mesh visibility");
    r.name = tokens_[7].text;
    return r;
  }

  Row& freesurfer_row(Row& r) const {
    r.label = static_cast<uint16_t>(number(0, 0, 65535, "label"));
    r.name = tokens_[1].text;
    r.colour_table = true;
    r.colour = colour(2);
    number(5, 0, 255, "alpha");
    return r;
  }

  Row& hewmesh_row(Row& r) {
    if (!integer(tokens_[0])) bad(fmt::format("'{}': expected a label number first", tokens_[0].text));
    r.label = static_cast<uint16_t>(number(0, 0, 65535, "label"));
    if (tokens_.size() < 2 || (!tokens_[1].quoted && is_colour(tokens_[1].text)))
      bad(fmt::format("label {} has no name; expected NUMBER NAME [#rrggbb] [simnibs=TAG] [merge: ...]", r.label));
    r.name = tokens_[1].text;
    for (std::size_t i = 2; i < tokens_.size(); ++i) {
      const Token& t = tokens_[i];
      if (!t.quoted && is_colour(t.text)) {
        if (r.colour) bad("two colours");
        r.colour = Colour{hex(t.text, 1), hex(t.text, 3), hex(t.text, 5)};
      } else if (!t.quoted && t.text.rfind("simnibs=", 0) == 0) {
        Token v{t.text.substr(8), false, t.end};
        const auto tag = integer(v);
        if (!tag) bad(fmt::format("'{}': expected simnibs=TAG with a whole number", t.text));
        r.simnibs = static_cast<int>(*tag);
      } else if (!t.quoted && t.text.rfind("merge:", 0) == 0) {
        merge_items(r, t);
        return r;
      } else {
        bad(fmt::format("unexpected '{}' after the name; expected #rrggbb, simnibs=TAG or merge: ITEM, ...", t.text));
      }
    }
    return r;
  }

  static uint8_t hex(const std::string& s, std::size_t at) {
    return static_cast<uint8_t>(std::stoi(s.substr(at, 2), nullptr, 16));
  }

  // The rest of the line after "merge:", split at commas; each item trimmed and unquoted.
  void merge_items(Row& r, const Token& t) const {
    r.merges = true;
    const std::size_t start = t.end - t.text.size() + 6;
    std::string_view rest = text_.substr(start);
    for (std::size_t i = 0; i < rest.size(); ++i)  // a comment after the list
      if (rest[i] == '#' && (i == 0 || std::isspace(static_cast<unsigned char>(rest[i - 1])))) {
        rest = rest.substr(0, i);
        break;
      }
    while (!rest.empty()) {
      const std::size_t comma = std::min(rest.find(','), rest.size());
      std::string_view item = rest.substr(0, comma);
      while (!item.empty() && std::isspace(static_cast<unsigned char>(item.front()))) item.remove_prefix(1);
      while (!item.empty() && std::isspace(static_cast<unsigned char>(item.back()))) item.remove_suffix(1);
      if (item.size() >= 2 && item.front() == '"' && item.back() == '"') item = item.substr(1, item.size() - 2);
      if (item.empty()) bad("an empty item in the merge list");
      r.items.emplace_back(item);
      rest.remove_prefix(std::min(comma + 1, rest.size()));
    }
    if (r.items.empty()) bad("merge: without any label");
  }

  const std::string& file_;
  int line_;
  std::string_view text_;
  std::vector<Token> tokens_;
};

std::vector<Row> text_rows(std::string_view text, const std::string& file) {
  std::vector<Row> rows;
  int line = 0;
  for (std::size_t pos = 0; pos <= text.size();) {
    const std::size_t nl = std::min(text.find('\n', pos), text.size());
    std::string_view s = text.substr(pos, nl - pos);
    ++line;
    pos = nl + 1;
    if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
    const std::size_t first = s.find_first_not_of(" \t");
    if (first == std::string_view::npos || s[first] == '#') continue;
    rows.push_back(LineParser(file, line, s).row());
  }
  return rows;
}

// ---- JSON ------------------------------------------------------------------------------------------

Row json_row(const nlohmann::json& j, std::size_t index, const std::string& file) {
  auto bad = [&](const std::string& what) {
    fail(ErrorKind::InvalidInput, fmt::format("{}: tissues[{}]: {}", file, index, what));
  };
  if (!j.is_object()) bad("expected an object with label and name");
  Row r;
  if (!j.contains("label") || !j["label"].is_number_integer()) bad("expected a whole-number \"label\"");
  const auto label = j["label"].get<long long>();
  if (label < 0 || label > 65535) bad(fmt::format("label {} is outside 0..65535", label));
  r.label = static_cast<uint16_t>(label);
  if (!j.contains("name") || !j["name"].is_string()) bad("expected a string \"name\"");
  r.name = j["name"].get<std::string>();
  if (j.contains("colour")) {
    const auto& c = j["colour"];
    Colour rgb{};
    if (c.is_string()) {
      const std::string s = c.get<std::string>();
      if (s.size() != 7 || s[0] != '#' ||
          !std::all_of(s.begin() + 1, s.end(), [](char ch) { return std::isxdigit(static_cast<unsigned char>(ch)); }))
        bad(fmt::format("colour '{}': expected #rrggbb", s));
      for (int k = 0; k < 3; ++k) rgb[k] = static_cast<uint8_t>(std::stoi(s.substr(1 + 2 * k, 2), nullptr, 16));
    } else if (c.is_array() && c.size() == 3) {
      for (std::size_t k = 0; k < 3; ++k) {
        if (!c[k].is_number_integer() || c[k].get<long long>() < 0 || c[k].get<long long>() > 255)
          bad(fmt::format("colour {}: expected three whole numbers in 0..255", c.dump()));
        rgb[k] = static_cast<uint8_t>(c[k].get<int>());
      }
    } else {
      bad(fmt::format("colour {}: expected \"#rrggbb\" or [r, g, b]", c.dump()));
    }
    r.colour = rgb;
  }
  if (j.contains("simnibs")) {
    if (!j["simnibs"].is_number_integer()) bad("\"simnibs\": expected a whole number");
    r.simnibs = j["simnibs"].get<int>();
  }
  if (j.contains("merge")) {
    if (!j["merge"].is_array() || j["merge"].empty()) bad("\"merge\": expected a non-empty array of labels or names");
    r.merges = true;
    for (const auto& m : j["merge"]) {
      if (m.is_number_integer()) r.items.push_back(std::to_string(m.get<long long>()));
      else if (m.is_string()) r.items.push_back(m.get<std::string>());
      else bad(fmt::format("merge item {}: expected a label number or a name", m.dump()));
    }
  }
  return r;
}

std::vector<Row> json_rows(std::string_view text, const std::string& file) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(ErrorKind::InvalidInput, file + ": not valid JSON (" + e.what() + ")");
  }
  if (j.is_object() && j.contains("tissues")) j = j["tissues"];
  if (!j.is_array()) fail(ErrorKind::InvalidInput, file + ": expected {\"tissues\": [...]} or an array of tissues");
  std::vector<Row> rows;
  for (std::size_t i = 0; i < j.size(); ++i) rows.push_back(json_row(j[i], i, file));
  return rows;
}

// ---- merges ----------------------------------------------------------------------------------------

// Rows with one name form a group; a group takes input labels and other groups over.
struct Group {
  std::vector<std::size_t> rows;      // indices of its rows, the first one defining label and name
  std::vector<uint16_t> inputs;       // input labels of its own
  std::vector<std::size_t> takes;     // groups it takes over (merge items)
  int taken_by = -1;                  // the group that takes this one over
  std::optional<Colour> colour;
  std::optional<int> simnibs;
};

class Resolver {
 public:
  Resolver(std::vector<Row> rows, const std::string& file) : rows_(std::move(rows)), file_(file) {}

  core::TissueTable table() {
    if (rows_.empty()) fail(ErrorKind::InvalidInput, file_ + ": no tissues; expected rows of NUMBER NAME");
    group_by_name();
    for (std::size_t g = 0; g < groups_.size(); ++g) resolve_items(g);
    core::TissueTable t;
    t.source = file_;
    for (std::size_t g = 0; g < groups_.size(); ++g)
      if (groups_[g].taken_by < 0) t.tissues.push_back(tissue(g));
    core::finish_tissue_table(t);
    return t;
  }

 private:
  [[noreturn]] void bad(const Row& r, const std::string& what) const {
    if (r.line > 0) fail(ErrorKind::InvalidInput, fmt::format("{}: line {}: {}", file_, r.line, what));
    fail(ErrorKind::InvalidInput, fmt::format("{}: tissue '{}': {}", file_, r.name, what));
  }
  const std::string& name(std::size_t g) const { return rows_[groups_[g].rows[0]].name; }
  std::string at(const Row& r) const { return r.line > 0 ? fmt::format("line {}", r.line) : "'" + r.name + "'"; }

  void group_by_name() {
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const Row& r = rows_[i];
      if (auto [it, fresh] = by_label_.emplace(r.label, i); !fresh)
        bad(r, fmt::format("label {} is defined twice (also at {})", r.label, at(rows_[it->second])));
      auto [it, fresh] = by_name_.emplace(r.name, groups_.size());
      if (fresh) groups_.emplace_back();
      Group& g = groups_[it->second];
      g.rows.push_back(i);
      if (!r.merges) g.inputs.push_back(r.label);
      if (!g.colour) g.colour = r.colour;
      if (r.simnibs && g.simnibs && *r.simnibs != *g.simnibs)
        bad(r, fmt::format("SimNIBS tag {} differs from {} given to '{}' before", *r.simnibs, *g.simnibs, r.name));
      if (r.simnibs) g.simnibs = r.simnibs;
    }
  }

  // Only rows of a colour table are taken over by their number (their number is an input label).
  bool colour_table(const Group& g) const {
    return std::all_of(g.rows.begin(), g.rows.end(), [&](std::size_t i) { return rows_[i].colour_table; });
  }

  void resolve_items(std::size_t g) {
    for (std::size_t ri : groups_[g].rows)
      for (const std::string& item : rows_[ri].items) {
        const Row& r = rows_[ri];
        long long n = 0;
        const auto [p, ec] = std::from_chars(item.data(), item.data() + item.size(), n);
        const bool numeric = ec == std::errc() && p == item.data() + item.size();
        std::optional<std::size_t> other;
        if (numeric) {
          if (n < 0 || n > 65535) bad(r, fmt::format("merge: label {} is outside 0..65535", n));
          if (auto it = by_label_.find(static_cast<uint16_t>(n)); it != by_label_.end()) {
            const std::size_t og = by_name_.at(rows_[it->second].name);
            if (og != g && colour_table(groups_[og])) other = og;
          }
          if (!other) groups_[g].inputs.push_back(static_cast<uint16_t>(n));
        } else {
          const auto it = by_name_.find(item);
          if (it == by_name_.end()) bad(r, fmt::format("merge: '{}' names no row of this table", item));
          if (it->second == g) bad(r, fmt::format("merge: '{}' names the tissue itself", item));
          other = it->second;
        }
        if (other) take(g, *other, r);
      }
  }

  void take(std::size_t g, std::size_t other, const Row& r) {
    Group& o = groups_[other];
    if (o.taken_by >= 0 && static_cast<std::size_t>(o.taken_by) != g)
      bad(r, fmt::format("'{}' is merged into both '{}' and '{}'", name(other), name(static_cast<std::size_t>(o.taken_by)),
                         name(g)));
    o.taken_by = static_cast<int>(g);
    groups_[g].takes.push_back(other);
  }

  // The inputs of g and of every group it takes over, transitively (a cycle is refused).
  void collect(std::size_t g, std::vector<uint16_t>& out, std::optional<Colour>& colour, std::vector<char>& visiting) {
    if (visiting[g]) bad(rows_[groups_[g].rows[0]], "merges that lead back to this tissue");
    visiting[g] = 1;
    const Group& x = groups_[g];
    out.insert(out.end(), x.inputs.begin(), x.inputs.end());
    if (!colour) colour = x.colour;
    for (std::size_t o : x.takes) collect(o, out, colour, visiting);
    visiting[g] = 0;
  }

  core::Tissue tissue(std::size_t g) {
    const Row& first = rows_[groups_[g].rows[0]];
    core::Tissue t;
    t.label = first.label;
    t.name = first.name;
    t.line = first.line;
    t.simnibs = groups_[g].simnibs;
    std::vector<char> visiting(groups_.size(), 0);
    collect(g, t.sources, t.colour, visiting);
    return t;
  }

  std::vector<Row> rows_;
  std::string file_;
  std::vector<Group> groups_;
  std::map<uint16_t, std::size_t> by_label_;     // label -> row
  std::map<std::string, std::size_t> by_name_;   // name -> group
};

}  // namespace

core::TissueTable parse_tissue_table(std::string_view text, const std::string& name) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  const bool json = first != std::string_view::npos && (text[first] == '{' || text[first] == '[');
  return Resolver(json ? json_rows(text, name) : text_rows(text, name), name).table();
}

core::TissueTable read_tissue_table(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(ErrorKind::Io, file.string() + ": cannot open the tissue table for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_tissue_table(ss.str(), file.string());
}

}  // namespace hewmesh::io
