// The JSON Schema validator of the published output schemas (format/json_schema.hpp): each
// supported keyword accepts what draft 2020-12 accepts and rejects the rest, at the right
// instance location; a schema outside the subset is refused.
#include "cmkf/format/json_schema.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmkf/format/input_error.hpp"

namespace {

using cmkf::io::InputError;
using cmkf::io::SchemaError;
using cmkf::io::SchemaValidator;
using nlohmann::json;

std::vector<SchemaError> errors(const char* schema, const char* instance) {
  return SchemaValidator(json::parse(schema)).validate(json::parse(instance));
}

bool valid(const char* schema, const char* instance) { return errors(schema, instance).empty(); }

// The pointers of the errors, in order.
std::vector<std::string> pointers(const char* schema, const char* instance) {
  std::vector<std::string> p;
  for (const auto& e : errors(schema, instance)) p.push_back(e.pointer);
  return p;
}

std::string refusal(const char* schema) {
  try {
    SchemaValidator v(json::parse(schema), "s.json");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "s.json");
    return e.reason();
  }
  return "";
}

TEST(JsonSchema, BooleanSchemas) {
  EXPECT_TRUE(valid("true", "{\"a\": 1}"));
  EXPECT_FALSE(valid("false", "1"));
  EXPECT_TRUE(valid("{}", "[1, \"x\", null]"));
}

TEST(JsonSchema, Type) {
  EXPECT_TRUE(valid(R"({"type": "string"})", R"("x")"));
  EXPECT_FALSE(valid(R"({"type": "string"})", "1"));
  EXPECT_TRUE(valid(R"({"type": "null"})", "null"));
  EXPECT_FALSE(valid(R"({"type": "null"})", "0"));
  EXPECT_TRUE(valid(R"({"type": "boolean"})", "false"));
  EXPECT_FALSE(valid(R"({"type": "boolean"})", "0"));
  EXPECT_TRUE(valid(R"({"type": "object"})", "{}"));
  EXPECT_FALSE(valid(R"({"type": "object"})", "[]"));
  EXPECT_TRUE(valid(R"({"type": "array"})", "[]"));
  EXPECT_FALSE(valid(R"({"type": "array"})", "{}"));
  EXPECT_TRUE(valid(R"({"type": "number"})", "1"));
  EXPECT_TRUE(valid(R"({"type": "number"})", "1.5"));
  EXPECT_FALSE(valid(R"({"type": "number"})", R"("1")"));
  // "integer": any number without a fractional part, 1.0 included.
  EXPECT_TRUE(valid(R"({"type": "integer"})", "3"));
  EXPECT_TRUE(valid(R"({"type": "integer"})", "3.0"));
  EXPECT_TRUE(valid(R"({"type": "integer"})", "18446744073709551615"));
  EXPECT_FALSE(valid(R"({"type": "integer"})", "3.5"));
  EXPECT_TRUE(valid(R"({"type": ["number", "null"]})", "null"));
  EXPECT_TRUE(valid(R"({"type": ["number", "null"]})", "2e-3"));
  EXPECT_FALSE(valid(R"({"type": ["number", "null"]})", "true"));
  const auto e = errors(R"({"type": "string"})", "1");
  ASSERT_EQ(e.size(), 1U);
  EXPECT_EQ(e[0].message, "expected string, got integer");
}

TEST(JsonSchema, EnumAndConst) {
  EXPECT_TRUE(valid(R"({"enum": ["pass", "fail"]})", R"("fail")"));
  EXPECT_FALSE(valid(R"({"enum": ["pass", "fail"]})", R"("maybe")"));
  EXPECT_TRUE(valid(R"({"enum": [1, null]})", "1.0"));  // numbers compare by value
  EXPECT_TRUE(valid(R"({"const": "cmkf-run-1"})", R"("cmkf-run-1")"));
  EXPECT_FALSE(valid(R"({"const": "cmkf-run-1"})", R"("cmkf-run-2")"));
  EXPECT_TRUE(valid(R"({"const": {"a": [1, 2]}})", R"({"a": [1.0, 2]})"));
  EXPECT_FALSE(valid(R"({"const": {"a": [1, 2]}})", R"({"a": [2, 1]})"));
}

