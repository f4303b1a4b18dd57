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
#include "model/schema_key.hpp"

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace quadbench::schema {

// The values of a selecting key (term.kind, a sweep's vary.distribution) a
// sibling key applies to: bit i is the selector's choice i (for term.* keys
// ProfileTerm::Kind value i).
constexpr unsigned kind_bit(ProfileTerm::Kind k) { return 1u << static_cast<unsigned>(k); }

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
