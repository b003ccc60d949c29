// cmkf_schema_check: validates JSON files against the published schemas of their format
// (docs/schemas/README.md). For the tests; not installed.
//
//   cmkf_schema_check [--require-all] [--format-of NAME=FORMAT]... SCHEMA_DIR FILE...
//
// Each FILE's "format" key names its schema, SCHEMA_DIR/<format>.schema.json; --format-of
// gives the format of files named NAME that carry no string "format" key (the schema still
// checks whatever "format" key they have). One line per error, `FILE: /pointer: message`;
// exit 1 if a file fails, has no format, or its format has no schema; with --require-all
// also if a schema in SCHEMA_DIR validated no file (so that a test cannot pass by checking
// nothing). Exit 2 on a usage error or a bad schema.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_schema.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kSuffix = ".schema.json";

json parse_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw cmkf::io::InputError(path.string(), 0, "cannot read the file");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return json::parse(text.str());
  } catch (const json::exception& e) {
    throw cmkf::io::InputError(path.string(), 0, std::string("malformed JSON: ") + e.what());
  }
}

int usage() {
  std::cerr << "usage: cmkf_schema_check [--require-all] [--format-of NAME=FORMAT]... "
               "SCHEMA_DIR FILE...\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  bool require_all = false;
  std::map<std::string, std::string> format_of;
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--require-all") {
      require_all = true;
    } else if (a == "--format-of" && i + 1 < argc) {
      const std::string m = argv[++i];
      const auto eq = m.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == m.size()) return usage();
      format_of[m.substr(0, eq)] = m.substr(eq + 1);
    } else if (a.rfind("--", 0) == 0) {
      return usage();
    } else {
      args.push_back(a);
    }
  }
  if (args.size() < 2) return usage();
  const fs::path dir = args[0];
  try {
    // Every schema of the directory is built first: a schema the validator cannot honour
    // fails the check even when no file of its format is given.
    std::map<std::string, cmkf::io::SchemaValidator> schemas;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name.size() <= std::string(kSuffix).size() ||
          name.compare(name.size() - std::string(kSuffix).size(), std::string::npos, kSuffix) != 0)
        continue;
      const std::string format = name.substr(0, name.size() - std::string(kSuffix).size());
      cmkf::io::SchemaValidator v(parse_file(e.path()), e.path().string());
      // The schema names its format once more; a copied file that was not renamed throughout
      // would otherwise validate one format's files with another's rules.
      const json& id = v.schema().is_object() ? v.schema().value("$id", json()) : json();
      if (id != json(fmt::format("cmkf:{}", format)))
        throw cmkf::io::InputError(
            e.path().string(), 0,
            fmt::format("\"$id\" must be \"cmkf:{}\", got {}", format, id.dump()));
      schemas.emplace(format, std::move(v));
    }
    if (ec || schemas.empty())
      throw cmkf::io::InputError(dir.string(), 0, "no *.schema.json schemas in this directory");

    std::set<std::string> used;
    int failed = 0;
    for (std::size_t i = 1; i < args.size(); ++i) {
      const std::string& file = args[i];
      const auto fail = [&](const std::string& pointer, const std::string& what) {
        std::cout << file << ": " << (pointer.empty() ? "/" : pointer) << ": " << what << "\n";
      };
      json doc;
      try {
        doc = parse_file(file);
      } catch (const cmkf::io::InputError& e) {
        std::cout << e.what() << "\n";
        ++failed;
        continue;
      }
      std::string format;
      if (const auto m = format_of.find(fs::path(file).filename().string());
          m != format_of.end() &&
          !(doc.is_object() && doc.contains("format") && doc["format"].is_string())) {
        format = m->second;
      } else if (doc.is_object() && doc.contains("format") && doc["format"].is_string()) {
        format = doc["format"].get<std::string>();
      } else {
        fail("", "no string \"format\" key: which schema applies is unknown");
        ++failed;
        continue;
      }
      const auto s = schemas.find(format);
      if (s == schemas.end()) {
        fail("/format", fmt::format("no schema {}", (dir / (format + kSuffix)).string()));
        ++failed;
        continue;
      }
      used.insert(format);
      const auto errors = s->second.validate(doc);
      for (const auto& e : errors) fail(e.pointer, e.message);
      if (!errors.empty()) ++failed;
    }
    if (require_all)
      for (const auto& [format, v] : schemas)
        if (used.count(format) == 0) {
          std::cout << (dir / (format + kSuffix)).string()
                    << ": validated no file (--require-all)\n";
          ++failed;
        }
    std::cout << "cmkf_schema_check: " << args.size() - 1 << " files, " << used.size() << " of "
              << schemas.size() << " schemas used, " << failed << " failures\n";
    return failed == 0 ? 0 : 1;
  } catch (const cmkf::io::InputError& e) {
    std::cerr << "cmkf_schema_check: error: " << e.what() << "\n";
    return 2;
  }
}
