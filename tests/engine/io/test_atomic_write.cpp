// Writes are all or nothing: a file or folder written inside an OutputSet appears only when the set is
// committed, an uncommitted set leaves the previous files and folders as they were and no temporary
// behind, a committed folder replaces the previous one whole, and the interrupt path removes temporary
// folders with their contents.
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>

#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <unistd.h>

using namespace hewmesh;
using namespace hewmesh::io;
namespace fs = std::filesystem;

namespace {

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hewmesh-atomic-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& s) {
  write_atomic(p, [&](std::ostream& out) { out << s; });
}

// A folder built at a temporary path beside `target` (named for a file, as the store writer does, since
// `target` may already be a folder): two files, one in a subfolder (as a store's level).
fs::path build_folder(const fs::path& target, const std::string& content) {
  const fs::path tmp = make_temporary(target.parent_path() / (target.filename().string() + ".store"));
  fs::create_directories(tmp / "0");
  std::ofstream(tmp / ".zgroup") << content;
  std::ofstream(tmp / "0" / "chunk") << content;
  return tmp;
}

// Every entry of `dir` whose name marks a hewmesh temporary.
int temporaries_in(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".hewmesh-tmp-") != std::string::npos) ++n;
  return n;
}

}  // namespace

TEST_CASE("files of an uncommitted set never appear and the previous ones stay", "[io][atomic]") {
  const fs::path dir = fresh_folder("set");
  write_text(dir / "a.txt", "old a");
  {
    OutputSet set;
    write_text(dir / "a.txt", "new a");
    write_text(dir / "b.txt", "new b");
    CHECK(read_text(dir / "a.txt") == "old a");
    CHECK_FALSE(fs::exists(dir / "b.txt"));
  }
  CHECK(read_text(dir / "a.txt") == "old a");
  CHECK_FALSE(fs::exists(dir / "b.txt"));
  CHECK(temporaries_in(dir) == 0);
  {
    OutputSet set;
    write_text(dir / "a.txt", "new a");
    write_text(dir / "b.txt", "new b");
    set.commit();
  }
  CHECK(read_text(dir / "a.txt") == "new a");
  CHECK(read_text(dir / "b.txt") == "new b");
  CHECK(temporaries_in(dir) == 0);
  fs::remove_all(dir);
}

TEST_CASE("a folder joins the set: replaced whole on commit, untouched without", "[io][atomic][folder]") {
  const fs::path dir = fresh_folder("folder");
  const fs::path store = dir / "labels.zarr";
  commit_folder(build_folder(store, "first"), store);  // no set open: in place at once
  REQUIRE(read_text(store / "0" / "chunk") == "first");
  {
    OutputSet set;
    commit_folder(build_folder(store, "second"), store);
    write_text(dir / "report.json", "{}");
    CHECK(read_text(store / "0" / "chunk") == "first");  // nothing moves before the commit
  }
  CHECK(read_text(store / "0" / "chunk") == "first");
  CHECK_FALSE(fs::exists(dir / "report.json"));
  CHECK(temporaries_in(dir) == 0);
  {
    OutputSet set;
    commit_folder(build_folder(store, "third"), store);
    write_text(dir / "report.json", "{}");
    set.commit();
  }
  CHECK(read_text(store / "0" / "chunk") == "third");
  CHECK(read_text(store / ".zgroup") == "third");
  CHECK(fs::exists(dir / "report.json"));
  CHECK(temporaries_in(dir) == 0);  // the old folder, moved aside, is gone too
  fs::remove_all(dir);
}

TEST_CASE("a rename that fails at commit is an Io error and leaves no temporary", "[io][atomic][folder]") {
  const fs::path dir = fresh_folder("fail");
  const fs::path store = dir / "s.zarr";
  commit_folder(build_folder(store, "kept"), store);
  bool threw = false;
  try {
    OutputSet set;
    commit_folder(build_folder(store, "lost"), store);
    // A file whose target is inside a folder that no longer exists when the set commits.
    fs::create_directories(dir / "gone");
    write_text(dir / "gone" / "r.json", "{}");
    fs::remove_all(dir / "gone");
    set.commit();
  } catch (const Error& e) {
    threw = e.kind() == ErrorKind::Io;
  }
  CHECK(threw);
  // Renames go in the order written: the folder before the failing file is in place, whole.
  CHECK(read_text(store / "0" / "chunk") == "lost");
  CHECK(temporaries_in(dir) == 0);
  fs::remove_all(dir);
}

TEST_CASE("the interrupt path removes temporary folders with their contents", "[io][atomic][folder]") {
  const fs::path dir = fresh_folder("signal");
  const fs::path tmp = build_folder(dir / "big.zarr", "x");
  fs::create_directories(tmp / "0" / "1" / "2");
  std::ofstream(tmp / "0" / "1" / "2" / "c") << "deep";
  REQUIRE(temporaries_in(dir) == 1);
  remove_pending_temporaries();
  CHECK(temporaries_in(dir) == 0);
  discard_temporary(tmp);  // unregisters; nothing left to remove
  fs::remove_all(dir);
}
