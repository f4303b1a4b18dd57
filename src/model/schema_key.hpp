// One row of a schema table: a key's name, type, range, unit, doc and
// where its value goes (scenario/schema.hpp holds the tables and their
// lookups).  Below control/ in the layering, so that a control law's own
// file can declare the keys only it reads (ControlLawInfo::own_keys).
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace quadbench {
struct Scenario;
struct ProfileTerm;
struct ScalarProfile;
}  // namespace quadbench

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

// Key::kinds when a key applies to every value of its selector.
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
  Eigen::Vector3d vec = Eigen::Vector3d::Zero();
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
  // A key declared in a control law's own file (ControlLawInfo::own_keys,
  // docs/extending.md): a generic controller.* key with no `store`, whose
  // checked value the loader keeps in ControllerParams::law_values under its
  // last name part, and `owned_default` when it is absent (Need::optional).
  bool law_owned = false;
  std::optional<Value> owned_default{};

  // "controller" for "controller.kx"; "" for a top-level table.
  std::string_view parent() const {
    const auto dot = name.rfind('.');
    return dot == std::string_view::npos ? std::string_view{} : name.substr(0, dot);
  }
  // "kx".
  std::string_view leaf() const {
    const auto dot = name.rfind('.');
    return dot == std::string_view::npos ? name : name.substr(dot + 1);
  }
};

}  // namespace quadbench::schema
