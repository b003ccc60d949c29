// The JSON Schema subset of the published output schemas (docs/schemas/README.md): the
// schema is checked whole when the validator is built (compile), then instances are walked
// against it (check). Semantics follow draft 2020-12 (json-schema.org/draft/2020-12).
#include "cmkf/format/json_schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <utility>

#include "cmkf/format/input_error.hpp"

namespace cmkf::io {

struct SchemaValidator::Compiled {
  nlohmann::json root;
  std::map<const nlohmann::json*, std::regex> regex;           // "pattern" and patternProperties
  std::map<const nlohmann::json*, const nlohmann::json*> ref;  // $ref string -> target
};

const nlohmann::json& SchemaValidator::schema() const { return compiled_->root; }

namespace {

using nlohmann::json;

constexpr const char* kDraft = "https://json-schema.org/draft/2020-12/schema";
// Nesting of schema evaluations on one instance: a $ref loop that consumes no instance
// (a schema that refers to itself through allOf) ends here instead of in a stack overflow.
constexpr int kMaxDepth = 1000;

const std::set<std::string>& supported_keywords() {
  // clang-format off
  static const std::set<std::string> k{
      "$schema",   "$id",         "$defs",         "$ref",
      "title",     "description", "$comment",      "type",
      "enum",      "const",       "properties",    "required",
      "additionalProperties",     "patternProperties",
      "propertyNames",            "items",         "prefixItems",
      "minItems",  "maxItems",    "minimum",       "maximum",
      "exclusiveMinimum",         "exclusiveMaximum",
      "minLength", "maxLength",   "pattern",       "allOf",
      "anyOf",     "oneOf",       "not",           "if",
      "then",      "else"};
  // clang-format on
  return k;
}

const std::set<std::string>& type_names() {
  static const std::set<std::string> t{"null",   "boolean", "object", "array",
                                       "number", "string",  "integer"};
  return t;
}

bool is_integer(const json& v) {
  if (v.is_number_integer()) return true;
  if (!v.is_number_float()) return false;
  const double d = v.get<double>();
  return std::isfinite(d) && std::floor(d) == d;
}

bool has_type(const json& v, const std::string& t) {
  if (t == "null") return v.is_null();
  if (t == "boolean") return v.is_boolean();
  if (t == "object") return v.is_object();
  if (t == "array") return v.is_array();
  if (t == "number") return v.is_number();
  if (t == "string") return v.is_string();
  return is_integer(v);  // "integer" (the names are checked when compiling)
}

std::string type_of(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "boolean";
  if (v.is_object()) return "object";
  if (v.is_array()) return "array";
  if (v.is_number()) return is_integer(v) ? "integer" : "number";
  return "string";
}

// The number of code points of a UTF-8 string (minLength and maxLength count characters).
std::size_t code_points(const std::string& s) {
  return static_cast<std::size_t>(std::count_if(
      s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0U) != 0x80U; }));
}

// A short rendering of a value for messages (long values are cut).
std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

// JSON equality of JSON Schema: numbers compare by value (1 == 1.0); nlohmann's operator==
// already does, for objects and arrays too.
bool same(const json& a, const json& b) { return a == b; }

}  // namespace