TEST(JsonSchema, PropertiesRequiredAdditional) {
  const char* s = R"({"type": "object",
    "properties": {"a": {"type": "integer"}, "b": {"type": "string"}},
    "required": ["a"], "additionalProperties": false})";
  EXPECT_TRUE(valid(s, R"({"a": 1})"));
  EXPECT_TRUE(valid(s, R"({"a": 1, "b": "x"})"));
  EXPECT_EQ(pointers(s, R"({"b": "x"})"), std::vector<std::string>{""});
  EXPECT_EQ(pointers(s, R"({"a": 1, "c": 2})"), std::vector<std::string>{"/c"});
  EXPECT_EQ(pointers(s, R"({"a": "1", "b": 2})"), (std::vector<std::string>{"/a", "/b"}));
  const auto e = errors(s, R"({"a": 1, "c": 2})");
  EXPECT_EQ(e[0].message, "property \"c\" is not allowed here");
  // Without additionalProperties any other key is allowed; a schema applies to the others.
  EXPECT_TRUE(valid(R"({"properties": {"a": {"type": "integer"}}})", R"({"z": null})"));
  const char* typed = R"({"properties": {"a": {}}, "additionalProperties": {"type": "number"}})";
  EXPECT_TRUE(valid(typed, R"({"a": "x", "b": 1})"));
  EXPECT_EQ(pointers(typed, R"({"a": "x", "b": "y"})"), std::vector<std::string>{"/b"});
  // Keywords of one type ignore instances of another.
  EXPECT_TRUE(valid(R"({"required": ["a"]})", "[1]"));
}

TEST(JsonSchema, PatternPropertiesAndPropertyNames) {
  const char* s = R"({"patternProperties": {"^x_": {"type": "number"}},
                      "additionalProperties": false})";
  EXPECT_TRUE(valid(s, R"({"x_1": 1, "x_b": 2.5})"));
  EXPECT_EQ(pointers(s, R"({"x_1": "1"})"), std::vector<std::string>{"/x_1"});
  EXPECT_EQ(pointers(s, R"({"y": 1})"), std::vector<std::string>{"/y"});
  const char* names = R"({"propertyNames": {"pattern": "^[a-z]+$"}})";
  EXPECT_TRUE(valid(names, R"({"abc": 1})"));
  EXPECT_EQ(pointers(names, R"({"aBc": 1})"), std::vector<std::string>{"/aBc"});
}

TEST(JsonSchema, ItemsPrefixItemsAndCounts) {
  const char* s = R"({"type": "array", "items": {"type": "number"}, "minItems": 1,
                      "maxItems": 3})";
  EXPECT_TRUE(valid(s, "[1, 2.5]"));
  EXPECT_EQ(pointers(s, R"([1, "2", 3])"), std::vector<std::string>{"/1"});
  EXPECT_EQ(pointers(s, "[]"), std::vector<std::string>{""});
  EXPECT_EQ(pointers(s, "[1, 2, 3, 4]"), std::vector<std::string>{""});
  // 2020-12: items applies to the elements after prefixItems.
  const char* pair = R"({"prefixItems": [{"type": "string"}, {"type": "integer"}],
                         "items": false})";
  EXPECT_TRUE(valid(pair, R"(["a", 1])"));
  EXPECT_TRUE(valid(pair, R"(["a"])"));
  EXPECT_EQ(pointers(pair, R"([1, 1])"), std::vector<std::string>{"/0"});
  EXPECT_EQ(pointers(pair, R"(["a", 1, 2])"), std::vector<std::string>{"/2"});
}

TEST(JsonSchema, NumericBounds) {
  EXPECT_TRUE(valid(R"({"minimum": 0})", "0"));
  EXPECT_FALSE(valid(R"({"minimum": 0})", "-1e-300"));
  EXPECT_TRUE(valid(R"({"maximum": 1})", "1"));
  EXPECT_FALSE(valid(R"({"maximum": 1})", "1.0000001"));
  EXPECT_TRUE(valid(R"({"exclusiveMinimum": 0})", "1e-300"));
  EXPECT_FALSE(valid(R"({"exclusiveMinimum": 0})", "0"));
  EXPECT_TRUE(valid(R"({"exclusiveMaximum": 1})", "0.999"));
  EXPECT_FALSE(valid(R"({"exclusiveMaximum": 1})", "1"));
  EXPECT_TRUE(valid(R"({"minimum": 0})", R"("-5")"));  // only numbers are bounded
}

