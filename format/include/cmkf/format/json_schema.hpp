#pragma once
/// @file json_schema.hpp
/// A JSON Schema (draft 2020-12) validator for the subset of the standard that the published
/// schemas of the suite's JSON outputs use (docs/schemas/README.md). A schema that uses a
/// keyword outside the subset is refused when the validator is built, so that no constraint
/// is silently ignored.
///
/// Supported: boolean schemas; $schema (2020-12 only), $id, $defs, $ref (local "#" and
/// "#/..." JSON pointers), title, description, $comment; type (one name or an array;
/// "integer" is a number without a fractional part), enum, const; properties, required,
/// additionalProperties, patternProperties, propertyNames; prefixItems, items (2020-12: the
/// elements after prefixItems), minItems, maxItems; minimum, maximum, exclusiveMinimum,
/// exclusiveMaximum; minLength, maxLength (in code points), pattern (ECMAScript, matched
/// anywhere in the string); allOf, anyOf, oneOf, not, if/then/else.
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace cmkf::io {

/// One way an instance fails its schema.
struct SchemaError {
  std::string pointer;  ///< JSON pointer of the instance location ("" is the whole document)
  std::string message;  ///< what is wrong there
};

class SchemaValidator {
 public:
  /// Checks the whole schema: every keyword supported and well-formed, every $ref resolved,
  /// every pattern a valid ECMAScript regular expression.
  /// @throws io::InputError `SOURCE:0: /schema/pointer: what is wrong`.
  explicit SchemaValidator(nlohmann::json schema, std::string source = "<schema>");

  /// Every error of `instance` (empty: it is valid), in document order.
  std::vector<SchemaError> validate(const nlohmann::json& instance) const;

  const nlohmann::json& schema() const;

 private:
  struct Compiled;  // the schema, its compiled patterns and resolved $refs (json_schema.cpp)
  void compile(const nlohmann::json& s, const std::string& at);
  void check(const nlohmann::json& s, const nlohmann::json& v, const std::string& at,
             std::vector<SchemaError>& out, int depth) const;
  bool matches(const nlohmann::json& s, const nlohmann::json& v, int depth) const;

  // Held by pointer: the regex and $ref maps key on the addresses of the schema's nodes.
  std::shared_ptr<Compiled> compiled_;
  std::string source_;
};

/// A JSON pointer's reference token for `key` ("~" -> "~0", "/" -> "~1").
std::string json_pointer_token(const std::string& key);

}  // namespace cmkf::io
