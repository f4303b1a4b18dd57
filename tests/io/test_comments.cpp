// Comments in src/ state contracts and say why (issue 28 item 2).  Two
// things that rot are kept out of them, and this test reads the sources to
// keep them out:
//   (a) measurements: a profiler's name (callgrind, valgrind), an
//       instruction count, a time in ns.  Figures go stale with every
//       compiler and machine; they live in bench/FIELD_SPEEDUP.md with the
//       command that made them, and a comment points there.
//   (b) paths that do not exist: every token in a comment that looks like
//       a path (contains '/' and ends in .cpp, .hpp, .h, .md, .toml, .py,
//       .sh, .cmake or .txt, or names a folder of two or more components
//       such as src/sundials/) must exist relative to the repository root
//       or to src/.  A URL (https://...) is not a path of this tree.
// Each violation is reported with its file and line.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <unistd.h>

namespace test_comments {

namespace {

namespace fs = std::filesystem;

// The text after `//` on a line, if the `//` is not inside a string literal
// (an even number of unescaped double quotes before it).  Block comments
// /* */ in src/ only name parameters (/*with_outputs=*/true), so they are
// not read.
bool line_comment(const std::string& line, std::string& text) {
  bool in_string = false;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const char c = line[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '\'' && i + 2 < line.size() && line[i + 2] == '\'') {
      i += 2;  // a character literal such as '"'
    } else if (c == '/' && line[i + 1] == '/') {
      text = line.substr(i + 2);
      return true;
    }
  }
  return false;
}

bool looks_like_path(const std::string& token) {
  if (token.find('/') == std::string::npos || token.front() == '/' || token.find("//") != std::string::npos)
    return false;
  static const char* const kExtensions[] = {".cpp", ".hpp", ".h", ".md", ".toml", ".py", ".sh", ".cmake", ".txt"};
  for (const char* ext : kExtensions) {
    const std::string e = ext;
    if (token.size() > e.size() && token.compare(token.size() - e.size(), e.size(), e) == 0) return true;
  }
  return token.back() == '/' && std::count(token.begin(), token.end(), '/') >= 2;
}

// Every violation under root/src, "folder/file.hpp:12: what", by file and
// line.  `allowed` holds (file under src/, path) pairs that may stay stale
// for now; an allowance that no longer matches anything is itself
// reported, so the list only shrinks.
std::vector<std::string> comment_violations(const fs::path& root,
                                            const std::set<std::pair<std::string, std::string>>& allowed = {}) {
  static const std::regex kProfiler(R"(callgrind|valgrind)", std::regex::icase);
  // A standalone number (not the 2 of SSE2) within 30 characters of the
  // word, in the same sentence.
  static const std::regex kInstructions(
      R"(((^|[^A-Za-z0-9_.])\d(?:[^.;]|\.\d){0,30}\binstructions?\b)|)"
      R"((\binstructions?\b(?:[^.;]|\.\d){0,30}[^A-Za-z0-9_.]\d))",
      std::regex::icase);
  static const std::regex kNanoseconds(R"(\d\s*ns\b)");
  static const std::regex kToken(R"([A-Za-z0-9_.\-/]+)");
  const fs::path src = root / "src";
  std::vector<std::tuple<std::string, int, std::string>> found;  // file, line, what
  std::set<std::pair<std::string, std::string>> used;
  for (const auto& entry : fs::recursive_directory_iterator(src)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = entry.path().extension().string();
    if (ext != ".hpp" && ext != ".cpp" && ext != ".h") continue;
    const std::string rel = fs::relative(entry.path(), src).generic_string();
    std::ifstream in(entry.path());
    std::string line, text;
    for (int n = 1; std::getline(in, line); ++n) {
      if (!line_comment(line, text)) continue;
      const auto add = [&](const std::string& what) { found.emplace_back(rel, n, what); };
      if (std::regex_search(text, kProfiler)) add("names a profiler (a measurement)");
      if (std::regex_search(text, kInstructions))
        add("counts instructions (a measurement)");
      if (std::regex_search(text, kNanoseconds)) add("gives a time in ns (a measurement)");
      for (auto it = std::sregex_iterator(text.begin(), text.end(), kToken); it != std::sregex_iterator(); ++it) {
        std::string token = it->str();
        while (!token.empty() && std::string(".,;:").find(token.back()) != std::string::npos) token.pop_back();
        if (token.empty() || !looks_like_path(token)) continue;
        if (fs::exists(root / token) || fs::exists(src / token)) continue;
        if (allowed.count({rel, token})) {
          used.insert({rel, token});
          continue;
        }
        add(token + " does not exist (from the root or from src/)");
      }
    }
  }
  for (const auto& a : allowed)
    if (!used.count(a)) found.emplace_back(a.first, 0, a.second + " is allowed stale but no longer named; drop it");
  // By file, then line, so that the messages do not depend on the directory order.
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (const auto& [file, line, what] : found) {
    std::string m = file;
    if (line > 0) m.append(":").append(std::to_string(line));
    out.push_back(m.append(": ").append(what));
  }
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& m : v) s += "  " + m + "\n";
  return s;
}