TEST(JsonSchema, StringLengthAndPattern) {
  EXPECT_TRUE(valid(R"({"minLength": 2, "maxLength": 3})", R"("ab")"));
  EXPECT_FALSE(valid(R"({"minLength": 2})", R"("a")"));
  EXPECT_FALSE(valid(R"({"maxLength": 3})", R"("abcd")"));
  EXPECT_TRUE(valid(R"({"maxLength": 1})", "\"\xc3\xa9\""));  // one code point, two bytes
  // A pattern matches anywhere unless anchored.
  EXPECT_TRUE(valid(R"({"pattern": "b+"})", R"("abbc")"));
  EXPECT_FALSE(valid(R"({"pattern": "^b+$"})", R"("abbc")"));
  EXPECT_TRUE(valid(R"({"pattern": "^[0-9a-f]{64}$"})",
                    R"("e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855")"));
  EXPECT_FALSE(valid(R"({"pattern": "^[0-9a-f]{64}$"})", R"("E3B0")"));
}

TEST(JsonSchema, Combinators) {
  const char* all = R"({"allOf": [{"type": "number"}, {"minimum": 2}]})";
  EXPECT_TRUE(valid(all, "3"));
  EXPECT_FALSE(valid(all, "1"));
  const char* any = R"({"anyOf": [{"type": "string"}, {"minimum": 2}]})";
  EXPECT_TRUE(valid(any, R"("x")"));
  EXPECT_TRUE(valid(any, "5"));
  EXPECT_FALSE(valid(any, "1"));
  const char* one = R"({"oneOf": [{"type": "integer"}, {"minimum": 2}]})";
  EXPECT_TRUE(valid(one, "1"));     // only the first
  EXPECT_TRUE(valid(one, "2.5"));   // only the second
  EXPECT_FALSE(valid(one, "3"));    // both
  EXPECT_FALSE(valid(one, "1.5"));  // neither
  EXPECT_TRUE(valid(R"({"not": {"type": "null"}})", "0"));
  EXPECT_FALSE(valid(R"({"not": {"type": "null"}})", "null"));
  const char* cond = R"({"if": {"properties": {"kind": {"const": "recording"}}},
                         "then": {"required": ["editing"]},
                         "else": {"not": {"required": ["editing"]}}})";
  EXPECT_TRUE(valid(cond, R"({"kind": "recording", "editing": {}})"));
  EXPECT_FALSE(valid(cond, R"({"kind": "recording"})"));
  EXPECT_TRUE(valid(cond, R"({"kind": "seed"})"));
  EXPECT_FALSE(valid(cond, R"({"kind": "seed", "editing": {}})"));
}

