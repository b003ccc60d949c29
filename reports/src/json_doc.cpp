#include "json_doc.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>

#include "cmkf/format/input_error.hpp"

namespace cmkf::reports::detail {

namespace {

std::string pointer_escape(std::string_view key) {
  std::string s;
  for (const char c : key) {
    if (c == '~')
      s += "~0";
    else if (c == '/')
      s += "~1";
    else
      s += c;
  }
  return s;
}

// Records the line of every value of an already validated JSON text. Escapes inside keys are
// kept raw except \" and \\; a key with \u escapes then simply falls back to its parent's line.
class LineIndexer {
 public:
  LineIndexer(std::string_view text, std::map<std::string, long>& out) : s_(text), out_(out) {}
  void run() { value("", 0); }

 private:
  static constexpr int kMaxDepth = 256;  // deeper documents are indexed down to this depth only

  bool done() const { return i_ >= s_.size(); }
  char peek() const { return done() ? '\0' : s_[i_]; }
  void ws() {
    while (!done() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) {
      if (s_[i_] == '\n') ++line_;
      ++i_;
    }
  }
  std::string string_token() {
    std::string out;
    ++i_;  // opening quote
    while (!done() && s_[i_] != '"') {
      if (s_[i_] == '\\' && i_ + 1 < s_.size()) {
        const char e = s_[i_ + 1];
        if (e == '"' || e == '\\' || e == '/') {
          out += e;
        } else {
          out += '\\';
          out += e;
        }
        i_ += 2;
        continue;
      }
      out += s_[i_++];
    }
    ++i_;  // closing quote
    return out;
  }
  void value(const std::string& ptr, int depth) {
    ws();
    if (done()) return;
    out_.emplace(ptr, line_);
    const char c = peek();
    if (c == '{' || c == '[') {
      const bool object = c == '{';
      const char close = object ? '}' : ']';
      ++i_;
      ws();
      if (peek() == close) {
        ++i_;
        return;
      }
      for (std::size_t index = 0; !done(); ++index) {
        ws();
        std::string child = ptr + "/";
        if (object) {
          child += pointer_escape(string_token());
          ws();
          ++i_;  // ':'
        } else {
          child += std::to_string(index);
        }
        value(depth < kMaxDepth ? child : ptr, depth + 1);
        ws();
        if (peek() == ',') {
          ++i_;
          continue;
        }
        ++i_;  // close
        return;
      }
      return;
    }
    if (c == '"') {
      (void)string_token();
      return;
    }
    while (!done()) {
      const char d = s_[i_];
      if (d == ',' || d == ']' || d == '}' || d == ' ' || d == '\t' || d == '\n' || d == '\r')
        break;
      ++i_;
    }
  }

  std::string_view s_;
  std::map<std::string, long>& out_;
  std::size_t i_ = 0;
  long line_ = 1;
};

std::string type_name(const nlohmann::json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

}  // namespace

std::string shortest(double v) {
  if (std::isnan(v)) return "NaN";
  return fmt::format("{}", v);
}

std::shared_ptr<const JsonDoc> parse_json(const std::string& text, const std::string& file) {
  auto doc = std::make_shared<JsonDoc>();
  doc->file = file;
  try {
    doc->root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based position of the offending byte.
    long line = 1;
    const std::size_t end = std::min(text.size(), e.byte == 0 ? 0 : e.byte - 1);
    for (std::size_t i = 0; i < end; ++i)
      if (text[i] == '\n') ++line;
    std::string what = e.what();
    if (const auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    throw io::InputError(file, line, "invalid JSON: " + what);
  }
  LineIndexer(text, doc->lines).run();
  return doc;
}

JsonView::JsonView(std::shared_ptr<const JsonDoc> doc, const nlohmann::json* value,
                   std::string pointer, std::string path)
    : doc_(std::move(doc)), value_(value), pointer_(std::move(pointer)), path_(std::move(path)) {}

JsonView JsonView::root(const std::shared_ptr<const JsonDoc>& doc) {
  return JsonView(doc, &doc->root, "", "(top level)");
}

long JsonView::line() const {
  std::string p = pointer_;
  for (;;) {
    if (const auto it = doc_->lines.find(p); it != doc_->lines.end()) return it->second;
    if (p.empty()) return 0;
    p = p.substr(0, p.rfind('/'));
  }
}

void JsonView::fail(const std::string& what) const {
  throw io::InputError(doc_->file, line(), fmt::format("{}: {}", path_, what));
}

bool JsonView::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

JsonView JsonView::at(const std::string& key) const {
  if (!value_->is_object()) fail(fmt::format("expected an object, got {}", type_name(*value_)));
  const auto it = value_->find(key);
  if (it == value_->end()) fail(fmt::format("missing key '{}'", key));
  const std::string child_path = path_ == "(top level)" ? key : path_ + "." + key;
  return JsonView(doc_, &*it, pointer_ + "/" + pointer_escape(key), child_path);
}

std::optional<JsonView> JsonView::find(const std::string& key) const {
  if (!has(key) || (*value_)[key].is_null()) return std::nullopt;
  return at(key);
}

JsonView JsonView::at(std::size_t i) const {
  if (!value_->is_array()) fail(fmt::format("expected an array, got {}", type_name(*value_)));
  if (i >= value_->size()) fail(fmt::format("has {} elements, index {} wanted", value_->size(), i));
  return JsonView(doc_, &(*value_)[i], pointer_ + "/" + std::to_string(i),
                  fmt::format("{}[{}]", path_, i));
}

std::size_t JsonView::size() const {
  if (!value_->is_array()) fail(fmt::format("expected an array, got {}", type_name(*value_)));
  return value_->size();
}

double JsonView::number() const {
  if (!value_->is_number()) fail(fmt::format("expected a number, got {}", type_name(*value_)));
  return value_->get<double>();
}

double JsonView::number_or_nan() const {
  if (value_->is_null()) return std::numeric_limits<double>::quiet_NaN();
  return number();
}

std::string JsonView::string() const {
  if (!value_->is_string()) fail(fmt::format("expected a string, got {}", type_name(*value_)));
  return value_->get<std::string>();
}

bool JsonView::boolean() const {
  if (!value_->is_boolean()) fail(fmt::format("expected a boolean, got {}", type_name(*value_)));
  return value_->get<bool>();
}

std::vector<double> JsonView::numbers(std::optional<std::size_t> expected_size) const {
  const std::size_t n = size();
  if (expected_size && n != *expected_size)
    fail(fmt::format("expected {} numbers, got {}", *expected_size, n));
  std::vector<double> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(at(i).number_or_nan());
  return out;
}

std::vector<std::string> JsonView::strings() const {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < size(); ++i) out.push_back(at(i).string());
  return out;
}

std::string JsonView::text() const {
  const auto& j = *value_;
  if (j.is_string()) return j.get<std::string>();
  if (j.is_number_float()) return shortest(j.get<double>());
  if (j.is_array() && !j.empty() &&
      std::all_of(j.begin(), j.end(), [](const nlohmann::json& e) { return e.is_number(); })) {
    // Shortest round-trip for arrays of numbers too (dump() prints 1e-06 as 1e-06 already, but
    // this keeps one number format across the report).
    std::string s = "[";
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (i) s += ", ";
      s += j[i].is_number_float() ? shortest(j[i].get<double>()) : j[i].dump();
    }
    return s + "]";
  }
  return j.dump();
}

}  // namespace cmkf::reports::detail
