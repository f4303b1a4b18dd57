// Layering of src/ (issue 10 item 3, issue 28): every `#include
// "folder/file"` is an arrow from the including file's folder to `folder`.
// The arrows must run one way.  The top layers, from the top: app/ (the
// command line), then studies/ (the main job's studies, which drive
// analysis/, sweep/ and sim/); a top layer is included only by the layers
// above it, so nothing includes app/ and only app/ includes studies/.  And
// no two folders include each other, directly or through a cycle.  The check
// reads the sources themselves, so a new include that breaks the layering
// fails here with the file and line that made it.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <unistd.h>

namespace test_layering {

namespace {

namespace fs = std::filesystem;

// One include between two different folders, where it is written.
struct Arrow {
  std::string from, to;  // folders under the root
  std::string where;     // "sim/closed_loop.cpp:3"
};

std::vector<Arrow> folder_arrows(const fs::path& root) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*"([^"/]+)/[^"]+")");
  std::vector<Arrow> arrows;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = entry.path().extension().string();
    if (ext != ".hpp" && ext != ".cpp" && ext != ".h") continue;
    const fs::path rel = fs::relative(entry.path(), root);
    if (rel.begin() == rel.end() || std::next(rel.begin()) == rel.end()) continue;  // a file at the top
    const std::string from = rel.begin()->string();
    std::ifstream in(entry.path());
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      std::smatch m;
      if (std::regex_search(line, m, kInclude) && m[1] != from)
        arrows.push_back({from, m[1], rel.generic_string() + ":" + std::to_string(n)});
    }
  }
  // Sorted, so that the messages do not depend on the directory order.
  std::sort(arrows.begin(), arrows.end(), [](const Arrow& a, const Arrow& b) {
    return std::tie(a.from, a.to, a.where) < std::tie(b.from, b.to, b.where);
  });
  return arrows;
}

// src/'s top layers, from the top; every other folder lies below them all.
const std::vector<std::string> kTopLayers = {"app", "studies"};

// Every violation of the two rules, one message each (empty: layered).
std::vector<std::string> layering_violations(const fs::path& root,
                                             const std::vector<std::string>& tops = kTopLayers) {
  const std::vector<Arrow> arrows = folder_arrows(root);
  std::vector<std::string> out;
  // (a) an arrow into a top layer comes from a top layer above it.
  auto rank = [&](const std::string& folder) {
    return static_cast<std::size_t>(std::find(tops.begin(), tops.end(), folder) - tops.begin());
  };
  for (const Arrow& a : arrows)
    if (rank(a.to) < tops.size() && rank(a.from) >= rank(a.to))
      out.push_back(a.where + ": " + a.from + "/ is below " + a.to + "/ and includes " + a.to + "/");
  // (b) no cycle in the folder graph.  A depth-first search reports each
  // back edge with the path it closes, one example include per arrow.
  std::map<std::string, std::map<std::string, std::string>> graph;  // from -> to -> first include
  for (const Arrow& a : arrows) graph[a.from].emplace(a.to, a.where);
  std::map<std::string, int> state;  // 0 unvisited, 1 on the stack, 2 done
  std::vector<std::string> stack;
  std::function<void(const std::string&)> visit = [&](const std::string& f) {
    state[f] = 1;
    stack.push_back(f);
    for (const auto& [to, where] : graph[f]) {
      if (state[to] == 1) {
        std::string cycle;
        const auto start = std::find(stack.begin(), stack.end(), to);
        for (auto it = start; it != stack.end(); ++it) {
          const std::string& next = std::next(it) == stack.end() ? to : *std::next(it);
          cycle += (cycle.empty() ? "" : ", ") + *it + "/ -> " + next + "/ (" + graph[*it][next] + ")";
        }
        out.push_back("folders include each other: " + cycle);
      } else if (state[to] == 0) {
        visit(to);
      }
    }
    stack.pop_back();
    state[f] = 2;
  };
  for (const auto& [f, _] : graph)
    if (state[f] == 0) visit(f);
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& m : v) s += "  " + m + "\n";
  return s;
}