std::string json_pointer_token(const std::string& key) {
  std::string out;
  for (const char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

SchemaValidator::SchemaValidator(json schema, std::string source)
    : compiled_(std::make_shared<Compiled>()), source_(std::move(source)) {
  compiled_->root = std::move(schema);
  const json& root = compiled_->root;
  if (root.is_object() && root.contains("$schema") &&
      !(root["$schema"].is_string() && root["$schema"].get<std::string>() == kDraft))
    throw InputError(source_, 0,
                     fmt::format("/$schema: only draft 2020-12 (\"{}\") is supported, got {}",
                                 kDraft, shown(root["$schema"])));
  compile(root, "");
}

void SchemaValidator::compile(const json& s, const std::string& at) {
  const auto fail = [&](const std::string& key, const std::string& what) {
    throw InputError(source_, 0, fmt::format("{}/{}: {}", at, json_pointer_token(key), what));
  };
  if (s.is_boolean()) return;
  if (!s.is_object())
    throw InputError(source_, 0,
                     fmt::format("{}: a schema must be an object or a boolean, got {}",
                                 at.empty() ? "/" : at, type_of(s)));
  const auto sub = [&](const std::string& key, const json& v, const std::string& where) {
    compile(v, fmt::format("{}/{}{}", at, json_pointer_token(key), where));
  };
  const auto count = [&](const std::string& key, const json& v) {
    if (!v.is_number_unsigned() && !(is_integer(v) && v.get<double>() >= 0.0))
      fail(key, "must be a non-negative integer");
  };
  const auto schema_map = [&](const std::string& key, const json& v) {
    if (!v.is_object()) fail(key, "must be an object of schemas");
    for (const auto& [name, child] : v.items())
      sub(key, child, fmt::format("/{}", json_pointer_token(name)));
  };
  const auto schema_list = [&](const std::string& key, const json& v) {
    if (!v.is_array() || v.empty()) fail(key, "must be a non-empty array of schemas");
    for (std::size_t i = 0; i < v.size(); ++i) sub(key, v[i], fmt::format("/{}", i));
  };
  const auto regex = [&](const std::string& key, const json& v, const std::string& text) {
    try {
      compiled_->regex.emplace(&v, std::regex(text, std::regex::ECMAScript));
    } catch (const std::regex_error& e) {
      fail(key, fmt::format("invalid regular expression {}: {}", shown(json(text)), e.what()));
    }
  };
  for (const auto& item : s.items()) {
    // Named, not a structured binding: the lambdas below capture them (clang 14 cannot
    // capture a structured binding).
    const std::string& key = item.key();
    const json& v = item.value();
    if (supported_keywords().count(key) == 0)
      fail(key,
           "keyword not supported by this validator (docs/schemas/README.md lists the "
           "supported subset)");
    if (key == "$schema" || key == "$id" || key == "title" || key == "description" ||
        key == "$comment") {
      if (!v.is_string()) fail(key, "must be a string");
    } else if (key == "$defs" || key == "properties") {
      schema_map(key, v);
    } else if (key == "patternProperties") {
      schema_map(key, v);
      for (const auto& [name, child] : v.items()) regex(key, child, name);
    } else if (key == "$ref") {
      if (!v.is_string()) fail(key, "must be a string");
      const std::string ref = v.get<std::string>();
      if (ref.empty() || ref[0] != '#' || ref.find('%') != std::string::npos)
        fail(key, fmt::format("only local references (\"#\" or \"#/...\") are supported, got {}",
                              shown(v)));
      const json* target = nullptr;
      try {
        target = &compiled_->root.at(json::json_pointer(ref.substr(1)));
      } catch (const json::exception&) {
        fail(key, fmt::format("{} does not resolve in this schema", shown(v)));
      }
      compiled_->ref.emplace(&v, target);
    } else if (key == "type") {
      const auto name = [&](const json& t) {
        if (!t.is_string() || type_names().count(t.get<std::string>()) == 0)
          fail(key, fmt::format("unknown type {}", shown(t)));
      };
      if (v.is_array()) {
        if (v.empty()) fail(key, "must not be empty");
        for (const auto& t : v) name(t);
      } else {
        name(v);
      }
    } else if (key == "enum") {
      if (!v.is_array() || v.empty()) fail(key, "must be a non-empty array");
    } else if (key == "required") {
      if (!v.is_array()) fail(key, "must be an array of property names");
      for (const auto& r : v)
        if (!r.is_string()) fail(key, "must be an array of property names");
    } else if (key == "additionalProperties" || key == "propertyNames" || key == "items" ||
               key == "not" || key == "if" || key == "then" || key == "else") {
      sub(key, v, "");
    } else if (key == "prefixItems" || key == "allOf" || key == "anyOf" || key == "oneOf") {
      schema_list(key, v);
    } else if (key == "minItems" || key == "maxItems" || key == "minLength" || key == "maxLength") {
      count(key, v);
    } else if (key == "minimum" || key == "maximum" || key == "exclusiveMinimum" ||
               key == "exclusiveMaximum") {
      if (!v.is_number()) fail(key, "must be a number");
    } else if (key == "pattern") {
      if (!v.is_string()) fail(key, "must be a string");
      regex(key, v, v.get<std::string>());
    }
    // "const": any value.
  }
}

std::vector<SchemaError> SchemaValidator::validate(const json& instance) const {
  std::vector<SchemaError> out;
  check(compiled_->root, instance, "", out, 0);
  return out;
}

bool SchemaValidator::matches(const json& s, const json& v, int depth) const {
  std::vector<SchemaError> e;
  check(s, v, "", e, depth);
  return e.empty();
}

void SchemaValidator::check(const json& s, const json& v, const std::string& at,
                            std::vector<SchemaError>& out, int depth) const {
  const auto error = [&](const std::string& where, std::string what) {
    out.push_back({where, std::move(what)});
  };
  if (depth > kMaxDepth) {
    error(at, "schema nesting too deep (a $ref loop?)");
    return;
  }
  if (s.is_boolean()) {
    if (!s.get<bool>()) error(at, "no value is allowed here");
    return;
  }
  const auto child = [&](const std::string& token) { return fmt::format("{}/{}", at, token); };
  // The first error of each alternative, for the anyOf/oneOf message.
  const auto first_errors = [&](const json& list) {
    std::string text;
    for (std::size_t i = 0; i < list.size(); ++i) {
      std::vector<SchemaError> e;
      check(list[i], v, at, e, depth + 1);
      if (e.empty()) continue;
      text += fmt::format("{}[{}] {}: {}", text.empty() ? "" : "; ", i,
                          e.front().pointer.empty() ? "/" : e.front().pointer, e.front().message);
    }
    return text;
  };
  if (const auto it = s.find("$ref"); it != s.end())
    check(*compiled_->ref.at(&*it), v, at, out, depth + 1);
  if (const auto it = s.find("type"); it != s.end()) {
    const json& t = *it;
    bool ok = false;
    if (t.is_string()) {
      ok = has_type(v, t.get<std::string>());
    } else {
      for (const auto& name : t) ok = ok || has_type(v, name.get<std::string>());
    }
    if (!ok) {
      error(at, fmt::format("expected {}, got {}", t.is_string() ? t.get<std::string>() : t.dump(),
                            type_of(v)));
      return;  // the other keywords would only repeat it
    }
  }
  if (const auto it = s.find("enum"); it != s.end()) {
    const bool ok = std::any_of(it->begin(), it->end(), [&](const json& e) { return same(e, v); });
    if (!ok) error(at, fmt::format("{} is not one of {}", shown(v), shown(*it)));
  }
  if (const auto it = s.find("const"); it != s.end() && !same(*it, v))
    error(at, fmt::format("{} is not the constant {}", shown(v), shown(*it)));

  if (v.is_object()) {
    if (const auto it = s.find("required"); it != s.end())
      for (const auto& r : *it)
        if (!v.contains(r.get<std::string>()))
          error(at, fmt::format("required property \"{}\" is missing", r.get<std::string>()));
    const auto props = s.find("properties");
    const auto patterns = s.find("patternProperties");
    const auto additional = s.find("additionalProperties");
    const auto names = s.find("propertyNames");
    for (const auto& [key, value] : v.items()) {
      const std::string where = child(json_pointer_token(key));
      bool evaluated = false;
      if (props != s.end()) {
        if (const auto p = props->find(key); p != props->end()) {
          evaluated = true;
          check(*p, value, where, out, depth + 1);
        }
      }
      if (patterns != s.end())
        for (const auto& [pattern, sub] : patterns->items()) {
          if (!std::regex_search(key, compiled_->regex.at(&sub))) continue;
          evaluated = true;
          check(sub, value, where, out, depth + 1);
        }
      if (!evaluated && additional != s.end()) {
        if (additional->is_boolean() && !additional->get<bool>()) {
          error(where, fmt::format("property \"{}\" is not allowed here", key));
        } else {
          check(*additional, value, where, out, depth + 1);
        }
      }
      if (names != s.end() && !matches(*names, json(key), depth + 1))
        error(where, fmt::format("property name \"{}\" does not match propertyNames", key));
    }
  }

  if (v.is_array()) {
    std::size_t prefix = 0;
    if (const auto it = s.find("prefixItems"); it != s.end()) {
      prefix = std::min(it->size(), v.size());
      for (std::size_t i = 0; i < prefix; ++i)
        check((*it)[i], v[i], child(std::to_string(i)), out, depth + 1);
    }
    if (const auto it = s.find("items"); it != s.end())
      for (std::size_t i = prefix; i < v.size(); ++i)
        check(*it, v[i], child(std::to_string(i)), out, depth + 1);
    if (const auto it = s.find("minItems"); it != s.end() && v.size() < it->get<std::size_t>())
      error(at, fmt::format("{} items, fewer than minItems {}", v.size(), it->dump()));
    if (const auto it = s.find("maxItems"); it != s.end() && v.size() > it->get<std::size_t>())
      error(at, fmt::format("{} items, more than maxItems {}", v.size(), it->dump()));
  }

  if (v.is_number()) {
    const double x = v.get<double>();
    const auto bound = [&](const char* key, bool (*ok)(double, double), const char* relation) {
      if (const auto it = s.find(key); it != s.end() && !ok(x, it->get<double>()))
        error(at, fmt::format("{} is {} {} {}", shown(v), relation, key, it->dump()));
    };
    bound(
        "minimum", [](double a, double b) { return a >= b; }, "below");
    bound(
        "maximum", [](double a, double b) { return a <= b; }, "above");
    bound(
        "exclusiveMinimum", [](double a, double b) { return a > b; }, "not above");
    bound(
        "exclusiveMaximum", [](double a, double b) { return a < b; }, "not below");
  }

  if (v.is_string()) {
    const std::string& text = v.get_ref<const std::string&>();
    const std::size_t n = code_points(text);
    if (const auto it = s.find("minLength"); it != s.end() && n < it->get<std::size_t>())
      error(at, fmt::format("{} characters, fewer than minLength {}", n, it->dump()));
    if (const auto it = s.find("maxLength"); it != s.end() && n > it->get<std::size_t>())
      error(at, fmt::format("{} characters, more than maxLength {}", n, it->dump()));
    if (const auto it = s.find("pattern");
        it != s.end() && !std::regex_search(text, compiled_->regex.at(&*it)))
      error(at, fmt::format("{} does not match the pattern {}", shown(v), it->dump()));
  }

  if (const auto it = s.find("allOf"); it != s.end())
    for (const auto& sub : *it) check(sub, v, at, out, depth + 1);
  if (const auto it = s.find("anyOf"); it != s.end()) {
    const bool ok = std::any_of(it->begin(), it->end(),
                                [&](const json& sub) { return matches(sub, v, depth + 1); });
    if (!ok) error(at, fmt::format("matches none of anyOf ({})", first_errors(*it)));
  }
  if (const auto it = s.find("oneOf"); it != s.end()) {
    std::vector<std::size_t> hits;
    for (std::size_t i = 0; i < it->size(); ++i)
      if (matches((*it)[i], v, depth + 1)) hits.push_back(i);
    if (hits.empty()) error(at, fmt::format("matches none of oneOf ({})", first_errors(*it)));
    if (hits.size() > 1)
      error(at, fmt::format("matches oneOf's alternatives {} and {}, not exactly one", hits[0],
                            hits[1]));
  }
  if (const auto it = s.find("not"); it != s.end() && matches(*it, v, depth + 1))
    error(at, "matches the schema under \"not\"");
  if (const auto it = s.find("if"); it != s.end()) {
    const bool cond = matches(*it, v, depth + 1);
    if (const auto branch = s.find(cond ? "then" : "else"); branch != s.end())
      check(*branch, v, at, out, depth + 1);
  }
}

}  // namespace cmkf::io
