// See scenario/toml_reader.hpp.
#include "scenario/toml_reader.hpp"

#include "io/format.hpp"
#include "scenario/prescan.hpp"
#include "scenario/toml_errors.hpp"

#include <algorithm>
#include <cmath>

// GCC 12 reports -Wrestrict inside libstdc++'s inlined string insert for
// `"literal" + std::string&&` (a false positive: GCC bug 105329, fixed in
// GCC 13), as in scenario/loader.cpp.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace quadbench::toml_reader {

namespace sk = schema;
using toml_errors::describe;
using toml_errors::join_list;
using toml_errors::type_name;

namespace {

// A key as shown in messages: control characters escaped, long keys cut.
std::string printable_key(std::string_view key) {
  const bool plain = key.size() <= 80 && std::all_of(key.begin(), key.end(), [](char c) {
    return static_cast<unsigned char>(c) >= 0x20 && c != 0x7f;
  });
  if (plain) return std::string(key);
  std::string q = show_text(key, 80);
  return q.substr(1, q.size() - 2);
}

}  // namespace

std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? printable_key(key) : path + "." + printable_key(key);
}

toml::table parse(std::string_view text, const std::string& file, const std::string& shown_file) {
  try {
    return toml::parse(text, std::string_view(file));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(shown_file, static_cast<int>(b.line), static_cast<int>(b.column), "",
                      "TOML syntax error: " + std::string(e.description()));
  }
}

toml::table parse_document(std::string_view text, const std::string& source_name) {
  const std::size_t start = prescan_toml(text, source_name);
  return parse(text.substr(start), source_name, source_name);
}

const std::set<std::string>& Reader::no_overrides() {
  static const std::set<std::string> none;
  return none;
}

Reader::Reader(const std::string& file, const std::set<std::string>& touched) : file_(file), touched_(touched) {}

bool Reader::from_set(const std::string& key) const { return toml_errors::set_by_override(touched_, key); }

void Reader::fail_src(const toml::source_region* src, const std::string& key, const std::string& problem) const {
  // A --set value is parsed from another source, so it has no line in
  // file_; a value from an included file (vehicle_file) is named by its own.
  if (!from_set(key) && toml_errors::from_included_file(src, file_))
    toml_errors::fail_at(*src->path, src, key, problem, false);
  toml_errors::fail_at(file_, src, key, problem, from_set(key) || toml_errors::from_other_source(src, file_));
}

void Reader::fail(const toml::node* n, const std::string& key, const std::string& problem) const {
  fail_src(n ? &n->source() : nullptr, key, problem);
}

SourcePosition Reader::position(const toml::node* n) const {
  return toml_errors::position_in(n ? &n->source() : nullptr, file_);
}

const toml::source_region* Reader::where(const Table& t) const {
  return t.path.empty() ? nullptr : &t.t->source();
}

void Reader::check_keys(const Table& t, const std::vector<std::string>& allowed, const Refusal& refusal) const {
  for (auto&& [k, v] : *t.t) {
    (void)v;
    const std::string_view name = k.str();
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    const std::string dotted = join(t.path, name);
    if (refusal) {
      const std::string why = refusal(name);
      if (!why.empty()) fail_src(&k.source(), dotted, why);
    }
    fail_src(&k.source(), dotted, toml_errors::unknown_key(name, allowed));
  }
}

const toml::node* Reader::req(const Table& t, std::string_view key, const std::string& why) const {
  const toml::node* n = t.t->get(key);
  if (!n) fail_src(where(t), join(t.path, key), "missing required key" + why);
  return n;
}

std::optional<Table> Reader::table(const Table& parent, std::string_view key, bool required,
                                   const std::string& why) const {
  const toml::node* n = parent.t->get(key);
  const std::string dotted = join(parent.path, key);
  if (!n) {
    if (required) fail_src(where(parent), dotted, "missing required table [" + dotted + "]" + why);
    return std::nullopt;
  }
  return table(*n, dotted);
}

Table Reader::table(const toml::node& n, const std::string& key) const {
  if (!n.is_table()) fail(&n, key, "expected a table, got " + type_name(n));
  return Table{n.as_table(), key};
}

double Reader::number(const toml::node& n, const std::string& key) const {
  return raw_number(n, key) + 0.0;  // -0.0 → +0.0 (a "must be > 0" check has already seen the sign)
}

double Reader::raw_number(const toml::node& n, const std::string& key) const {
  const toml_errors::Number r = toml_errors::read_number(n);
  if (!r.problem.empty()) fail(&n, key, r.problem);
  return r.value;
}

long Reader::integer(const toml::node& n, const std::string& key) const {
  if (auto i = n.as_integer()) return static_cast<long>(i->get());
  if (auto f = n.as_floating_point()) fail(&n, key, "must be an integer, got the float " + format_number(f->get()));
  fail(&n, key, "must be an integer, got " + type_name(n) + describe(n));
}

bool Reader::boolean(const toml::node& n, const std::string& key) const {
  if (auto b = n.as_boolean()) return b->get();
  fail(&n, key, "must be true or false, got " + type_name(n) + describe(n));
}

std::string Reader::string(const toml::node& n, const std::string& key) const {
  if (auto s = n.as_string()) return s->get();
  fail(&n, key, "must be a string, got " + type_name(n));
}