TEST(Layering, NoIncludeRunsUpTheTopLayersAndNoFoldersIncludeEachOther) {
  const fs::path src = fs::path(QUADBENCH_SOURCE_DIR) / "src";
  ASSERT_TRUE(fs::is_directory(src)) << src;
  // The check saw the tree (a layering test over nothing would pass).
  const std::vector<Arrow> arrows = folder_arrows(src);
  ASSERT_GT(arrows.size(), 50u);
  const auto violations = layering_violations(src);
  EXPECT_TRUE(violations.empty()) << "src/ is not layered:\n" << joined(violations);
}

// The checker on a small tree with both faults: it names each file and line.
TEST(Layering, CheckerFindsUpwardIncludesAndCycles) {
  const fs::path root = fs::temp_directory_path() / ("quadbench_layering_" + std::to_string(::getpid()));
  fs::remove_all(root);
  auto write = [&](const std::string& rel, const std::string& text) {
    fs::create_directories((root / rel).parent_path());
    std::ofstream(root / rel) << text;
  };
  write("app/main.cpp", "#include \"sim/a.hpp\"\n");
  write("sim/a.hpp", "#pragma once\n#include \"io/b.hpp\"\n");
  write("io/b.hpp", "#pragma once\n#include <vector>\n#include \"lie/c.hpp\"\n");
  write("lie/c.hpp", "#pragma once\n\n #include \"sim/a.hpp\"\n");
  write("model/d.hpp", "#include \"app/cli.hpp\"\n#include \"model/e.hpp\"\n");
  // app/ may include studies/, studies/ the library; the library may not
  // include studies/.
  write("app/reproduce.cpp", "#include \"studies/s.hpp\"\n");
  write("studies/s.hpp", "#pragma once\n#include \"sweep/r.hpp\"\n");
  write("sweep/r.hpp", "#pragma once\n");
  write("sweep/r.cpp", "#include \"sweep/r.hpp\"\n#include \"studies/s.hpp\"\n");
  const auto v = layering_violations(root);
  fs::remove_all(root);
  ASSERT_EQ(v.size(), 4u) << joined(v);
  EXPECT_EQ(v[0], "model/d.hpp:1: model/ is below app/ and includes app/");
  EXPECT_EQ(v[1], "sweep/r.cpp:2: sweep/ is below studies/ and includes studies/");
  EXPECT_EQ(v[2], "folders include each other: sim/ -> io/ (sim/a.hpp:2), io/ -> lie/ (io/b.hpp:3), "
                  "lie/ -> sim/ (lie/c.hpp:3)");
  EXPECT_EQ(v[3], "folders include each other: studies/ -> sweep/ (studies/s.hpp:2), sweep/ -> studies/ "
                  "(sweep/r.cpp:2)");
}

// studies/ lies below app/: a study that includes the command line is
// refused, and so is a top layer that names another as below itself.
TEST(Layering, StudiesAreBelowTheCommandLine) {
  const fs::path root = fs::temp_directory_path() / ("quadbench_layering_studies_" + std::to_string(::getpid()));
  fs::remove_all(root);
  auto write = [&](const std::string& rel, const std::string& text) {
    fs::create_directories((root / rel).parent_path());
    std::ofstream(root / rel) << text;
  };
  write("studies/s.cpp", "#include \"sim/a.hpp\"\n#include \"app/cli.hpp\"\n");
  write("sim/a.hpp", "#pragma once\n");
  const auto v = layering_violations(root);
  // The same tree with the two layers swapped is layered.
  const auto swapped = layering_violations(root, {"studies", "app"});
  fs::remove_all(root);
  ASSERT_EQ(v.size(), 1u) << joined(v);
  EXPECT_EQ(v[0], "studies/s.cpp:2: studies/ is below app/ and includes app/");
  EXPECT_TRUE(swapped.empty()) << joined(swapped);
}

}  // namespace

}  // namespace test_layering
