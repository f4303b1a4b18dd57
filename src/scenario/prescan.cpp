// The toml++ 3.3 pre-scanner (see prescan.hpp): moved unchanged out of
// loader.cpp (issue 10 item 2).
#include "scenario/prescan.hpp"

#include <algorithm>
#include <cstdio>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace quadbench {

// A short, printable rendering of user text for messages.
std::string show_text(std::string_view s, std::size_t max_len) {
  std::string out = "\"";
  std::size_t n = 0;
  for (unsigned char c : s) {
    if (n++ >= max_len) {
      out += "...";
      break;
    }
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02X", c);
      out += b;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

namespace {

constexpr int kMaxDotsPerLine = 256;     // '.' outside strings/comments, per line
constexpr int kMaxStructuralDepth = 512; // tables + arrays, each dotted-key part counts

// ============================================================== prescan ==
//
// Guards (each reproduced against toml++ 3.3.0 with ASan/UBSan, no NDEBUG):
//  * size > 1 MiB                       — bounds everything below.
//  * NUL bytes, invalid UTF-8           — clean messages with position.
//  * "EF BB" not followed by "BF" at the start: a malformed byte-order mark.
//    (EF BB BE is U+FEFE; see the next item for why it is fatal.)
//  * non-ASCII outside strings/comments — toml++'s
//    is_non_ascii_horizontal_whitespace() reaches __builtin_unreachable for
//    U+00A1..U+0499 and U+FB26..U+FEFE (UBSan: "execution reached an
//    unreachable program point"); TOML allows non-ASCII only in strings and
//    comments anyway.  Inside multi-line basic strings the same function is
//    reached after a backslash (line-ending backslash), so non-ASCII right
//    after a backslash (and optional whitespace/newlines) is refused there.
//  * a table header whose first key character is not a bare-key character or
//    quote ("[@x]", "[=", "[[[[..." = 10,000 brackets at a line start):
//    parse_key() asserts is_bare_key_character(*cp).
//  * '}' where an array element is expected ("a = [}]", "a = {b = [}"):
//    parse_value() asserts !is_value_terminator(*cp).
//  * date/time-like values ("1979-05-27T:", "1979-05-27 5<newline>"): the
//    date-time scanner asserts.  No scenario value is a date, so every bare
//    value token must be a number, inf/nan or a boolean (whitelist).
//  * more than 256 '.' on one line outside strings/comments: a dotted key of
//    ~50,000 parts overflows the stack.  And since keys inside nested arrays
//    of inline tables can pile dotted parts up across lines (tables nested
//    30,000 deep overflow the stack in toml++'s recursive table destructor),
//    the structural depth — every dotted-key part, table header part, inline
//    table and array counting one level — is capped at 512.
class Prescanner {
 public:
  Prescanner(std::string_view text, const std::string& file) : s_(text), file_(file) {}

  // Returns the offset where TOML text starts (3 when a BOM is skipped).
  std::size_t run() {
    if (s_.size() > kMaxConfigFileBytes)
      fail(0, 0, "file is larger than 1 MiB (" + std::to_string(s_.size()) +
                     " bytes; limit 1048576): refused before parsing");
    if (s_.empty()) fail(0, 0, "file is empty (a scenario needs at least [scenario], [vehicle], ...)");
    std::size_t start = 0;
    if (s_.size() >= 2 && u(0) == 0xEF && u(1) == 0xBB) {
      if (s_.size() >= 3 && u(2) == 0xBF)
        start = 3;
      else
        fail(1, 1,
             "malformed byte-order mark (file starts with EF BB but not EF BB BF); "
             "save the file as UTF-8 with or without a BOM");
    }
    check_encoding(start);
    lex(start);
    return start;
  }

 private:
  struct Level {
    char kind;         // '[' array, '{' inline table
    int base;          // structural depth of the array/table node itself
    bool in_value;     // inline table: after '=' (until ',' or '}')
    int key_parts;     // inline table: parts of the key being read
  };

  unsigned char u(std::size_t i) const { return static_cast<unsigned char>(s_[i]); }

  [[noreturn]] void fail(int line, int col, const std::string& problem) const {
    throw ConfigError(file_, line, col, "", problem);
  }

  // Line/column (1-based, column in code points) of byte offset `pos`.
  std::pair<int, int> position_of(std::size_t pos) const {
    int line = 1, col = 1;
    for (std::size_t i = 0; i < pos && i < s_.size(); ++i) {
      const unsigned char c = u(i);
      if (c == '\n') {
        ++line;
        col = 1;
      } else if ((c & 0xC0) != 0x80) {
        ++col;
      }
    }
    if (pos >= 3 && s_.size() >= 3 && u(0) == 0xEF && u(1) == 0xBB && u(2) == 0xBF && line == 1)
      col -= 1;  // the BOM is not a column
    return {line, col};
  }

  [[noreturn]] void fail_at(std::size_t pos, const std::string& problem) const {
    auto [line, col] = position_of(pos);
    fail(line, col, problem);
  }

  void check_encoding(std::size_t start) const {
    std::size_t i = start;
    const std::size_t n = s_.size();
    while (i < n) {
      const unsigned char c = u(i);
      if (c == 0) fail_at(i, "NUL byte (0x00) in the file: not a text file?");
      if (c < 0x80) {
        ++i;
        continue;
      }
      std::size_t len = 0;
      char32_t cp = 0;
      if (c >= 0xC2 && c <= 0xDF) {
        len = 2;
        cp = c & 0x1F;
      } else if (c >= 0xE0 && c <= 0xEF) {
        len = 3;
        cp = c & 0x0F;
      } else if (c >= 0xF0 && c <= 0xF4) {
        len = 4;
        cp = c & 0x07;
      } else {
        fail_at(i, "invalid UTF-8 (byte 0x" + hex2(c) + ")");
      }
      if (i + len > n) fail_at(i, "invalid UTF-8 (truncated sequence at end of file)");
      for (std::size_t k = 1; k < len; ++k) {
        const unsigned char cc = u(i + k);
        if ((cc & 0xC0) != 0x80) fail_at(i, "invalid UTF-8 (byte 0x" + hex2(cc) + " in a multi-byte sequence)");
        cp = (cp << 6) | (cc & 0x3F);
      }
      if ((len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000) || cp > 0x10FFFF ||
          (cp >= 0xD800 && cp <= 0xDFFF))
        fail_at(i, "invalid UTF-8 (overlong, surrogate or out-of-range sequence)");
      i += len;
    }
  }

  static std::string hex2(unsigned char c) {
    char b[4];
    std::snprintf(b, sizeof b, "%02X", c);
    return b;
  }

  static bool is_bare_key_char(unsigned char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  }
  static bool is_token_end(unsigned char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == ',' || c == ']' || c == '}' || c == '#';
  }

  // The only bare value tokens a scenario can contain.
  static bool is_allowed_value_token(std::string_view t) {
    if (t == "true" || t == "false") return true;
    std::size_t i = 0;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    const std::string_view body = t.substr(i);
    if (body == "inf" || body == "nan") return true;
    auto digit_run = [&](std::size_t& k) {
      const std::size_t k0 = k;
      while (k < t.size() && ((t[k] >= '0' && t[k] <= '9') || t[k] == '_')) ++k;
      return k > k0;
    };
    if (i == 0 && t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'o' || t[1] == 'b')) {
      for (std::size_t k = 2; k < t.size(); ++k) {
        const char c = t[k];
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F') || c == '_'))
          return false;
      }
      return true;
    }
    if (i >= t.size() || t[i] < '0' || t[i] > '9') return false;
    if (!digit_run(i)) return false;
    if (i < t.size() && t[i] == '.') {
      ++i;
      if (!digit_run(i)) return false;
    }
    if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
      ++i;
      if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
      if (!digit_run(i)) return false;
    }
    return i == t.size();
  }

  void count_dot(std::size_t pos) {
    if (++dots_on_line_ > kMaxDotsPerLine)
      fail_at(pos, "more than 256 '.' on one line outside strings: dotted keys this long are refused "
                   "(toml++ 3.3 overflows its stack on them)");
  }

  void check_depth(std::size_t pos, int depth) const {
    if (depth > kMaxStructuralDepth)
      fail_at(pos, "tables/arrays nested deeper than 512 levels (counting each dotted-key part): refused "
                   "(toml++ 3.3 overflows its stack on very deep documents)");
  }

  bool in_value_context() const {
    if (stack_.empty()) return top_value_;
    return stack_.back().kind == '[' || stack_.back().in_value;
  }

  // Structural depth of a value about to start in the current context.
  int value_depth() const {
    if (stack_.empty()) return top_base_ + std::max(1, top_key_parts_);
    const Level& l = stack_.back();
    if (l.kind == '[') return l.base + 1;
    return l.base + std::max(1, l.key_parts);
  }

  void newline() {
    dots_on_line_ = 0;
    if (stack_.empty()) {
      top_value_ = false;
      top_key_parts_ = 0;
      line_start_ = true;
      header_ = false;
    }
  }

  // Skips a string starting at s_[i] (a quote); returns the offset after it.
  std::size_t skip_string(std::size_t i) {
    const std::size_t n = s_.size();
    const char q = s_[i];
    const bool multi = i + 2 < n && s_[i + 1] == q && s_[i + 2] == q;
    if (!multi) {
      for (std::size_t k = i + 1; k < n; ++k) {
        const char c = s_[k];
        if (c == q) return k + 1;
        if (c == '\n') return k;  // unterminated: toml++ reports it
        if (q == '"' && c == '\\' && k + 1 < n && s_[k + 1] != '\n') ++k;
      }
      return n;
    }
    std::size_t k = i + 3;
    while (k < n) {
      const char c = s_[k];
      if (c == q) {
        std::size_t run = 0;
        while (k + run < n && s_[k + run] == q) ++run;
        k += run;
        if (run >= 3) return k;
        continue;
      }
      if (q == '"' && c == '\\') {
        std::size_t j = k + 1;
        while (j < n && (s_[j] == ' ' || s_[j] == '\t' || s_[j] == '\r' || s_[j] == '\n')) ++j;
        if (j < n && u(j) >= 0x80)
          fail_at(j, "non-ASCII character after a backslash in a multi-line string: refused "
                     "(toml++ 3.3 reaches undefined behaviour here); put it after other text");
        k = (j == k + 1) ? k + 2 : j;
        continue;
      }
      ++k;
    }
    return n;
  }

  void lex(std::size_t start) {
    const std::size_t n = s_.size();
    std::size_t i = start;
    while (i < n) {
      const unsigned char c = u(i);
      if (c == '\n') {
        newline();
        ++i;
        continue;
      }
      if (c == ' ' || c == '\t' || c == '\r') {
        ++i;
        continue;
      }
      if (c == '#') {
        while (i < n && s_[i] != '\n') ++i;
        continue;
      }
      if (c >= 0x80)
        fail_at(i, "non-ASCII character outside a string or comment (TOML allows it only inside quotes "
                   "and comments)");
      if (c == '"' || c == '\'') {
        const std::size_t begin = i;
        i = skip_string(i);
        // Newlines inside a multi-line string do not end the logical line.
        for (std::size_t k = begin; k < i; ++k)
          if (s_[k] == '\n') dots_on_line_ = 0;
        if (!in_value_context()) mark_key_started();
        line_start_ = false;
        continue;
      }

      const bool was_line_start = line_start_;
      line_start_ = false;

      // ---- table header ------------------------------------------------
      if (was_line_start && stack_.empty() && c == '[') {
        header_ = true;
        std::size_t j = i + 1;
        bool is_array = false;
        if (j < n && s_[j] == '[') {
          is_array = true;
          ++j;
        }
        while (j < n && (s_[j] == ' ' || s_[j] == '\t')) ++j;
        if (j < n && !(is_bare_key_char(u(j)) || s_[j] == '"' || s_[j] == '\'' || s_[j] == ']' ||
                       (!is_array && s_[j] == '[')))
          fail_at(j, std::string("invalid table header: expected a key name after '") + (is_array ? "[[" : "[") +
                         "', saw " + describe_byte(j));
        if (!is_array && j < n && s_[j] == '[')
          fail_at(j, "invalid table header: '[ [' (array-of-tables brackets must be contiguous)");
        header_parts_ = 1;
        header_array_ = is_array;
        i = j;
        continue;
      }
      if (header_) {
        if (c == '.') {
          count_dot(i);
          ++header_parts_;
          check_depth(i, header_parts_ + (header_array_ ? 1 : 0));
        } else if (c == ']') {
          top_base_ = header_parts_ + (header_array_ ? 1 : 0);
          check_depth(i, top_base_);
          // The rest of the line (a second ']', a comment; anything else is a
          // toml++ error) goes through the ordinary checks.
          header_ = false;
          ++i;
          continue;
        }
        ++i;
        continue;
      }

      // ---- key context ---------------------------------------------------
      if (!in_value_context()) {
        if (c == '.') {
          count_dot(i);
          bump_key_part();
        } else if (c == '=') {
          enter_value(i);
        } else if (c == '}' && !stack_.empty() && stack_.back().kind == '{') {
          stack_.pop_back();
        } else {
          mark_key_started();
        }
        ++i;
        continue;
      }

      // ---- value context -------------------------------------------------
      if (c == '[' || c == '{') {
        const int base = value_depth();
        check_depth(i, base + 1);
        stack_.push_back(Level{static_cast<char>(c), base, false, 0});
        ++i;
        continue;
      }
      if (c == ']' || c == '}') {
        if (!stack_.empty()) {
          const char open = stack_.back().kind;
          if ((c == ']') != (open == '['))
            fail_at(i, std::string("mismatched '") + static_cast<char>(c) + "' inside " +
                           (open == '[' ? "an array" : "an inline table"));
          stack_.pop_back();
        }
        ++i;
        continue;
      }
      if (c == ',') {
        if (!stack_.empty() && stack_.back().kind == '{') {
          stack_.back().in_value = false;
          stack_.back().key_parts = 0;
        }
        ++i;
        continue;
      }
      // A bare value token.
      std::size_t j = i;
      while (j < n && !is_token_end(u(j))) ++j;
      const std::string_view tok = s_.substr(i, j - i);
      if (!is_allowed_value_token(tok)) {
        std::string hint;
        if (tok.find(':') != std::string_view::npos ||
            (tok.size() >= 5 && tok[4] == '-' && tok[0] >= '0' && tok[0] <= '9'))
          hint = " (dates and times are not used in scenario files)";
        else if (tok.find('=') != std::string_view::npos)
          hint = " (a missing ',' or newline?)";
        fail_at(i, "malformed value " + show_text(tok, 40) +
                       ": expected a number, true/false or inf/nan, a \"string\", [array] or {table}" + hint);
      }
      for (std::size_t k = i; k < j; ++k)
        if (s_[k] == '.') count_dot(k);
      i = j;
    }
  }

  std::string describe_byte(std::size_t j) const {
    const unsigned char c = u(j);
    if (c == '\n' || c == '\r') return "end of line";
    if (c < 0x20 || c == 0x7f) return "control character 0x" + hex2(c);
    if (c >= 0x80) return "a non-ASCII character";
    return std::string("'") + static_cast<char>(c) + "'";
  }

  void mark_key_started() {
    if (stack_.empty()) {
      if (top_key_parts_ == 0) top_key_parts_ = 1;
    } else if (stack_.back().kind == '{' && stack_.back().key_parts == 0) {
      stack_.back().key_parts = 1;
    }
  }
  void bump_key_part() {
    mark_key_started();
    if (stack_.empty())
      ++top_key_parts_;
    else if (stack_.back().kind == '{')
      ++stack_.back().key_parts;
  }
  void enter_value(std::size_t pos) {
    check_depth(pos, value_depth());
    if (stack_.empty()) {
      top_value_ = true;
    } else if (stack_.back().kind == '{') {
      stack_.back().in_value = true;
    }
  }

  std::string_view s_;
  const std::string& file_;
  std::vector<Level> stack_;
  bool line_start_ = true;
  bool header_ = false;
  bool header_array_ = false;
  int header_parts_ = 0;
  int top_base_ = 0;
  bool top_value_ = false;
  int top_key_parts_ = 0;
  int dots_on_line_ = 0;
};

}  // namespace

std::size_t prescan_toml(std::string_view text, const std::string& source_name) {
  return Prescanner(text, source_name).run();
}

}  // namespace quadbench
