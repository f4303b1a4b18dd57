// Sample generation (docs/model.md §14): grid entries form a product, random entries
// are drawn per sample from the counter-based stream of (seed, index, draw).
// A sample is nothing but `--set` strings applied to the base scenario by
// the loader, exactly as `quadbench run BASE --set …` applies them, so a row
// of sweep.csv is reproduced by one `quadbench run`.
#pragma once

#include "random/counter.hpp"
#include "sweep/sweep_file.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace quadbench::sweep {

// What one entry contributes to one sample.
struct EntryDraw {
  std::string set;                 // "dotted.key=<TOML value>"
  std::vector<std::string> shown;  // its sweep.csv columns (entry_columns order)
};

// The sweep.csv columns of one entry, named by its dotted key: `key` for a
// scalar, `key.scale` for a relative factor, `key.x|y|z` for a direction,
// `key.angle_deg` and `key.axis.x|y|z` for a uniform attitude.
std::vector<std::string> entry_columns(const VaryEntry& e);

// The entry's value for a sample.  `stream` null gives the neutral value the
// loader uses for its trial load (the midpoint, the mean, the base value,
// the identity, +e3); `grid_index` picks a grid value.
EntryDraw draw_entry(const VaryEntry& e, const SampleStream* stream, std::size_t grid_index);

struct SampleDraw {
  std::uint64_t index = 0;
  std::uint64_t cell = 0;           // grid cell (row-major over grid entries, the first slowest)
  std::vector<std::string> set;     // the sample's --set strings (after the fixed ones)
  std::vector<std::string> shown;   // varied columns, in varied_columns order
};

// Every varied column, in [[vary]] order.
std::vector<std::string> varied_columns(const SweepSpec& spec);

// Sample `index` of the sweep: grid cell index mod grid_cells(), so every
// cell is visited in turn; random draws from (seed, index, draw).
SampleDraw draw_sample(const SweepSpec& spec, std::uint64_t index);

// The grid value indices of a cell, one per grid entry in [[vary]] order.
std::vector<std::size_t> cell_indices(const SweepSpec& spec, std::uint64_t cell);

// "a;b;c": the set column of sweep.csv.
std::string join_set(const std::vector<std::string>& set);

// A TOML basic string literal for `s`.
std::string toml_quote(const std::string& s);

}  // namespace quadbench::sweep
