// See scenario/toml_errors.hpp.
#include "scenario/toml_errors.hpp"

#include "io/format.hpp"
#include "scenario/prescan.hpp"

#include <algorithm>
#include <cmath>

// GCC 12 reports -Wrestrict inside libstdc++'s inlined string insert for
// `"literal" + std::string&&` (a false positive: GCC bug 105329, fixed in
// GCC 13), as in scenario/loader.cpp.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace quadbench::toml_errors {

SourcePosition position_in(const toml::source_region* src, const std::string& file) {
  if (!src || src->begin.line == 0 || from_other_source(src, file)) return {};
  return {static_cast<int>(src->begin.line), static_cast<int>(src->begin.column)};
}

bool from_other_source(const toml::source_region* src, const std::string& file) {
  return src && src->path && *src->path != file;
}

bool from_included_file(const toml::source_region* src, const std::string& file) {
  return from_other_source(src, file) && *src->path != kOverrideSource;
}

bool set_by_override(const std::set<std::string>& touched, const std::string& key) {
  return std::any_of(touched.begin(), touched.end(), [&](const std::string& p) {
    if (key.size() < p.size() || key.compare(0, p.size(), p) != 0) return false;
    return key.size() == p.size() || key[p.size()] == '.' || key[p.size()] == '[';
  });
}

void fail_at(const std::string& file, const toml::source_region* src, const std::string& key,
             const std::string& problem, bool from_set) {
  if (from_set) throw ConfigError(file, 0, 0, key + " (from --set)", problem);
  const SourcePosition p = position_in(src, file);
  throw ConfigError(file, p.line, p.column, key, problem);
}

namespace {

// Optimal-string-alignment distance, case-insensitive (for "did you mean").
std::size_t edit_distance(std::string_view a, std::string_view b) {
  auto lower = [](char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; };
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

}  // namespace

std::optional<std::string> closest(std::string_view word, const std::vector<std::string>& candidates) {
  if (word.size() > 64) return std::nullopt;
  std::optional<std::string> best;
  std::size_t best_d = 0;
  for (const auto& c : candidates) {
    std::size_t d = edit_distance(word, c);
    // "euler" for "euler_deg", "angle" for "angle_deg": a prefix of length >= 3.
    const std::size_t shorter = std::min(word.size(), c.size());
    if (shorter >= 3 && std::string_view(c).substr(0, shorter) == word.substr(0, shorter)) d = std::min<std::size_t>(d, 1);
    const std::size_t limit = std::max<std::size_t>(1, std::min<std::size_t>(2, c.size() / 3));
    if (d <= limit && (!best || d < best_d)) {
      best = c;
      best_d = d;
    }
  }
  return best;
}

std::string unknown_key(std::string_view name, const std::vector<std::string>& allowed) {
  if (auto s = closest(name, allowed)) return "unknown key (did you mean \"" + *s + "\"?)";
  return "unknown key (allowed here: " + join_list(allowed) + ")";
}

std::string join_list(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) out += ", ";
    out += items[i];
  }
  return out;
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "nothing";
  }
}

std::string describe(const toml::node& n) {
  if (auto s = n.as_string()) return " " + show_text(s->get(), 40);
  if (auto b = n.as_boolean()) return b->get() ? " (true)" : " (false)";
  return "";
}

Number read_number(const toml::node& n) {
  Number r;
  if (auto i = n.as_integer())
    r.value = static_cast<double>(i->get());
  else if (auto f = n.as_floating_point())
    r.value = f->get();
  else
    r.problem = "expected a number, got " + type_name(n) + describe(n);
  // Every number in a message in io/format.hpp's shortest round-trip form.
  if (r.problem.empty() && !std::isfinite(r.value))
    r.problem = "must be a finite number, got " + format_number(r.value);
  return r;
}

}  // namespace quadbench::toml_errors
