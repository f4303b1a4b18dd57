// docs/integrators.md's table of the registry is `quadbench list
// --markdown`'s output, spliced between its markers: this test fails when
// a method's facts change and the page is not regenerated (as
// Schema.MarkdownMatchesTheCommittedFile does for SCHEMA.md).
#include "methods/registry.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

namespace quadbench::test_registry_markdown {
namespace {

TEST(IntegratorRegistry, DocsTableIsTheRegistrysMarkdown) {
  const std::string path = std::string(QUADBENCH_SOURCE_DIR) + "/docs/integrators.md";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::stringstream text;
  text << in.rdbuf();
  const std::string page = text.str();
  const std::string begin = std::string(kIntegratorTableBegin) + "\n";
  const auto a = page.find(begin);
  const auto b = page.find(kIntegratorTableEnd);
  ASSERT_NE(a, std::string::npos) << "no begin marker in " << path;
  ASSERT_NE(b, std::string::npos) << "no end marker in " << path;
  const std::string table = page.substr(a + begin.size(), b - a - begin.size());
  EXPECT_EQ(table, integrators_markdown())
      << "regenerate it: quadbench list --markdown, between the markers of docs/integrators.md";
  // Every method is a row.
  for (const IntegratorInfo& info : integrator_registry())
    EXPECT_NE(table.find("| `" + info.name + "` |"), std::string::npos) << info.name;
}

}  // namespace
}  // namespace quadbench::test_registry_markdown
