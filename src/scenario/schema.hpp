// The scenario schema as data: one entry per key (issue 10 item 2).
//
// Every scenario key is spelled here once, with its type, range, the
// controller types it applies to, unit, default and a one-line doc, and —
// for the keys whose value is a scalar, a string, a choice or a vec3 — where
// it is stored in Scenario (a chain of pointers to members).  The loader
// (scenario/loader.cpp) takes its allowed-key lists, "did you mean" hints,
// type and range checks from this table, as do the experiment reader
// (scenario/experiment.cpp: the benchmark.*, expect.* and report.* rows)
// and, from sweep_keys(), the sweep reader; `quadbench schema --markdown`
// writes scenarios/SCHEMA.md from them and the prose of
// scenarios/SCHEMA.in.md (tests/scenario/test_schema.cpp fails when the
// file differs).  Keys whose value is more than a scalar
// (inertia, profiles, windows, the initial attitude) keep bespoke parsing in
// the loader; their names, docs and allowed-list entries still come here.
#pragma once

#include "control/law.hpp"
#include "model/scenario.hpp"

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace quadbench::schema {

enum class Type {
  number,    // a TOML float or integer, finite
  integer,   // a TOML integer only
  boolean,   // true / false
  string,    // a TOML string
  choice,    // a string from `choices`
  vec3,      // 3 numbers; `range` applies to each element
  inertia,   // 3 numbers (the diagonal) or a 3x3 array of arrays   (bespoke)
  profile,   // a number or { offset, terms }                        (bespoke)
  terms,     // an array of term tables                              (bespoke)
  window,    // { start, end }                                       (bespoke)
  attitude,  // exactly one of the initial-attitude forms             (bespoke)
  array,     // a fixed-shape array of numbers (quaternion, matrix)  (bespoke)
  table,     // a sub-table whose keys are entries of their own
  tables,    // an array of tables ([[name]] or [ {...}, ... ]) whose keys are entries of their own
};

// Whether the loader reads and stores a key of this type itself.
constexpr bool is_generic(Type t) {
  return t == Type::number || t == Type::integer || t == Type::boolean || t == Type::string || t == Type::choice ||
         t == Type::vec3;
}

// The values of a selecting key (term.kind, a sweep's vary.distribution) a
// sibling key applies to: bit i is the selector's choice i (for term.* keys
// ProfileTerm::Kind value i).
constexpr unsigned kind_bit(ProfileTerm::Kind k) { return 1u << static_cast<unsigned>(k); }
inline constexpr unsigned kAllKinds = ~0u;

enum class Need {
  required,     // must be present wherever the key applies
  optional,     // may be absent (then: the default, or "not set")
  conditional,  // required or refused depending on other keys (`when`); the loader decides
};

// A bound on a number: a constant, or the value of a sibling key (`ref`,
// checked only when that key is present or has a default).
struct Bound {
  std::optional<double> value;
  bool open = false;       // > / < rather than >= / <=
  std::string_view ref{};  // a sibling key's last name part, e.g. "t_final"
  bool present() const { return value.has_value() || !ref.empty(); }
};

struct Range {
  Bound min{};
  Bound max{};
  // Check (and report) one side at a time: "must be > 0", then "must be <=
  // t_final (5)", rather than "must satisfy 0 < dt <= t_final".
  bool separate = false;
  // The name in a two-sided message "must satisfy 0 < delta < 1" (default:
  // the key's last name part).
  std::string_view symbol{};
  // Appended to the upper side's message of a separate range.
  std::string_view max_note{};
};

// A checked value on its way into Scenario (the member of its type is used).
struct Value {
  double number = 0.0;
  long integer = 0;
  bool boolean = false;
  std::string text;
  std::size_t choice = 0;  // index into Key::choices = the enum's value
  Vec3 vec = Vec3::Zero();
};

// Stores a checked value in (and reads the default from) a `Root`.
template <class Root>
struct Access {
  void (*set)(Root&, const Value&) = nullptr;
  bool (*get)(const Root&, Value&) = nullptr;  // false: no value (an unset optional)
  explicit operator bool() const { return set != nullptr; }
};

struct Key {
  std::string_view name;  // dotted from the document root; "profile.*", "term.*" for the profile shapes
  Type type = Type::number;
  Need need = Need::optional;
  std::string_view when{};  // Need::conditional: when it is required / refused (for SCHEMA.md)
  std::vector<std::string_view> choices{};
  Range range{};
  // A key of some laws only: it applies to the laws that list it
  // (ControlLawInfo::keys: a controller.* key by its last name part,
  // reference.position.heading by its whole name).
  bool law_specific = false;
  unsigned kinds = kAllKinds;              // term.* and vary.* keys: the selector values it applies to
  std::string_view unit{};
  std::string_view doc{};
  bool non_empty = false;  // strings: "" refused
  bool selects = false;    // the key whose value decides which siblings apply (controller.type, term.kind)
  // Choices known only when a file is read (controller.type: the registry's
  // laws, which code outside src/ may add to); `choices` then holds the
  // built-in ones, for SCHEMA.md.
  std::vector<std::string> (*live_choices)() = nullptr;
  std::string_view default_text{};  // SCHEMA.md's default when it is not the stored default's value
  std::string_view shown_type{};    // SCHEMA.md's type when the Type says too little ("array of floats")
  Access<Scenario> store{};
  Access<ProfileTerm> term{};                   // term.* keys
  ScalarProfile& (*profile)(Scenario&) = nullptr;  // profile-typed keys: where the signal goes

  std::string_view parent() const;  // "controller" for "controller.kx"; "" for a top-level table
  std::string_view leaf() const;    // "kx"
};

// The whole schema, in the order of SCHEMA.md and of every "allowed here" list.
std::span<const Key> keys();

// The entry named `dotted`; throws std::logic_error when there is none (a
// loader/schema mismatch, a bug, never bad input).
const Key& key(std::string_view dotted);

// Whether key `k` exists under `law` (Key::law_specific).
bool applies_to(const Key& k, const ControlLawInfo& law);

// The names (last parts) of the direct children of table `parent`, in schema
// order; with `law`/`kinds`, only those that apply.
std::vector<std::string> children(std::string_view parent, const ControlLawInfo* law = nullptr,
                                  unsigned kinds = kAllKinds);

// The keys of a sweep file (docs/model.md §14), a table of their own: the
// sweep reader (sweep/sweep_file.cpp) takes its allowed-key lists and
// ranges from it as the loader does from keys().
std::span<const Key> sweep_keys();
const Key& sweep_key(std::string_view dotted);
std::vector<std::string> sweep_children(std::string_view parent, unsigned kinds = kAllKinds);

// A dotted path as the schema names it: array indices dropped
// ("expect.check[2].unit" → "expect.check.unit").
std::string schema_path(std::string_view dotted);

// scenarios/SCHEMA.md, generated from the table and the prose around it.
std::string markdown();

// ------------------------------------------------------------ storing --

namespace detail {
template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};

template <class Leaf>
void assign(Leaf& x, const Value& v) {
  if constexpr (is_optional<Leaf>::value) {
    typename Leaf::value_type y{};
    assign(y, v);
    x = y;
  } else if constexpr (std::is_same_v<Leaf, double>) {
    x = v.number;
  } else if constexpr (std::is_same_v<Leaf, bool>) {
    x = v.boolean;
  } else if constexpr (std::is_same_v<Leaf, std::string>) {
    x = v.text;
  } else if constexpr (std::is_enum_v<Leaf>) {
    x = static_cast<Leaf>(v.choice);  // choices are listed in the enum's order
  } else if constexpr (std::is_same_v<Leaf, Vec3>) {
    x = v.vec;
  } else {
    static_assert(std::is_integral_v<Leaf>);
    x = static_cast<Leaf>(v.integer);
  }
}

template <class Leaf>
bool fetch(const Leaf& x, Value& v) {
  if constexpr (is_optional<Leaf>::value) {
    return x.has_value() && fetch(*x, v);
  } else if constexpr (std::is_same_v<Leaf, double>) {
    v.number = x;
  } else if constexpr (std::is_same_v<Leaf, bool>) {
    v.boolean = x;
  } else if constexpr (std::is_same_v<Leaf, std::string>) {
    v.text = x;
  } else if constexpr (std::is_enum_v<Leaf>) {
    v.choice = static_cast<std::size_t>(x);
  } else if constexpr (std::is_same_v<Leaf, Vec3>) {
    v.vec = x;
  } else {
    v.integer = static_cast<long>(x);
  }
  return true;
}

// obj.*M.*Ms..., creating an absent optional on the way (a table that is
// being filled, e.g. [sensor]).
template <auto M, auto... Ms, class Obj>
auto& resolve(Obj& obj) {
  auto& child = obj.*M;
  if constexpr (sizeof...(Ms) == 0) {
    return child;
  } else if constexpr (is_optional<std::remove_cvref_t<decltype(child)>>::value) {
    if (!child) child.emplace();
    return resolve<Ms...>(*child);
  } else {
    return resolve<Ms...>(child);
  }
}

template <auto M, auto... Ms, class Obj>
bool fetch_path(const Obj& obj, Value& v) {
  const auto& child = obj.*M;
  if constexpr (sizeof...(Ms) == 0) {
    return fetch(child, v);
  } else if constexpr (is_optional<std::remove_cvref_t<decltype(child)>>::value) {
    return child.has_value() && fetch_path<Ms...>(*child, v);
  } else {
    return fetch_path<Ms...>(child, v);
  }
}
}  // namespace detail

// The member reached by a chain of pointers to members from `Root`, e.g.
// member<Scenario, &Scenario::vehicle, &Vehicle::mass>().
template <class Root, auto... Ms>
Access<Root> member() {
  return {[](Root& r, const Value& v) { detail::assign(detail::resolve<Ms...>(r), v); },
          [](const Root& r, Value& v) { return detail::fetch_path<Ms...>(r, v); }};
}

}  // namespace quadbench::schema