std::string Reader::choice(const toml::node& n, const std::string& key, const std::vector<std::string>& options) const {
  std::vector<std::string> shown;
  for (const auto& o : options) shown.push_back("\"" + o + "\"");
  const auto* s = n.as_string();
  if (!s) fail(&n, key, "must be one of " + join_list(shown) + ", got " + type_name(n));
  const std::string v = s->get();
  if (std::find(options.begin(), options.end(), v) != options.end()) return v;
  std::string problem = "must be one of " + join_list(shown) + ", got " + show_text(v);
  if (auto c = toml_errors::closest(v, options)) problem += " (did you mean \"" + *c + "\"?)";
  fail(&n, key, problem);
}

const toml::array& Reader::array(const toml::node& n, const std::string& key, const std::string& what) const {
  if (auto a = n.as_array()) return *a;
  fail(&n, key, "expected " + what + ", got " + type_name(n));
}

const toml::array& Reader::array_of(const toml::node& n, const std::string& key, std::size_t size,
                                    const std::string& what) const {
  const toml::array& a = array(n, key, what);
  if (a.size() != size)
    fail(&n, key, "expected " + what + ", got an array of " + std::to_string(a.size()) + " element" +
                      (a.size() == 1 ? "" : "s"));
  return a;
}

Vec3 Reader::vec3(const toml::node& n, const std::string& key) const {
  const toml::array& a = array_of(n, key, 3, "an array of 3 numbers");
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = number(a[static_cast<std::size_t>(i)], key + "[" + std::to_string(i) + "]");
  return v;
}

sk::Value Reader::value(const toml::node& n, const sk::Key& k, const std::string& shown, const RefLookup& ref) const {
  sk::Value v;
  switch (k.type) {
    case sk::Type::number:
      v.number = checked_number(n, k.range, shown, ref);
      break;
    case sk::Type::integer:
      v.integer = integer(n, shown);
      check_range(n, k.range, shown, static_cast<double>(v.integer), ref, std::to_string(v.integer), true);
      break;
    case sk::Type::boolean:
      v.boolean = boolean(n, shown);
      break;
    case sk::Type::string:
      v.text = string(n, shown);
      if (k.non_empty && v.text.empty()) fail(&n, shown, "must not be empty");
      break;
    case sk::Type::choice: {
      const std::vector<std::string> options =
          k.live_choices ? k.live_choices() : std::vector<std::string>(k.choices.begin(), k.choices.end());
      const std::string c = choice(n, shown, options);
      v.choice = static_cast<std::size_t>(std::find(options.begin(), options.end(), c) - options.begin());
      v.text = c;
      break;
    }
    case sk::Type::vec3: {
      const toml::array& a = array_of(n, shown, 3, "an array of 3 numbers");
      for (int i = 0; i < 3; ++i)
        v.vec[i] = checked_number(a[static_cast<std::size_t>(i)], k.range, shown + "[" + std::to_string(i) + "]", ref);
      break;
    }
    default:
      throw std::logic_error("schema: " + std::string(k.name) + " is not read generically");
  }
  return v;
}

double Reader::checked_number(const toml::node& n, const sk::Range& r, const std::string& shown,
                              const RefLookup& ref) const {
  const double v = raw_number(n, shown);
  check_range(n, r, shown, v, ref, format_number(v), false);
  return v + 0.0;
}

std::optional<sk::Value> Reader::optional_value(const Table& t, std::string_view dotted, const RefLookup& ref) const {
  const sk::Key& k = sk::key(dotted);
  const toml::node* n = opt(t, k.leaf());
  if (!n) return std::nullopt;
  return value(*n, k, join(t.path, k.leaf()), ref);
}

void Reader::check_range(const toml::node& n, const sk::Range& r, const std::string& shown, double v,
                         const RefLookup& ref, const std::string& got, bool integer) const {
  const auto fmt = [integer](double b) {
    return integer ? std::to_string(static_cast<long>(b)) : format_number(b);
  };
  // A bound: its value and how it is named in messages ("0", "t_final (5)").
  struct B {
    bool on = false;
    double at = 0.0;
    std::string text;
  };
  auto bound = [&](const sk::Bound& b) {
    B out;
    if (b.value) {
      out = {true, *b.value, fmt(*b.value)};
    } else if (!b.ref.empty() && ref) {
      if (const auto x = ref(b.ref)) out = {true, *x, std::string(b.ref) + " (" + format_number(*x) + ")"};
    }
    return out;
  };
  const B lo = bound(r.min), hi = bound(r.max);
  const bool lo_ok = !lo.on || (r.min.open ? v > lo.at : v >= lo.at);
  const bool hi_ok = !hi.on || (r.max.open ? v < hi.at : v <= hi.at);
  if (lo_ok && hi_ok) return;
  if (lo.on && hi.on && !r.separate) {
    const std::string sym = r.symbol.empty() ? shown.substr(shown.rfind('.') + 1) : std::string(r.symbol);
    fail(&n, shown,
         "must satisfy " + lo.text + (r.min.open ? " < " : " <= ") + sym + (r.max.open ? " < " : " <= ") + hi.text +
             ", got " + got);
  }
  // A bound that is another key's value is compared with the number as
  // read (-0 shown as 0), as the loader always did.
  if (!lo_ok)
    fail(&n, shown, std::string("must be ") + (r.min.open ? "> " : ">= ") + lo.text + ", got " +
                        (r.min.ref.empty() ? got : format_number(v + 0.0)));
  fail(&n, shown, std::string("must be ") + (r.max.open ? "< " : "<= ") + hi.text + std::string(r.max_note) +
                      ", got " + (r.max.ref.empty() ? got : format_number(v + 0.0)));
}

}  // namespace quadbench::toml_reader