TEST(JsonSchema, LocalReferences) {
  const char* s = R"({"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": "cmkf:t",
    "$defs": {"num": {"type": ["number", "null"]},
              "a/b": {"type": "string"},
              "tree": {"type": "object", "properties": {"kids": {"type": "array",
                       "items": {"$ref": "#/$defs/tree"}}}, "additionalProperties": false}},
    "properties": {"x": {"$ref": "#/$defs/num"}, "y": {"$ref": "#/$defs/a~1b"},
                   "t": {"$ref": "#/$defs/tree"}}})";
  EXPECT_TRUE(valid(s, R"({"x": null, "y": "s", "t": {"kids": [{"kids": []}]}})"));
  EXPECT_EQ(pointers(s, R"({"x": "1"})"), std::vector<std::string>{"/x"});
  EXPECT_EQ(pointers(s, R"({"y": 1})"), std::vector<std::string>{"/y"});
  EXPECT_EQ(pointers(s, R"({"t": {"kids": [{"kids": [{"k": 1}]}]}})"),
            std::vector<std::string>{"/t/kids/0/kids/0/k"});
  // 2020-12: keywords beside $ref apply too.
  const char* beside = R"({"$defs": {"n": {"type": "number"}}, "$ref": "#/$defs/n",
                           "minimum": 1})";
  EXPECT_FALSE(valid(beside, "0"));
  EXPECT_FALSE(valid(beside, R"("x")"));
  EXPECT_TRUE(valid(beside, "1"));
  // The whole document.
  EXPECT_TRUE(valid(R"({"properties": {"self": {"$ref": "#"}}, "type": "object"})",
                    R"({"self": {"self": {}}})"));
  EXPECT_FALSE(valid(R"({"properties": {"self": {"$ref": "#"}}, "type": "object"})",
                     R"({"self": {"self": 1}})"));
  // A reference loop that consumes nothing ends in an error, not a crash.
  EXPECT_FALSE(
      valid(R"({"$defs": {"a": {"allOf": [{"$ref": "#/$defs/a"}]}}, "$ref": "#/$defs/a"})", "1"));
}

TEST(JsonSchema, ErrorPointersEscapeKeys) {
  const char* s = R"({"additionalProperties": {"type": "number"}})";
  EXPECT_EQ(pointers(s, R"({"a/b": "x", "m~n": "y"})"),
            (std::vector<std::string>{"/a~1b", "/m~0n"}));
  EXPECT_EQ(cmkf::io::json_pointer_token("theta_S_v_x@60"), "theta_S_v_x@60");
  // Every error is reported, not only the first.
  const char* deep =
      R"({"properties": {"a": {"items": {"properties": {"b": {"type": "string"}}}}}})";
  EXPECT_EQ(pointers(deep, R"({"a": [{"b": "ok"}, {"b": 1}, {"b": 2}]})"),
            (std::vector<std::string>{"/a/1/b", "/a/2/b"}));
}

TEST(JsonSchema, RefusesWhatItCannotHonour) {
  // An unsupported keyword, wherever it is: nothing is silently ignored.
  EXPECT_NE(refusal(R"({"format": "date-time"})").find("/format: keyword not supported"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"properties": {"a": {"unevaluatedProperties": false}}})")
                .find("/properties/a/unevaluatedProperties: keyword not supported"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"items": {"minContains": 1}})").find("/items/minContains"),
            std::string::npos);
  // A property named like a keyword is not a keyword.
  EXPECT_EQ(refusal(R"({"properties": {"format": {"const": "x"}}})"), "");
  // Other drafts, malformed keywords, references that do not resolve or are not local.
  EXPECT_NE(refusal(R"({"$schema": "http://json-schema.org/draft-07/schema#"})").find("2020-12"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"type": "float"})").find("unknown type"), std::string::npos);
  EXPECT_NE(refusal(R"({"type": []})").find("/type"), std::string::npos);
  EXPECT_NE(refusal(R"({"required": "a"})").find("/required"), std::string::npos);
  EXPECT_NE(refusal(R"({"minItems": -1})").find("/minItems"), std::string::npos);
  EXPECT_NE(refusal(R"({"minLength": 1.5})").find("/minLength"), std::string::npos);
  EXPECT_NE(refusal(R"({"maximum": "1"})").find("/maximum"), std::string::npos);
  EXPECT_NE(refusal(R"({"anyOf": []})").find("/anyOf"), std::string::npos);
  EXPECT_NE(refusal(R"({"properties": {"a": 1}})").find("/properties/a"), std::string::npos);
  EXPECT_NE(refusal(R"({"pattern": "(unclosed"})").find("invalid regular expression"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"patternProperties": {"[": {}}})").find("invalid regular expression"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"$ref": "#/$defs/missing"})").find("does not resolve"), std::string::npos);
  EXPECT_NE(refusal(R"({"$ref": "other.json#/a"})").find("only local references"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"$defs": {"a": {"$ref": "#/$defs/b"}}})").find("/$defs/a/$ref"),
            std::string::npos);
  EXPECT_NE(refusal("3").find("must be an object or a boolean"), std::string::npos);
}

TEST(JsonSchema, ValidatorOutlivesItsSource) {
  // The validator keeps its own copy of the schema (regexes and references point into it).
  SchemaValidator v(json::parse(R"({"$defs": {"h": {"pattern": "^[a-f]+$"}},
                                    "items": {"$ref": "#/$defs/h"}})"));
  const SchemaValidator moved = std::move(v);
  const SchemaValidator copied = moved;  // NOLINT(performance-unnecessary-copy-initialization)
  EXPECT_TRUE(copied.validate(json::parse(R"(["abc"])")).empty());
  EXPECT_EQ(copied.validate(json::parse(R"(["abc", "xyz"])")).size(), 1U);
}

}  // namespace
