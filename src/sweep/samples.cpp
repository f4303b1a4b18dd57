#include "sweep/samples.hpp"

#include "io/format.hpp"

#include <cmath>
#include <numbers>

namespace quadbench::sweep {

namespace {

// Numbers in --set strings: the shortest decimal that reads back to the same
// double (std::to_chars), so the loader sees exactly the drawn value.
std::string num(double v) { return format_number(v); }

// The base value scaled by `factor`, element-wise, as a TOML value.
std::string scaled(const BaseValue& b, double factor) {
  if (b.rank == 0) return num(b.numbers.at(0) * factor);
  std::string out = "[";
  const std::size_t cols = b.rank == 2 ? b.cols : b.numbers.size();
  for (std::size_t i = 0; i < b.numbers.size(); ++i) {
    if (b.rank == 2 && i % cols == 0) out += (i == 0 ? "[" : "],[");
    else if (i > 0) out += ',';
    out += num(b.numbers[i] * factor);
  }
  if (b.rank == 2) out += ']';
  return out + "]";
}

// Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive of
// its inlined string insert) on "[" + std::string&&.
std::string vec_toml(const Eigen::Vector3d& v) {
  std::string out = "[";
  out += num(v[0]);
  out += ',';
  out += num(v[1]);
  out += ',';
  out += num(v[2]);
  out += ']';
  return out;
}

}  // namespace

std::string toml_quote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::vector<std::string> entry_columns(const VaryEntry& e) {
  switch (e.distribution) {
    case Distribution::uniform_so3:
      return {e.key + ".angle_deg", e.key + ".axis.x", e.key + ".axis.y", e.key + ".axis.z"};
    case Distribution::uniform_s2:
      return {e.key + ".x", e.key + ".y", e.key + ".z"};
    default:
      return {e.is_relative() ? e.key + ".scale" : e.key};
  }
}

EntryDraw draw_entry(const VaryEntry& e, const SampleStream* stream, std::size_t grid_index) {
  EntryDraw d;
  const std::uint64_t k = e.first_draw;
  auto scalar = [&](double value) {
    d.set = e.key + "=" + (e.is_relative() ? scaled(e.base, value) : num(value));
    d.shown = {num(value)};
  };
  switch (e.distribution) {
    case Distribution::uniform:
      scalar(stream ? e.low + (e.high - e.low) * stream->uniform(k) : 0.5 * (e.low + e.high));
      break;
    case Distribution::normal:
      scalar(stream ? e.mean + e.sd * stream->normal(k) : e.mean);
      break;
    case Distribution::relative_normal:
      scalar(stream ? 1.0 + e.sd * stream->normal(k) : 1.0);
      break;
    case Distribution::grid:
      if (e.relative) {
        scalar(e.grid_numbers.at(grid_index));
      } else {
        d.set = e.key + "=" + e.grid_toml.at(grid_index);
        d.shown = {e.grid_shown.at(grid_index)};
      }
      break;
    case Distribution::uniform_so3: {
      const Eigen::Quaterniond q = stream ? stream->uniform_so3(k) : Eigen::Quaterniond::Identity();
      d.set = e.key + "={quaternion=[" + num(q.w()) + "," + num(q.x()) + "," + num(q.y()) + "," + num(q.z()) + "]}";
      // Shown as angle and axis of the rotation (angle in [0°, 180°]).
      const double s = q.w() < 0.0 ? -1.0 : 1.0;
      const Eigen::Vector3d v = s * q.vec();
      const double angle = 2.0 * std::atan2(v.norm(), s * q.w());
      const Eigen::Vector3d axis = v.norm() > 0.0 ? Eigen::Vector3d(v / v.norm()) : Eigen::Vector3d::UnitX();
      d.shown = {num(angle * 180.0 / std::numbers::pi), num(axis[0]), num(axis[1]), num(axis[2])};
      break;
    }
    case Distribution::seed: {
      // The top 31 bits of the draw: a positive integer any integer key
      // takes; 1 for the trial load.
      const std::uint64_t v = stream ? (stream->bits(k) >> 33) : 1;
      d.set = e.key + "=" + std::to_string(v);
      d.shown = {std::to_string(v)};
      break;
    }
    case Distribution::uniform_s2: {
      const Eigen::Vector3d n = stream ? stream->uniform_s2(k) : Eigen::Vector3d::UnitZ();
      d.set = e.key + "=" + vec_toml(n);
      d.shown = {num(n[0]), num(n[1]), num(n[2])};
      break;
    }
  }
  return d;
}

std::vector<std::string> varied_columns(const SweepSpec& spec) {
  std::vector<std::string> cols;
  for (const VaryEntry& e : spec.vary) {
    const auto c = entry_columns(e);
    cols.insert(cols.end(), c.begin(), c.end());
  }
  return cols;
}

std::vector<std::size_t> cell_indices(const SweepSpec& spec, std::uint64_t cell) {
  std::vector<std::size_t> idx;
  for (const VaryEntry& e : spec.vary)
    if (e.is_grid()) idx.push_back(0);
  // Row-major: the last grid entry varies fastest.
  std::size_t g = idx.size();
  for (auto it = spec.vary.rbegin(); it != spec.vary.rend(); ++it) {
    if (!it->is_grid()) continue;
    --g;
    const std::uint64_t n = it->grid_toml.size();
    idx[g] = static_cast<std::size_t>(cell % n);
    cell /= n;
  }
  return idx;
}

SampleDraw draw_sample(const SweepSpec& spec, std::uint64_t index) {
  SampleDraw s;
  s.index = index;
  s.cell = index % spec.grid_cells();
  const std::vector<std::size_t> grid = cell_indices(spec, s.cell);
  const SampleStream stream(spec.seed, index);
  std::size_t g = 0;
  for (const VaryEntry& e : spec.vary) {
    EntryDraw d = draw_entry(e, &stream, e.is_grid() ? grid[g++] : 0);
    s.set.push_back(std::move(d.set));
    s.shown.insert(s.shown.end(), d.shown.begin(), d.shown.end());
  }
  return s;
}

std::string join_set(const std::vector<std::string>& set) {
  std::string out;
  for (const auto& s : set) {
    if (!out.empty()) out += ';';
    out += s;
  }
  return out;
}

}  // namespace quadbench::sweep