TEST(Comments, HoldNoMeasurementsAndNameOnlyPathsThatExist) {
  const fs::path root = QUADBENCH_SOURCE_DIR;
  ASSERT_TRUE(fs::is_directory(root / "src")) << root;
  const std::set<std::pair<std::string, std::string>> allowed = {};
  const auto violations = comment_violations(root, allowed);
  EXPECT_TRUE(violations.empty()) << "src/ comments (measurements belong in bench/FIELD_SPEEDUP.md):\n"
                                  << joined(violations);
}

// The checker on a small tree: each kind of fault is found, and what is
// not a fault (a URL, a path that exists, a string literal, a number
// without a unit) is not.
TEST(Comments, CheckerFindsMeasurementsAndStalePaths) {
  const fs::path root = fs::temp_directory_path() / ("quadbench_comments_" + std::to_string(::getpid()));
  fs::remove_all(root);
  auto write = [&](const std::string& rel, const std::string& text) {
    fs::create_directories((root / rel).parent_path());
    std::ofstream(root / rel) << text;
  };
  write("docs/model.md", "# model\n");
  write("src/lie/a.hpp",
        "// Rodrigues' formula (docs/model.md §1); see lie/a.hpp and src/lie/.\n"
        "// From https://github.com/scipy/scipy/blob/main/scipy/x/coefficients.py\n"
        "const char* s = \"// callgrind 5 instructions\";\n"
        "// SSE2 instructions do the pairs.  k = 2/(1 + c), y0 → 0.\n"
        "int x;  // 6,351 → 6,342 instructions (callgrind)\n"
        "// its latency fell from ~68 to ~48 ns\n");
  write("src/sim/b.cpp",
        "// see integrators/registry.cpp and tests/test_schema.cpp, src/cvode/.\n"
        "// an allowed one: old/name.hpp\n");
  const auto v = comment_violations(root, {{"sim/b.cpp", "old/name.hpp"}, {"sim/b.cpp", "gone/x.hpp"}});
  fs::remove_all(root);
  ASSERT_EQ(v.size(), 7u) << joined(v);
  EXPECT_EQ(v[0], "lie/a.hpp:5: counts instructions (a measurement)");
  EXPECT_EQ(v[1], "lie/a.hpp:5: names a profiler (a measurement)");
  EXPECT_EQ(v[2], "lie/a.hpp:6: gives a time in ns (a measurement)");
  EXPECT_EQ(v[3], "sim/b.cpp: gone/x.hpp is allowed stale but no longer named; drop it");
  EXPECT_EQ(v[4], "sim/b.cpp:1: integrators/registry.cpp does not exist (from the root or from src/)");
  EXPECT_EQ(v[5], "sim/b.cpp:1: src/cvode/ does not exist (from the root or from src/)");
  EXPECT_EQ(v[6], "sim/b.cpp:1: tests/test_schema.cpp does not exist (from the root or from src/)");
}

}  // namespace

}  // namespace test_comments
